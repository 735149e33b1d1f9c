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
The simulator's truth, and the pilot that flies the camera's cues with some made true.

The free distance on the body's path, each image column's true time-to-impact.

The oracles (:mod:`.oracle`) and the probes (``tools/bench``: truth_cues, halves) measure
on this truth. :class:`TruthCues` makes the pilot of a flight
(:func:`delfly_avoid.sim.lockstep.fly`, ``FlightConfig.pilot``) that ``bench.truth_cues``
flies: the camera's pilot with the named optic-flow cues replaced, image by image, by the
truth. A probe, never a flight mode of the product.
"""

from dataclasses import dataclass, replace
import math

import numpy as np

from .lockstep import CameraPilot
from ..control.polar_map import FULL_VECTORS
from ..vision.lens import column_bearings, FOV_HORIZONTAL_DEG


TRUTH_CUES = ('tau', 'halves', 'yaw', 'columns')
PATH_HALF_WIDTH = 0.25         # m: the body's path, the side rays' offset
PROFILE_COLUMNS = 5            # the optic flow's profile_columns default, when none came


def path_distance(room, state, half_width=PATH_HALF_WIDTH):
    """
    Return the free distance (m) along the heading of the body's path, not its centre line.

    The least of three parallel rays: the centre line and ``half_width`` m to either side
    (0: the centre line only).
    """
    d = room.distance_ahead(state.x, state.y, state.yaw)
    if half_width > 0:
        ox, oy = -math.sin(state.yaw) * half_width, math.cos(state.yaw) * half_width
        d = min(d, room.distance_ahead(state.x + ox, state.y + oy, state.yaw),
                room.distance_ahead(state.x - ox, state.y - oy, state.yaw))
    return d


def true_halves(room, x, y, yaw, speed, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the true time-to-impact (s) of the left and the right image half at a pose.

    The free distance along each half's centre bearing (yaw +- the lens's half bearing, one
    ray cast) times the bearing's cosine (the depth along the optical axis), over the speed:
    the two columns of :func:`true_columns`.
    """
    return tuple(float(t) for t in true_columns(room, x, y, yaw, speed, 2, fov_horizontal_deg))


def true_columns(room, x, y, yaw, speed, n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the true time-to-impact (s) of ``n`` equal-angle image columns, left to right.

    As :func:`true_halves` for each column of the nearness profile: the free distance along
    the column's centre bearing (:func:`~delfly_avoid.vision.lens.column_bearings`) times its
    cosine, over the speed; in the optic flow's order (``FlowEstimate.tau_columns``).
    """
    b = column_bearings(n, fov_horizontal_deg)[::-1]              # left to right
    d, _, _ = room.ray_hits(x, y, np.cos(yaw + b), np.sin(yaw + b))
    return d * np.cos(b) / speed


def true_cues(room, vehicle, which, columns=PROFILE_COLUMNS):
    """
    Return the simulator's truth for the optic-flow cues named in ``which`` (TRUTH_CUES).

    'tau': tau_OF = the time-to-impact of the body's path (:func:`path_distance`, s) and
    sigma_OF = 0; 'halves': each half's time-to-impact (:func:`true_halves`, s); 'yaw': the
    true yaw rate (rad/s); 'columns': the nearness profile's ``columns`` columns
    (:func:`true_columns`, s), each with a full column's vectors. A dict of the replaced
    ones (tau, tau_sigma, tau_left, tau_right, yaw_rate, tau_columns, column_vectors).
    """
    s, v = vehicle.state, vehicle.config.speed
    out = {}
    if 'tau' in which:
        out['tau'], out['tau_sigma'] = path_distance(room, s) / v, 0.0
    if 'halves' in which:
        out['tau_left'], out['tau_right'] = true_halves(room, s.x, s.y, s.yaw, v)
    if 'yaw' in which:
        out['yaw_rate'] = vehicle.total_yaw_rate()
    if 'columns' in which:
        out['tau_columns'] = true_columns(room, s.x, s.y, s.yaw, v, columns)
        out['column_vectors'] = np.full(columns, FULL_VECTORS)
    return out


class TruthCuesPilot(CameraPilot):
    """The camera's pilot with the optic-flow cues in ``which`` made true (TRUTH_CUES)."""

    def __init__(self, cfg, which):
        super().__init__(cfg)
        self.which = tuple(which)

    def estimate(self, world, t):
        """Return the optic flow's estimate with the cues named in :attr:`which` made true."""
        est = super().estimate(world, t)
        if not self.which:
            return est
        columns = len(est.tau_columns) or PROFILE_COLUMNS
        return replace(est, **true_cues(world.room, world.vehicle, self.which, columns))


@dataclass(frozen=True)
class TruthCues:
    """The (picklable) pilot of a flight on partly true cues: ``TruthCues(which)(cfg)``."""

    which: tuple

    def __call__(self, cfg):
        """Return the flight's pilot (:class:`TruthCuesPilot`)."""
        return TruthCuesPilot(cfg, self.which)
