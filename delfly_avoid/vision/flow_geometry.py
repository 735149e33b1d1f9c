# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
The flow field's geometry: the Focus of Expansion, the row field, the halves and columns.

The pieces of :class:`~delfly_avoid.vision.optic_flow.OpticFlow` that work on tracked
vectors alone (px, frames): :func:`fit_foe` (least squares, Takeda et al.),
:func:`horizontal_row_field` (yaw plus the read-out's row shifts), :func:`half_taus` and
:func:`column_taus` (each part of the view's time-to-impact, s), and
:func:`match_brightness` (a frame's gain matched before tracking). No rclpy.
"""

import math

import cv2
import numpy as np

from .lens import column_of, FOV_HORIZONTAL_DEG

NAN = float('nan')


def fast_median(x):
    """
    Return np.median of a 1-D float array of finite values, the same number, faster.

    np.median costs about 10 us of Python per call on a few hundred values; a frame takes
    seven. The order statistics from np.partition are the same values, and the mean of the
    two middle ones is formed as np.median forms it, (a + b) / 2.

    Parameters
    ----------
    x : ndarray
        A 1-D float array of finite values (not changed).

    Returns
    -------
    float
        Its median.

    """
    n = len(x)
    k = n // 2
    if n % 2:
        return np.partition(x, k)[k]
    p = np.partition(x, (k - 1, k))
    return (p[k - 1] + p[k]) / 2


def match_brightness(cur, prev, prev_mean=None, cur_mean=None):
    """
    Scale frame ``cur`` so that its mean brightness equals that of ``prev`` (uint8).

    The DelFly's analog camera and radio make the brightness of whole frames flicker.
    Lucas-Kanade assumes constant brightness, so on a low-texture wall with smooth shading
    a global gain change looks like motion along the shading gradient: an expansion or a
    contraction of the whole frame, with a small and consistent tau_hat. Matching the
    gain first removes that false time-to-impact. The means can be given when known
    (each frame's is used twice, as ``cur`` and then as ``prev``).

    Parameters
    ----------
    cur, prev : ndarray of uint8
        The new and the previous gray frame.
    prev_mean, cur_mean : float, optional
        Their mean brightness (0-255), when known.

    Returns
    -------
    ndarray of uint8
        ``cur`` scaled to ``prev``'s mean (``cur`` itself when it is nearly black).

    """
    m_cur = float(cur.mean()) if cur_mean is None else cur_mean
    if m_cur < 1.0:
        return cur
    m_prev = float(prev.mean()) if prev_mean is None else prev_mean
    return cv2.convertScaleAbs(cur, alpha=m_prev / m_cur)


def fit_foe(p0, p1):
    """
    Least-squares Focus of Expansion of flow vectors p0 -> p1 (N x 2 each).

    Minimises sum ((p1 - p0) x (e - p0))^2, the squared distances of e to the lines
    through the vectors weighted by their squared lengths (Takeda et al.). Returns
    (e, residuals) or (None, None) when the lines do not fix a point.

    Parameters
    ----------
    p0, p1 : ndarray, shape (N, 2)
        The vectors' start and end points (px).

    Returns
    -------
    e : ndarray, shape (2,) or None
        The Focus of Expansion (px).
    residuals : ndarray, shape (N,) or None
        Each vector's line's distance to it (px).

    """
    f = p1 - p0
    n = np.stack([-f[:, 1], f[:, 0]], 1)              # normals, |n| = |f|
    a = n.T @ n
    b = n.T @ (n * p0).sum(1)
    det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    if det <= 1e-8 * (a[0, 0] + a[1, 1]) ** 2:        # (near) parallel lines
        return None, None
    e = np.array([a[1, 1] * b[0] - a[0, 1] * b[1], a[0, 0] * b[1] - a[1, 0] * b[0]]) / det
    res = np.abs(((e - p0) * n).sum(1)) / np.maximum(np.hypot(*f.T), 1e-9)
    return e, res


HALF_MIN_VECTORS = 3            # fewer flow vectors in an image half: its tau is unknown


def column_taus(x, rates, width, n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the time-to-impact (s) of ``n`` equal-angle columns, left to right, and counts.

    As :func:`half_taus` for each column (:func:`lens.column_of`, sectors of fov / n):
    1 / the median expansion rate of the vectors that look into it; NaN with fewer than
    HALF_MIN_VECTORS vectors there.
    The rates are the translational part's: the yaw's row field is taken out before the
    FoE fit (``flow_model`` row_corrected).

    Parameters
    ----------
    x : ndarray
        The vectors' columns (px).
    rates : ndarray
        Their expansion rates (1/s).
    width : int
        The image width (px).
    n : int
        The number of columns.
    fov_horizontal_deg : float
        The horizontal field of view (deg).

    Returns
    -------
    taus : ndarray, shape (n,)
        Each column's time-to-impact (s; negative = receding).
    counts : ndarray of int, shape (n,)
        The vectors in each column.

    """
    k = column_of(x, width, n, fov_horizontal_deg)
    counts = np.bincount(k, minlength=n)
    taus = np.full(n, NAN)
    for j in np.flatnonzero(counts >= HALF_MIN_VECTORS):
        rate = float(fast_median(rates[k == j]))
        taus[j] = 1.0 / rate if rate != 0 else math.inf
    return taus, counts


def half_taus(x, rates, width):
    """
    Return the time-to-impact (s) of the left and the right image half.

    ``x`` are the vectors' columns (px) and ``rates`` their expansion rates
    delta d / (d dt) = 1 / tau_hat (1/s). Each half's tau is 1 / the median rate of the
    vectors whose column lies in it (left: x < W / 2): the median of the rates, not of
    the taus, because a far or receding point has a rate near or below 0 and a tau that
    jumps between +-inf. Negative = the half recedes; NaN = fewer than HALF_MIN_VECTORS
    vectors there. Where a wall is nearer on one side, that half expands faster.

    Parameters
    ----------
    x : ndarray
        The vectors' columns (px).
    rates : ndarray
        Their expansion rates (1/s).
    width : int
        The image width (px).

    Returns
    -------
    tuple of float
        tau of the left and of the right half (s).

    """
    out = []
    for half in (x < width / 2, x >= width / 2):
        if half.sum() < HALF_MIN_VECTORS:
            out.append(NAN)
            continue
        rate = float(fast_median(rates[half]))
        out.append(1.0 / rate if rate != 0 else math.inf)
    return tuple(out)


def _polyfit(x, y, deg):
    """Least-squares polynomial (highest power first), by the normal equations."""
    v = np.vander(x, deg + 1)
    ridge = _RIDGE[deg] if deg < len(_RIDGE) else 1e-12 * np.eye(deg + 1)
    return np.linalg.solve(v.T @ v + ridge, v.T @ y)


_RIDGE = [1e-12 * np.eye(d + 1) for d in range(8)]


def _robust_polyfit(x, y, deg, rounds=2):
    coef = _polyfit(x, y, deg)
    for _ in range(rounds):
        res = y - np.polyval(coef, x)
        keep = np.abs(res) < 3 * (fast_median(np.abs(res)) * 1.4826 + 1e-6)
        if keep.sum() <= deg + 3:
            break
        coef = _polyfit(x[keep], y[keep], deg)
    return coef


def horizontal_row_field(p0, p1, w, h, max_degree=3):
    """
    Return, per vector, the horizontal flow that is not expansion: yaw plus row shifts.

    The DelFly's camera reads rows out one after another while the wings beat, so every
    row is shifted sideways by its own amount (paper fig. 2); a yaw adds the same shift to
    every row. Rows do not move vertically, so the expansion rate ``a`` is fitted robustly
    to the vertical flow (v = a (y - y_e)); the horizontal flow minus the expansion about
    the image centre, a (x - c_x), is then fitted with a smooth (cubic) function of the
    row. Without deformation this is the constant yaw shift: the paper's median f_x, freed
    of the bias that an uneven spread of features around the FoE gives it.

    Parameters
    ----------
    p0, p1 : ndarray, shape (N, 2)
        The vectors' start and end points (px).
    w, h : int
        The image size (px).
    max_degree : int
        The highest degree of the row polynomial.

    Returns
    -------
    ndarray, shape (N,)
        Each vector's horizontal flow of yaw and row shift (px a frame).

    """
    cx, cy = w / 2 - 0.5, h / 2 - 0.5
    n = len(p0)
    u = p1[:, 0] - p0[:, 0]
    v = p1[:, 1] - p0[:, 1]
    a = 0.0
    if np.ptp(p0[:, 1]) > 0.1 * h:
        a = float(_robust_polyfit(p0[:, 1] - cy, v, 1)[0])
    r = u - a * (p0[:, 0] - cx)
    yn = (p0[:, 1] - cy) / h
    deg = int(min(max_degree, max(0, n // 10 - 1)))
    if np.ptp(yn) < 0.2:
        deg = 0
    return np.polyval(_robust_polyfit(yn, r, deg), yn)
