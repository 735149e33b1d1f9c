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
A nearness map around the MAV: an egocentric polar histogram over +-180 deg.

Each decided image's nearness profile (the optic flow's columns, ``tau_columns``,
right to left at :func:`~delfly_avoid.vision.lens.column_bearings` of the image's lens) is
written into the bins of the headings its columns looked along, the heading being the
yaw rate integrated on the capture stamps (REP 103: + = left). PX4's local planner's
rule: what is in view overwrites its bins; what is out of view is kept, its confidence
falling with its age, and forgotten after ``keep_s``. Each bin carries its nearness
(1 / tau, 1/s; 0 for a receding column), the stamp it was seen at and a confidence in
[0, 1] (the column's vectors, :data:`FULL_VECTORS` or more = 1, times the age factor).

On the map: :meth:`PolarMap.escape`, the escape direction opposite the confidence-weighted
vector sum of nearness (Bertrand, Lindemann & Egelhaaf 2015), and
:meth:`PolarMap.free_valley`, the nearest valley of free bins on one side wide enough to
fly into (VFH+), the heading a turn should end at. No rclpy.
"""

import math

import numpy as np

from .memory import MAX_GAP_S, MAX_NEARNESS
from .points import aged_confidence, HeldPoints
from ..vision.lens import column_bearings

NAN = math.nan
FULL_VECTORS = 10          # flow vectors in a column for full confidence


def wrap(angle):
    """
    Return an angle (rad) wrapped to (-pi, pi].

    Parameters
    ----------
    angle : float or ndarray
        An angle (rad).

    Returns
    -------
    float or ndarray
        The angle in (-pi, pi].

    """
    return -((-np.asarray(angle, float) + math.pi) % (2 * math.pi) - math.pi)


class PolarMap:
    """
    Nearness by heading, in ``bin_deg`` bins round the MAV, kept for ``keep_s``.

    Parameters
    ----------
    bin_deg : float
        The bins' width (deg); 360 / bin_deg bins.
    keep_s : float
        How long a bin out of view is kept (s, capture stamps); its confidence falls
        linearly to 0 over it.

    """

    def __init__(self, bin_deg=5.0, keep_s=6.0):
        self.n = self.bins(bin_deg)
        self.width = 2 * math.pi / self.n
        self.centres = wrap(np.arange(self.n) * self.width)    # world headings (rad)
        self.keep_s = float(keep_s)
        self.reset()

    @staticmethod
    def bins(bin_deg):
        """
        Return how many bins of ``bin_deg`` (deg) go round the MAV (at least 4).

        Parameters
        ----------
        bin_deg : float
            A bin's width (deg).

        Returns
        -------
        int
            The number of bins.

        """
        return max(4, int(round(360.0 / bin_deg)))

    def reset(self):
        """Forget everything (stale inputs, time running backwards, a gap)."""
        self.heading, self.stamp = 0.0, None
        self.nearness = np.full(self.n, NAN)
        self.seen = np.full(self.n, -math.inf)       # stamp each bin was last written
        self.quality = np.zeros(self.n)              # the vectors' confidence when written

    def _bins(self, heading, half_width):
        """Return the bins whose centres lie within ``half_width`` of ``heading``."""
        return np.flatnonzero(np.abs(wrap(self.centres - heading)) <= half_width + 1e-12)

    def _advance(self, image):
        """
        Move the map on to the image's stamp; return False for an image older than the last.

        The yaw rate integrated over the time since the last image (none where it is not a
        number); a gap longer than MAX_GAP_S forgets the map.
        """
        if self.stamp is not None:
            dt = image.stamp - self.stamp
            if dt <= 0:
                return False
            if dt > MAX_GAP_S:
                self.reset()
            else:
                self._move(dt, image.yaw_rate * dt if math.isfinite(image.yaw_rate) else 0.0)
        self.stamp = image.stamp
        return True

    def _move(self, dt, turn):
        """Turn the heading by ``turn`` (rad) over ``dt`` (s)."""
        self.heading += turn

    def add(self, image):
        """
        Integrate the image's yaw rate; write its columns into the bins in view.

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        """
        if not self._advance(image):
            return                                      # an image older than the last
        taus = image.get('tau_columns', NAN)
        if np.ndim(taus) != 1 or len(taus) == 0:
            return                                      # no profile: heading only
        vectors = np.asarray(image.get('column_vectors', np.full(len(taus), FULL_VECTORS)))
        bearings = column_bearings(len(taus), image.fov_horizontal_deg)   # right to left
        half = math.radians(image.fov_horizontal_deg) / len(taus) / 2
        for tau, count, bearing in zip(taus, vectors, bearings):
            if not math.isfinite(tau):
                continue                                # too few vectors: what was stays
            near = min(1.0 / tau, MAX_NEARNESS) if tau > 0 else 0.0
            k = self._bins(self.heading + bearing, half)
            self.nearness[k] = near
            self.seen[k] = image.stamp
            self.quality[k] = min(1.0, count / FULL_VECTORS)

    def confidence(self, now=None):
        """
        Return each bin's confidence now: its quality times (1 - age / keep_s), >= 0.

        Parameters
        ----------
        now : float, optional
            The time (s, capture stamps; default: the newest image's).

        Returns
        -------
        ndarray
            Each bin's confidence in [0, 1].

        """
        now = self.stamp if now is None else now
        if now is None:
            return np.zeros(self.n)
        return aged_confidence(self.quality, self.seen, now, self.keep_s)

    def egocentric(self):
        """Return (bearing off the heading of now (rad), nearness, confidence) of each bin."""
        conf = self.confidence()
        near = np.where(conf > 0, self.nearness, NAN)
        return wrap(self.centres - self.heading), near, conf

    def escape(self):
        """
        Return the escape bearing (rad, off the heading): opposite the nearness vector sum.

        The sum of each known bin's nearness times its confidence along its bearing;
        NaN when the map knows nothing near.
        """
        bearing, near, conf = self.egocentric()
        known = np.isfinite(near)
        w = near[known] * conf[known]
        sx, sy = np.sum(w * np.cos(bearing[known])), np.sum(w * np.sin(bearing[known]))
        if math.hypot(sx, sy) < 1e-9:
            return NAN
        return float(wrap(math.atan2(-sy, -sx)))

    def free_valley(self, sign, free_nearness, valley_deg, start_deg=0.0):
        """
        Return the bearing (rad, off the heading) of the nearest free valley on one side.

        Searching from ``start_deg`` off the heading towards ``sign`` (+1 left, -1 right)
        up to 180 deg: the first run of known bins with nearness below ``free_nearness``
        (1/s) at least ``valley_deg`` wide; its centre, signed. NaN when there is none.

        Parameters
        ----------
        sign : int
            +1 left, -1 right.
        free_nearness : float
            A bin whose nearness (1/s) is below this is free.
        valley_deg : float
            The narrowest run of free bins (deg).
        start_deg : float
            Look from this far off the heading on (deg).

        Returns
        -------
        float
            The valley's bearing (rad, signed), NaN when none is known.

        """
        bearing, near, _conf = self.egocentric()
        free = np.isfinite(near) & (near < free_nearness)
        order = np.argsort(sign * bearing)          # from the far other side to this side
        steps = sign * bearing[order]
        run = []
        need = max(1, int(math.ceil(math.radians(valley_deg) / self.width)))
        for k, off in zip(order, steps):
            if off < math.radians(start_deg) - 1e-12:
                continue
            if free[k]:
                run.append(off)
                if len(run) >= need:
                    return float(sign * (run[0] + run[-1]) / 2)
            else:
                run = []
        return NAN

    def blocked(self, sign, free_nearness, inner_deg=30.0, outer_deg=120.0, share=0.5):
        """
        Return whether one side (``sign``) is known to be near.

        At least ``share`` of its bins ``inner_deg``-``outer_deg`` off the heading are
        known and not free.

        Parameters
        ----------
        sign : int
            +1 left, -1 right.
        free_nearness : float
            A bin whose nearness (1/s) is below this is free.
        inner_deg, outer_deg : float
            The sector looked at, off the heading (deg).
        share : float
            The least share of its known bins that must be near.

        Returns
        -------
        bool
            Whether that side is known near.

        """
        bearing, near, _conf = self.egocentric()
        off = sign * bearing
        side = (off >= math.radians(inner_deg)) & (off <= math.radians(outer_deg))
        near_known = np.isfinite(near) & (near >= free_nearness)
        return bool(side.any() and near_known[side].mean() >= share)


FAR_S = 1000.0             # s of flight: where a free (receding) column's point is put


class MovingMap(PolarMap):
    """
    The same map, its nearness held where it was seen and moved with the flight.

    A bin of :class:`PolarMap` keeps its heading while the MAV flies on, so a wall seen
    30 deg ahead is still at 30 deg when the MAV passes it. Here each column writes a point
    where it looked, in seconds of flight: at range tau / cos(bearing) along the column's
    heading (tau is the column's depth over the speed), ``FAR_S`` for a free column. The
    MAV moves one second of flight a second along its heading (dead reckoning at its own
    forward speed, which the map need not know: it is the unit). A bin's nearness is
    1 / the range (s) of its nearest point now, its confidence that point's. What is in
    view overwrites: a new image drops the points its columns see again. The points are
    held in a :class:`~.points.HeldPoints`, the store the oracles' map of true hits also
    uses. The same ``egocentric``, ``escape``, ``free_valley`` and ``blocked``.
    """

    @property
    def keep_s(self):
        """How long a point is held (s); settable, as a plug-in's row is."""
        return self._keep_s

    @keep_s.setter
    def keep_s(self, value):
        self._keep_s = float(value)
        if hasattr(self, 'points'):
            self.points.keep_s = self._keep_s

    def reset(self):
        """Forget every point (stale inputs, time running backwards, a gap)."""
        super().reset()
        self.x = self.y = 0.0                       # s of flight, the map's own frame
        self.points = HeldPoints(self.keep_s)

    def _move(self, dt, turn):
        """Turn by ``turn`` (rad) and fly ``dt`` seconds of flight along the mean heading."""
        mid = self.heading + turn / 2
        self.x += dt * math.cos(mid)
        self.y += dt * math.sin(mid)
        self.heading += turn

    def add(self, image):
        """Integrate the yaw rate and the flight; replace the points the columns see again."""
        if not self._advance(image):
            return
        self.points.age_out(image.stamp)
        taus = np.asarray(image.get('tau_columns', NAN), float)
        if taus.ndim != 1 or len(taus) == 0:
            return
        vectors = np.asarray(image.get('column_vectors', np.full(len(taus), FULL_VECTORS)))
        bearings = column_bearings(len(taus), image.fov_horizontal_deg)   # right to left
        half = math.radians(image.fov_horizontal_deg) / len(taus) / 2
        ok = np.isfinite(taus)
        if not ok.any():
            return                                  # too few vectors: what was stays
        rel, _ = self._points_now()
        again = np.zeros(len(rel), bool)
        for b in bearings[ok]:
            again |= np.abs(wrap(rel - b)) <= half + 1e-12
        self.points.keep(~again)
        # each column's sector, a point a bin's width apart, on the plane of its depth
        m = max(2, int(math.ceil(2 * half / self.width)) + 1)
        b = (bearings[ok][:, None] + np.linspace(-half, half, m)[None, :]).ravel()
        tau = np.repeat(taus[ok], m)
        quality = np.repeat(np.minimum(1.0, np.asarray(vectors, float)[ok] / FULL_VECTORS), m)
        rng = np.where(tau > 0, np.maximum(tau, 1.0 / MAX_NEARNESS) / np.cos(b), FAR_S)
        w = self.heading + b
        self.points.add(image.stamp, self.x + rng * np.cos(w), self.y + rng * np.sin(w),
                        quality)

    def _points_now(self):
        """Return each point's bearing off the heading (rad) and range (s) now."""
        bearing, rng = self.points.polar_from(self.x, self.y)
        return wrap(bearing - self.heading), rng

    def confidence(self, now=None):
        """Return each bin's confidence now (that of its nearest point, aged)."""
        return self._bins_now(now)[2]

    def egocentric(self):
        """Return (bearing off the heading of now (rad), nearness, confidence) of each bin."""
        return self._bins_now()

    def _bins_now(self, now=None):
        now = self.stamp if now is None else now
        bearing = wrap(self.centres - self.heading)
        near, conf = np.full(self.n, NAN), np.zeros(self.n)
        if now is None or len(self.points) == 0:
            return bearing, near, conf
        rel, rng = self._points_now()
        pconf = self.points.confidence(now)
        live = pconf > 0
        if not live.any():
            return bearing, near, conf
        rel, rng, pconf = rel[live], rng[live], pconf[live]
        pnear = np.minimum(1.0 / np.maximum(rng, 1e-9), MAX_NEARNESS)
        k = np.round(wrap(rel + self.heading) / self.width).astype(int) % self.n
        o = np.lexsort((pnear, k))                    # by bin, the nearest point last
        ks = k[o]
        last = np.r_[ks[1:] != ks[:-1], True]
        near[ks[last]] = pnear[o][last]
        conf[ks[last]] = pconf[o][last]
        return bearing, near, conf
