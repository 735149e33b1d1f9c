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
What the camera saw at each heading over the last seconds: a side beyond the image.

The camera sees +-30.65 deg; a turn of 1-3 s sweeps 60-180 deg. A side judged from the
image of the moment knows only what is within its view, and after a turn away from a
wall that wall is out of it. :class:`HeadingMemory` keeps, for the recent images, the
nearness (1 / tau, 1/s) of each image half at the heading the half looked at, the
heading being the integral of the optic flow's yaw rate on the images' capture stamps
(REP 103: positive = to the left); :meth:`HeadingMemory.sides` then gives the mean
nearness seen in a sector to the left and to the right of the heading of now (each
observation at most MAX_NEARNESS, so that one noisy vector cannot outweigh the rest). A wall
turned away from stays in the memory on its side, so the next turn does not swing back
into it. No rclpy.
"""

from collections import deque
import math

import numpy as np

from .decisions import NAN
from ..cues import nearness
MIN_SEEN = 4                           # fewer observations in a sector: its nearness is NaN
MAX_NEARNESS = 4.0                     # 1/s: nearer than 0.25 s counts as 0.25 s (noise)
MAX_GAP_S = 0.5                        # s: a longer gap between images ends the memory


class HeadingMemory:
    """
    The image halves' nearness by the heading they looked at, for the last ``horizon`` s.

    Parameters
    ----------
    horizon : float
        How long an observation is kept (s, capture stamps).

    """

    def __init__(self, horizon):
        self.horizon = float(horizon)
        self.heading = 0.0           # rad, integrated yaw rate since the first image
        self.stamp = None
        self.seen = deque()          # (stamp, heading, nearness)

    def reset(self):
        """Forget everything (stale inputs, time running backwards)."""
        self.heading, self.stamp = 0.0, None
        self.seen.clear()

    def add(self, image):
        """
        Integrate the image's yaw rate and keep its halves' nearness at their headings.

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        """
        if self.stamp is not None:
            dt = image.stamp - self.stamp
            if dt <= 0:
                return                                # an image older than the last one
            if dt > MAX_GAP_S:
                self.reset()
            elif math.isfinite(image.yaw_rate):
                self.heading += image.yaw_rate * dt
        self.stamp = image.stamp
        bearing = image.half_bearing          # rad: the lens's, as the image was decided
        for offset, tau in ((bearing, image.tau_left), (-bearing, image.tau_right)):
            near = nearness(tau)
            if math.isfinite(near):
                self.seen.append((image.stamp, self.heading + offset,
                                  min(near, MAX_NEARNESS)))
        while self.seen and self.seen[0][0] < image.stamp - self.horizon:
            self.seen.popleft()

    def sides(self, inner, outer):
        """
        Return the mean nearness (1/s) seen to the left and to the right of now.

        Parameters
        ----------
        inner, outer : float
            The sector on each side, as angles off the heading of now (rad,
            0 <= inner < outer <= pi).

        Returns
        -------
        tuple of float
            Left, right; NaN for a sector with fewer than MIN_SEEN observations.

        """
        if not self.seen:
            return NAN, NAN
        seen = np.asarray(self.seen)
        off = np.angle(np.exp(1j * (seen[:, 1] - self.heading)))   # wrapped to (-pi, pi]
        out = []
        for sign in (1.0, -1.0):
            m = (sign * off >= inner) & (sign * off <= outer)
            out.append(float(np.mean(seen[m, 2])) if m.sum() >= MIN_SEEN else NAN)
        return tuple(out)
