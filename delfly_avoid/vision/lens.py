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
The DelFly's camera geometry, once: its field of view, where image halves and columns look.

The renderer (``sim/camera.py``), the optic flow (``FlowConfig.fov_horizontal_deg``) and
the controller (``ControlConfig.fov_horizontal_deg``: the heading memory keeps each half
at :func:`half_bearing` of the lens it is given) take it from here. No rclpy.
"""

import math

import numpy as np

FOV_HORIZONTAL_DEG = 61.3     # the MO-S588 camera of the DelFly II (paper sec. 4)
FOV_VERTICAL_DEG = 46.0


def half_bearing(fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the bearing (rad) of an image half's centre off the optical axis: fov / 4.

    Parameters
    ----------
    fov_horizontal_deg : float
        The horizontal field of view (deg).

    Returns
    -------
    float
        The bearing (rad).

    """
    return math.radians(fov_horizontal_deg) / 4


def column_bearings(n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the bearings (rad) of the centres of ``n`` equal-angle image columns, right to left.

    The field of view cut into ``n`` sectors of fov / n; in increasing order (REP 103: + =
    left), as a sensor_msgs/LaserScan lists its ranges from angle_min. For ``n`` = 2 the
    centres are :func:`half_bearing`'s.

    Parameters
    ----------
    n : int
        The number of columns.
    fov_horizontal_deg : float
        The horizontal field of view (deg).

    Returns
    -------
    ndarray, shape (n,)
        The bearings (rad), increasing (right to left).

    """
    fov = math.radians(fov_horizontal_deg)
    return -fov / 2 + (np.arange(n) + 0.5) * fov / n


def column_of(x, width, n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the equal-angle column (0 = left .. n - 1) of image columns ``x`` (px), a pinhole.

    A pixel at normalised position u (-1 = left edge, +1 = right edge) looks along
    atan(u tan(fov / 2)) to the right of the axis.

    Parameters
    ----------
    x : array_like
        Image columns (px).
    width : int
        The image width (px).
    n : int
        The number of equal-angle columns.
    fov_horizontal_deg : float
        The horizontal field of view (deg).

    Returns
    -------
    ndarray of int
        The column of each ``x``, 0 (left) to n - 1.

    """
    half = math.radians(fov_horizontal_deg) / 2
    u = (np.asarray(x, float) - width / 2) / (width / 2)
    right = np.arctan(u * math.tan(half))
    return np.clip(((right + half) * n / (2 * half)).astype(int), 0, n - 1)


class Lens:
    """
    A camera's projection: a pinhole, or a wide-angle lens with its radial distortion.

    ``model`` is ``'pinhole'`` (the DelFly's MO-S588: straight lines stay straight) or
    ``'equidistant'`` (a fisheye-like wide-angle lens: a ray ``theta`` off the optical axis
    lands ``f theta`` px from the image centre, so the image's edges are compressed and a
    120 deg field of view fits in 160 px). Pixel (x, y) is x right and y down from the top
    left corner; a pixel's centre is at (i + 0.5, j + 0.5). Normalised ray coordinates
    (u, v) are a ray's direction divided by its forward part (u right, v down): the
    pinhole image plane at 1 m.

    Parameters
    ----------
    fov_horizontal_deg : float
        The field of view across the image's width (deg).
    width, height : int
        The image size (px).
    model : {'pinhole', 'equidistant'}
        The projection.
    fov_vertical_deg : float, optional
        A pinhole's vertical field of view (deg; default: square pixels). An equidistant
        lens has square pixels.

    """

    MODELS = ('pinhole', 'equidistant')

    def __init__(self, fov_horizontal_deg=FOV_HORIZONTAL_DEG, width=160, height=120,
                 model='pinhole', fov_vertical_deg=None):
        if model not in self.MODELS:
            raise ValueError(f'lens model {model!r} is not one of {", ".join(self.MODELS)}')
        half = math.radians(fov_horizontal_deg) / 2
        if not 0 < half < (math.pi / 2 if model == 'pinhole' else math.radians(80)):
            raise ValueError(f'a {model} lens cannot see {fov_horizontal_deg} deg across')
        self.fov_horizontal_deg, self.model = float(fov_horizontal_deg), model
        self.width, self.height = int(width), int(height)
        self.cx, self.cy = self.width / 2, self.height / 2
        if model == 'pinhole':
            self.fx = self.cx / math.tan(half)
            self.fy = (self.fx if fov_vertical_deg is None else
                       self.cy / math.tan(math.radians(fov_vertical_deg) / 2))
        else:
            self.fx = self.fy = self.cx / half            # px per rad
            if self.cy / self.fy > math.radians(80):
                raise ValueError('the image is too tall for an equidistant lens this wide')

    @property
    def distorted(self):
        """Return True when straight lines do not stay straight (not a pinhole)."""
        return self.model != 'pinhole'

    def rays(self, x, y):
        """
        Return the normalised ray coordinates (u, v) of pixel positions (x, y) (px).

        Known answer: on an equidistant lens a pixel ``r`` px from the centre looks
        ``r / f`` rad off the axis, so u**2 + v**2 = tan(r / f) ** 2.

        Parameters
        ----------
        x, y : array_like
            Pixel positions (px).

        Returns
        -------
        u, v : ndarray
            The normalised ray coordinates (tangents of the angles off the axis).

        """
        xn = (np.asarray(x, float) - self.cx) / self.fx
        yn = (np.asarray(y, float) - self.cy) / self.fy
        if not self.distorted:
            return xn, yn
        theta = np.hypot(xn, yn)
        with np.errstate(invalid='ignore', divide='ignore'):
            k = np.where(theta > 1e-12, np.tan(theta) / theta, 1.0)
        return xn * k, yn * k

    def project(self, u, v):
        """
        Return the pixel positions (x, y) of normalised ray coordinates: rays' inverse.

        Parameters
        ----------
        u, v : array_like
            Normalised ray coordinates.

        Returns
        -------
        x, y : ndarray
            Pixel positions (px).

        """
        u, v = np.asarray(u, float), np.asarray(v, float)
        if self.distorted:
            r = np.hypot(u, v)
            with np.errstate(invalid='ignore', divide='ignore'):
                k = np.where(r > 1e-12, np.arctan(r) / r, 1.0)
            u, v = u * k, v * k
        return self.cx + self.fx * u, self.cy + self.fy * v

    def pinhole_width(self):
        """Return the width (px) of the pinhole image of this lens's centre focal length."""
        return 2 * self.fx * math.tan(math.radians(self.fov_horizontal_deg) / 2)

    def to_pinhole(self, pts):
        """
        Return points (k x 2 px) as a pinhole of the same centre focal length sees them.

        The pinhole image is :meth:`pinhole_width` px wide with the same field of view, its
        centre at half that width (x) and at this image's centre row (y); on a pinhole lens
        the points are returned unchanged.

        Parameters
        ----------
        pts : array_like, shape (k, 2)
            Points in this lens's image (px).

        Returns
        -------
        ndarray, shape (k, 2)
            The same points in the pinhole image (px).

        """
        pts = np.asarray(pts, float)
        if not self.distorted:
            return pts
        u, v = self.rays(pts[:, 0], pts[:, 1])
        return np.stack([self.pinhole_width() / 2 + self.fx * u, self.cy + self.fy * v], 1)

    def from_pinhole(self, pts):
        """
        Return :meth:`to_pinhole`'s points in this lens's image (px): its inverse.

        Parameters
        ----------
        pts : array_like, shape (k, 2)
            Points in the pinhole image (px).

        Returns
        -------
        ndarray, shape (k, 2)
            The same points in this lens's image (px).

        """
        pts = np.asarray(pts, float)
        if not self.distorted:
            return pts
        x, y = self.project((pts[:, 0] - self.pinhole_width() / 2) / self.fx,
                            (pts[:, 1] - self.cy) / self.fy)
        return np.stack([x, y], 1)


# The lenses a flight can name (``--lens``, the sim launch file's ``lens``): the
# parameters each sets, optic_flow's names (:func:`camera_lens` builds the renderer's).
LENSES = {
    'delfly': {'fov_horizontal_deg': FOV_HORIZONTAL_DEG, 'lens_model': 'pinhole'},
    # tau_OF from the centre 80 deg: chosen on training rooms (docs/simulator.md)
    'wide': {'fov_horizontal_deg': 120.0, 'lens_model': 'equidistant', 'tau_fov_deg': 80.0},
}


def lens_of(fov_horizontal_deg=FOV_HORIZONTAL_DEG, lens_model='pinhole', width=160,
            height=120):
    """
    Return the Lens of a field of view and model; the DelFly's keeps its 46 deg height.

    Parameters
    ----------
    fov_horizontal_deg : float
        The horizontal field of view (deg).
    lens_model : str
        'pinhole' or 'equidistant'.
    width, height : int
        The image size (px).

    Returns
    -------
    Lens
        The lens.

    """
    vertical = (FOV_VERTICAL_DEG if lens_model == 'pinhole'
                and fov_horizontal_deg == FOV_HORIZONTAL_DEG else None)
    return Lens(fov_horizontal_deg, width, height, lens_model, vertical)


def camera_lens(name):
    """
    Return the Lens of a lens of :data:`LENSES` by its name (the simulator's camera).

    Parameters
    ----------
    name : str
        A key of :data:`LENSES` ('delfly', 'wide').

    Returns
    -------
    Lens
        The simulator camera's lens.

    """
    values = LENSES[name]
    return lens_of(values['fov_horizontal_deg'], values['lens_model'])
