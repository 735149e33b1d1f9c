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
Points seen, held in one frame until they age out: the store under every map of seen walls.

One store, two feeders by role. The package's :class:`~.polar_map.MovingMap` writes the
flow's columns into it in seconds of flight, in a frame it dead-reckons; the oracles'
:class:`~delfly_avoid.sim.oracle.SeenWalls` writes the true hits of the view into it in
metres, in the room's frame (what the same map holds with perfect perception and
odometry). Either reads it back as bearings and ranges from where the MAV is now. No rclpy.
"""

import numpy as np

AGE_TOLERANCE_S = 1e-9     # s: a point exactly ``keep_s`` old is still held


def aged_confidence(quality, seen, now, keep_s):
    """
    Return quality times (1 - age / keep_s), clipped to [0, 1]: what is seen fades.

    Parameters
    ----------
    quality : ndarray
        Each item's quality when it was seen, in [0, 1].
    seen : ndarray
        When each was seen (s).
    now : float
        The time (s).
    keep_s : float
        How long an item is held (s): its confidence is 0 by then.

    Returns
    -------
    ndarray
        Each item's confidence now.

    """
    return quality * np.clip(1 - (now - seen) / keep_s, 0.0, 1.0)


class HeldPoints:
    """
    Points (``a``, ``b``), each with the stamp it was seen at and a quality in [0, 1].

    ``a`` and ``b`` are the frame's coordinates (x and y, or a heading and a range for a
    map that does not move them); :meth:`polar_from` reads them as bearings and ranges.

    Parameters
    ----------
    keep_s : float
        How long a point is held after it was seen (s).

    """

    def __init__(self, keep_s):
        self.keep_s = float(keep_s)
        self.clear()

    def clear(self):
        """Forget every point."""
        self.a, self.b = np.empty(0), np.empty(0)
        self.seen, self.quality = np.empty(0), np.empty(0)

    def __len__(self):
        """Return how many points are held."""
        return len(self.a)

    def keep(self, mask):
        """
        Keep only the points where ``mask`` is True.

        Parameters
        ----------
        mask : ndarray of bool
            One per point held.

        """
        self.a, self.b = self.a[mask], self.b[mask]
        self.seen, self.quality = self.seen[mask], self.quality[mask]

    def age_out(self, now):
        """
        Drop the points seen more than ``keep_s`` before ``now``.

        Parameters
        ----------
        now : float
            The time (s).

        """
        self.keep(self.seen >= now - self.keep_s - AGE_TOLERANCE_S)

    def add(self, stamp, a, b, quality=1.0):
        """
        Hold new points, seen at ``stamp`` (s), after the ones held.

        Parameters
        ----------
        stamp : float
            When they were seen (s).
        a, b : ndarray
            Their coordinates in the store's frame.
        quality : float or ndarray
            Their quality in [0, 1] (one, or one per point).

        """
        a, b = np.asarray(a, float), np.asarray(b, float)
        self.a, self.b = np.r_[self.a, a], np.r_[self.b, b]
        self.seen = np.r_[self.seen, np.full(len(a), float(stamp))]
        self.quality = np.r_[self.quality, np.broadcast_to(np.asarray(quality, float), a.shape)]

    def polar_from(self, x, y):
        """
        Return each point's bearing (rad, in the store's frame) and range from (x, y).

        Parameters
        ----------
        x, y : float
            Where the MAV is, in the store's frame (its units).

        Returns
        -------
        bearing : ndarray
            Each point's bearing (rad, in (-pi, pi]).
        distance : ndarray
            Each point's range (the store's units).

        """
        dx, dy = self.a - x, self.b - y
        return np.arctan2(dy, dx), np.hypot(dx, dy)

    def confidence(self, now):
        """
        Return each point's quality times (1 - age / keep_s), clipped to [0, 1].

        Parameters
        ----------
        now : float
            The time (s).

        Returns
        -------
        ndarray
            Each point's confidence now.

        """
        return aged_confidence(self.quality, self.seen, now, self.keep_s)
