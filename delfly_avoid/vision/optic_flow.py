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
Optic-flow time-to-impact (paper section 3.1): tau_OF, sigma_OF and the yaw rate.

Shi-Tomasi corners are tracked between consecutive frames with pyramidal Lucas-Kanade
(OpenCV), with a forward-backward check. The yaw rate is the paper's
psi_dot = (median f_x / W) * FOV_h per frame, times the frame rate (REP 103: positive =
turning left, seen from above, when the scene flows to the right). By default
(``flow_model='row_corrected'``) the horizontal flow that is not expansion, yaw plus the
row shifts of the DelFly's line-by-line read-out (paper fig. 2), is fitted as a smooth
function of the row and removed before the Focus of Expansion is fitted by least squares
(Takeda et al.: every flow vector is a line through the FoE); ``'raw'`` fits the FoE
to the raw vectors, as the paper does, letting yaw shift the FoE. Each vector gives
tau_hat = d_e,t / delta d_e,t frames; tau_OF is the median, sigma_OF the standard
deviation, in seconds from the real frame interval. The published yaw rate is the mean
over the last ``yaw_window`` frames (default 5): the wing-beat wobble of the read-out
(about 12 Hz against 30 Hz frames) adds a per-frame apparent yaw that this averages out;
``yaw_window = 1`` gives the paper's per-frame value. Before tracking, each frame's gain
is matched to the previous frame's (``brightness_compensation``, see
:func:`match_brightness`). No rclpy in this module.
"""

from collections import deque
from dataclasses import dataclass, field
import math
import warnings

import cv2
import numpy as np

from .flow_geometry import (column_taus, fast_median, fit_foe, half_taus,
                            horizontal_row_field, match_brightness)
from .images import resize_gray
from .lens import FOV_HORIZONTAL_DEG, Lens, lens_of
from ..base.configs import config_from, field_default
from ..base.spec import Param, RATE
from ..cues import FlowOutput

NAN = float('nan')


# flow_model's old spellings, taken with a FutureWarning for one release
OLD_FLOW_MODELS = {'paper': 'raw'}


@dataclass
class FlowConfig:
    """Tuning of the optic-flow estimator (the defaults; the node parameters take them)."""

    max_features: int = 100
    min_features: int = 40
    quality_level: float = 0.01
    min_distance: float = 5.0
    window_size: int = 21
    pyramid_levels: int = 3
    fb_threshold: float = 1.0
    min_vectors: int = 8
    fov_horizontal_deg: float = FOV_HORIZONTAL_DEG
    lens_model: str = 'pinhole'   # or 'equidistant': a wide-angle lens (lens.Lens)
    tau_fov_deg: float = 0.0      # deg: tau_OF from the vectors within this field (0 = all)
    image_width: int = 160
    image_height: int = 120
    flow_model: str = 'row_corrected'
    yaw_window: int = 5
    nominal_rate_hz: float = 30.0
    brightness_compensation: bool = True
    max_gap: float = 1.0          # s; a longer gap between frames restarts tracking
    profile_columns: int = 5      # columns of the nearness profile (optic_flow/columns)
    # 'lk': pyramidal Lucas-Kanade (the node's); 'dis': dense inverse search, a probe's
    # (bench.flow_settings), not a node parameter
    tracker: str = 'lk'

    def __post_init__(self):
        """Take an old spelling of ``flow_model`` with a FutureWarning (one release)."""
        if self.flow_model in OLD_FLOW_MODELS:
            new = OLD_FLOW_MODELS[self.flow_model]
            warnings.warn(f'flow_model {self.flow_model!r} is now {new!r}; the old name goes '
                          'in the next release', FutureWarning, stacklevel=3)
            self.flow_model = new

    @classmethod
    def from_params(cls, values):
        """
        Build from a node's parameter dict (unknown keys ignored).

        Parameters
        ----------
        values : dict
            optic_flow's parameters by name.

        Returns
        -------
        FlowConfig
            The config (its ``check`` says whether it is consistent).

        """
        return config_from(cls, values)


@dataclass
class FlowEstimate:
    """One frame's result; NaN fields mean 'no estimate', with the reason."""

    tau: float = NAN              # s, negative = receding
    tau_sigma: float = NAN        # s
    yaw_rate: float = NAN         # rad/s, REP 103 (positive = left)
    foe: tuple = (NAN, NAN)       # px in the W x H frame
    tau_left: float = NAN         # s: the time-to-impact of the left image half ...
    tau_right: float = NAN        # ... and of the right one (see :func:`half_taus`)
    # the nearness profile: each column's time-to-impact (s, left to right; NaN = too few
    # vectors there) and its vectors (:func:`column_taus`)
    tau_columns: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False,
                                    compare=False)
    column_vectors: np.ndarray = field(default_factory=lambda: np.empty(0, int), repr=False,
                                       compare=False)
    vectors: int = 0
    dt: float = NAN
    reason: str = ''
    taus: np.ndarray = field(default_factory=lambda: np.empty(0), repr=False)
    # the tracked points (px, k x 2) in the earlier and in this frame: what the overlay draws
    p0: np.ndarray = field(default=None, repr=False, compare=False)
    p1: np.ndarray = field(default=None, repr=False, compare=False)

    @property
    def valid(self):
        """Return True when tau_OF is a number."""
        return math.isfinite(self.tau)


class OpticFlow:
    """Stateful estimator: feed frames in time order with :meth:`update`."""

    def __init__(self, config=None):
        self.config = config or FlowConfig()
        c = self.config
        # the camera's projection (ValueError for a lens that cannot be)
        self.lens = lens_of(c.fov_horizontal_deg, c.lens_model, c.image_width, c.image_height)
        self.reset()

    def reset(self):
        """Forget the previous frame and the tracked points."""
        self._prev = None
        self._prev_t = None
        self._pts = None
        self._prev_mean = None       # the previous frame's mean brightness, once known
        self._yaws = deque(maxlen=max(1, int(self.config.yaw_window)))
        self._dis = None

    def _detect(self, gray):
        c = self.config
        pts = cv2.goodFeaturesToTrack(gray, maxCorners=c.max_features,
                                      qualityLevel=c.quality_level,
                                      minDistance=c.min_distance, blockSize=5)
        return None if pts is None else pts.reshape(-1, 2).astype(np.float32)

    def _track(self, prev, cur, pts):
        if self.config.tracker == 'dis':
            return self._track_dense(prev, cur, pts)
        c = self.config
        lk = {'winSize': (c.window_size, c.window_size), 'maxLevel': c.pyramid_levels,
              'criteria': (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 20, 0.03)}
        p0 = pts.reshape(-1, 1, 2)
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(prev, cur, p0, None, **lk)
        pb, st2, _ = cv2.calcOpticalFlowPyrLK(cur, prev, p1, None, **lk)
        p0, p1, pb = p0.reshape(-1, 2), p1.reshape(-1, 2), pb.reshape(-1, 2)
        fb = np.hypot(*(p0 - pb).T)
        h, w = cur.shape
        ok = ((st1.ravel() == 1) & (st2.ravel() == 1) & (fb < c.fb_threshold)
              & (p1[:, 0] >= 0) & (p1[:, 0] <= w - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= h - 1))
        return p0[ok].astype(np.float64), p1[ok].astype(np.float64)

    def _track_dense(self, prev, cur, pts):
        """
        Track by dense inverse-search flow (DIS), read at the corners: a probe's tracker.

        OpenCV's ultrafast preset with its finest scale at half resolution (the preset's
        quarter resolution is 4-7x Lucas-Kanade's tau error on the flights' frames; full
        resolution costs more than Lucas-Kanade): ``bench.flow_settings`` ``dis``. The
        backward check is a second dense flow, skipped when ``fb_threshold`` is 100 px or
        more (``dis1``).
        """
        c = self.config
        if self._dis is None:
            self._dis = cv2.DISOpticalFlow_create(cv2.DISOPTICAL_FLOW_PRESET_ULTRAFAST)
            self._dis.setFinestScale(1)
        flow = self._dis.calc(prev, cur, None)
        p0 = pts.reshape(-1, 2)
        at = cv2.remap(flow, p0[:, 0].reshape(1, -1), p0[:, 1].reshape(1, -1),
                       cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        p1 = p0 + at.reshape(-1, 2)
        ok = np.ones(len(p0), bool)
        if c.fb_threshold < 100:
            back = self._dis.calc(cur, prev, None)
            bk = cv2.remap(back, p1[:, 0].reshape(1, -1).astype(np.float32),
                           p1[:, 1].reshape(1, -1).astype(np.float32), cv2.INTER_LINEAR,
                           borderMode=cv2.BORDER_REPLICATE)
            ok = np.hypot(*(p1 + bk.reshape(-1, 2) - p0).T) < c.fb_threshold
        h, w = cur.shape
        ok &= (p1[:, 0] >= 0) & (p1[:, 0] <= w - 1) & (p1[:, 1] >= 0) & (p1[:, 1] <= h - 1)
        return p0[ok].astype(np.float64), p1[ok].astype(np.float64)

    def output(self, gray, estimate):
        """
        Return a frame's estimate as the cue table reads it (:class:`cues.FlowOutput`).

        What the optic_flow node publishes and the in-process engine decides on, the same.

        Parameters
        ----------
        gray : ndarray of uint8, shape (H, W)
            The frame the estimate is of.
        estimate : FlowEstimate
            :meth:`update`'s estimate of it.

        Returns
        -------
        cues.FlowOutput
            The frame's cue values, as the cue table reads them.

        """
        return FlowOutput(gray, estimate, self.config.image_width,
                          self.config.fov_horizontal_deg)

    def update(self, gray, t=None):
        """
        Track the features into a new frame and estimate the optic-flow cues.

        Parameters
        ----------
        gray : ndarray
            The frame (uint8 gray, any size: resized to the configured width x height).
        t : float, optional
            Its capture time (s); None = the previous one + 1 / nominal_rate_hz.

        Returns
        -------
        FlowEstimate
            tau_OF and sigma_OF (s), the yaw rate (rad/s, REP 103), the halves' tau (s);
            NaN with the reason when there is no estimate (the first frame, too few
            vectors).

        """
        c = self.config
        cur = resize_gray(np.asarray(gray, np.uint8), c.image_width, c.image_height)
        prev, prev_t = self._prev, self._prev_t
        if prev is not None and prev.shape != cur.shape:
            prev = None
        if prev is None:
            self._store(cur, t, None)
            return FlowEstimate(reason='first frame')
        if t is not None and prev_t is not None and t < prev_t:
            self._store(cur, t, None)
            return FlowEstimate(reason='time jumped back: tracking restarted')
        if t is None or prev_t is None or t == prev_t:
            dt = 1.0 / c.nominal_rate_hz
        else:
            dt = t - prev_t
        if dt > c.max_gap:
            self._store(cur, t, None)
            return FlowEstimate(reason=f'gap of {dt:.2f} s: tracking restarted')
        pts = self._pts
        if pts is None or len(pts) < c.min_features:
            pts = self._detect(prev)
        if pts is None or len(pts) == 0:
            self._store(cur, t, None)
            return FlowEstimate(dt=dt, reason='no features')
        mean = None
        seen = cur
        if c.brightness_compensation:
            mean = float(cur.mean())
            seen = match_brightness(cur, prev, self._prev_mean, mean)
        p0, p1 = self._track(prev, seen, pts)
        self._store(cur, t, p1.astype(np.float32), mean)
        est = self.estimate(p0, p1, dt)
        est.p0, est.p1 = p0, p1
        if math.isfinite(est.yaw_rate):
            self._yaws.append(est.yaw_rate)
            est.yaw_rate = float(np.mean(self._yaws))
        return est

    @property
    def frame(self):
        """Return the newest frame as tracked (W x H uint8), None before the first."""
        return self._prev

    def _store(self, cur, t, pts, mean=None):
        self._prev, self._prev_t, self._pts, self._prev_mean = cur, t, pts, mean

    def estimate(self, p0, p1, dt):
        """
        Turn matched points of two frames into tau_OF, sigma_OF and the yaw rate.

        Parameters
        ----------
        p0, p1 : ndarray, shape (k, 2)
            The points (px, x right, y down) in the earlier and the later frame.
        dt : float
            The time between the frames (s).

        Returns
        -------
        FlowEstimate

        """
        c = self.config
        n = len(p0)
        if n < c.min_vectors:
            return FlowEstimate(vectors=n, dt=dt, reason=f'only {n} flow vectors')
        if self.lens.distorted:
            return self._estimate_wide(p0, p1, dt)
        w, h = c.image_width, c.image_height
        fov = math.radians(c.fov_horizontal_deg)
        if c.flow_model == 'raw':
            # paper: f_x = median horizontal flow; the FoE fit absorbs the yaw shift
            yaw_rate = float(fast_median(p1[:, 0] - p0[:, 0])) / w * fov / dt
            q1 = p1
        else:
            g = horizontal_row_field(p0, p1, w, h)
            yaw_rate = float(fast_median(g)) / w * fov / dt
            q1 = p1.copy()
            q1[:, 0] -= g
        return self._tau(p0, q1, dt, yaw_rate, w)

    def _estimate_wide(self, p0, p1, dt):
        """
        :meth:`estimate` on a distorted (wide-angle) lens.

        A yaw turns every ray's bearing by the same angle, wherever it lands in the image:
        the frame's yaw is the median change of the vectors' bearings (atan of the ray's u),
        and the rays of the later frame are turned back exactly by the published yaw (the
        mean over ``yaw_window`` frames). The read-out's row shifts, which shift pixels,
        are then taken out in the lens's image as on a pinhole (``row_corrected``), and
        the expansion is measured as a pinhole of the same centre focal length sees it.
        """
        c, lens = self.config, self.lens
        u0, _ = lens.rays(p0[:, 0], p0[:, 1])
        u1, v1 = lens.rays(p1[:, 0], p1[:, 1])
        yaw_rate = float(fast_median(np.arctan(u1) - np.arctan(u0))) / dt
        phi = float(np.mean([*self._yaws, yaw_rate][-max(1, c.yaw_window):])) * dt
        den = math.cos(phi) + u1 * math.sin(phi)
        q1 = np.stack(lens.project((u1 * math.cos(phi) - math.sin(phi)) / den, v1 / den), 1)
        if c.flow_model != 'raw':
            q1[:, 0] -= horizontal_row_field(p0, q1, c.image_width, c.image_height)
        est = self._tau(lens.to_pinhole(p0), lens.to_pinhole(q1), dt, yaw_rate,
                        lens.pinhole_width())
        if all(map(math.isfinite, est.foe)):
            est.foe = tuple(float(v) for v in lens.from_pinhole([est.foe])[0])
        return est

    def _tau(self, p0, q1, dt, yaw_rate, width):
        c = self.config
        n = len(p0)
        e, res = fit_foe(p0, q1)
        if e is not None and n > c.min_vectors:     # one pass of outlier rejection
            mad = fast_median(res) * 1.4826 + 1e-6
            keep = res < max(3 * mad, 0.5)
            if keep.sum() >= c.min_vectors:
                p0, q1 = p0[keep], q1[keep]
                e, _ = fit_foe(p0, q1)
        if e is None:
            return FlowEstimate(yaw_rate=yaw_rate, vectors=n, dt=dt,
                                reason='flow lines do not fix a FoE')
        d0 = np.hypot(*(p0 - e).T)
        d1 = np.hypot(*(q1 - e).T)
        dd = d1 - d0
        ok = np.abs(dd) > 1e-9
        if ok.sum() < c.min_vectors:
            return FlowEstimate(yaw_rate=yaw_rate, foe=tuple(e), vectors=n, dt=dt,
                                reason='no expansion')
        taus = d0[ok] / dd[ok] * dt
        x, rates = p0[ok, 0], dd[ok] / d0[ok] / dt
        tau_left, tau_right = half_taus(x, rates, width)
        columns, counts = column_taus(x, rates, width, c.profile_columns,
                                      c.fov_horizontal_deg)
        if 0 < c.tau_fov_deg < c.fov_horizontal_deg:
            # tau_OF and sigma_OF from the vectors that look within +-tau_fov_deg / 2
            reach = (width / 2) * (math.tan(math.radians(c.tau_fov_deg) / 2) /
                                   math.tan(math.radians(c.fov_horizontal_deg) / 2))
            taus = taus[np.abs(x - width / 2) <= reach]
            if len(taus) < c.min_vectors:
                return FlowEstimate(yaw_rate=yaw_rate, foe=(float(e[0]), float(e[1])),
                                    vectors=int(len(p0)), dt=dt, tau_left=tau_left,
                                    tau_right=tau_right, tau_columns=columns,
                                    column_vectors=counts,
                                    reason=f'only {len(taus)} vectors within tau_fov_deg')
        return FlowEstimate(tau=float(fast_median(taus)), tau_sigma=float(np.std(taus)),
                            yaw_rate=yaw_rate, foe=(float(e[0]), float(e[1])),
                            vectors=int(len(p0)), dt=dt, taus=taus,
                            tau_left=tau_left, tau_right=tau_right, tau_columns=columns,
                            column_vectors=counts)


def _default(name):
    return field_default(FlowConfig, name)


def _odd(value):
    return None if value % 2 == 1 else f'window_size must be odd, got {value}'


# optic_flow's parameters of the estimator (the node adds the overlay's)
PARAMS = (
    Param('max_features', _default('max_features'),
          'Shi-Tomasi corners detected when tracking is (re)started.',
          lo=4, hi=5000),
    Param('min_features', _default('min_features'),
          'Re-detect corners when fewer tracked points survive.',
          lo=3, hi=5000),
    Param('quality_level', _default('quality_level'),
          'Shi-Tomasi quality level (relative to the best corner).',
          lo=1e-6, hi=1.0),
    Param('min_distance', _default('min_distance'),
          'Minimum distance between detected corners.', lo=0.0,
          hi=100.0, unit='px'),
    Param('window_size', _default('window_size'),
          'Lucas-Kanade search window (odd).', lo=3, hi=101, check=_odd,
          unit='px'),
    Param('pyramid_levels', _default('pyramid_levels'),
          'Lucas-Kanade pyramid levels above the base image.', lo=0,
          hi=8),
    Param('fb_threshold', _default('fb_threshold'),
          'Forward-backward tracking error above which a vector is '
          'rejected.', lo=0.01, hi=100.0, unit='px'),
    Param('min_vectors', _default('min_vectors'),
          'Fewest valid flow vectors for an estimate (else NaN).', lo=3,
          hi=5000),
    Param('fov_horizontal_deg', _default('fov_horizontal_deg'),
          'Horizontal field of view of the camera (MO-S588: '
          '61.3 deg).', lo=1.0, hi=179.0, unit='deg'),
    Param('lens_model', _default('lens_model'),
          "The camera's projection: pinhole (the DelFly's MO-S588) or equidistant (a "
          'wide-angle lens, its radial distortion undone before the expansion is '
          'measured; lens.Lens). A field of view the model cannot have is refused.',
          choices=Lens.MODELS),
    Param('tau_fov_deg', _default('tau_fov_deg'),
          'The centred field of view whose vectors give tau_OF and sigma_OF (a wide lens: '
          "the DelFly's 61.3 deg keeps the walls beside the path out of the detection; "
          'the halves and the columns take every vector); 0 = the whole image.',
          lo=0.0, hi=179.0, unit='deg'),
    Param('image_width', _default('image_width'),
          'Width W the frame is resized to (paper: 160).', lo=16,
          hi=4096, unit='px'),
    Param('image_height', _default('image_height'),
          'Height H the frame is resized to (paper: 120).', lo=16,
          hi=4096, unit='px'),
    Param('flow_model', _default('flow_model'),
          'row_corrected: remove yaw and the row shifts of '
          'the line-by-line read-out (a smooth fit per row) before the FoE fit; raw: '
          "the paper's plain FoE fit on the raw vectors ('paper', its old name, is taken "
          'with a warning for one release).', choices=('row_corrected', 'raw', 'paper')),
    Param('yaw_window', _default('yaw_window'),
          'Frames averaged into the published yaw rate: the wing-beat '
          'wobble of the read-out adds per-frame apparent yaw (1 = the paper, per frame).',
          lo=1, hi=100),
    Param('nominal_rate_hz', _default('nominal_rate_hz'),
          'Frame rate assumed when header stamps are missing or '
          'equal.', **RATE),
    Param('brightness_compensation', _default('brightness_compensation'),
          "Match each frame's mean brightness to the "
          "previous frame's before tracking: a flickering gain otherwise reads as an "
          'expansion on low-texture walls (false: the plain Lucas-Kanade of the paper).'),
    Param('profile_columns', _default('profile_columns'),
          'Equal image columns of the nearness profile (optic_flow/columns): each '
          "column's time-to-impact from the translational flow of the vectors in it.",
          lo=1, hi=64),
)
