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
The oracles: pilots fed the simulator's truth, flown by the one flight loop.

No camera and no cue: each frame an oracle knows the true time-to-impact along the
heading and the free distance along any bearing (the room's ray cast). It detects a wall
when the time-to-impact is below ``detect_s`` (with ``width_m``, the least of three
parallel rays, the centre's and two ``width_m`` to either side: the body's path, not
only its centre line), and turns to the side whose free distance at +-``look_deg`` is
larger (``look_deg`` 0 = always right, as the paper's c = -0.8). With ``seen_s`` > 0 the
free distances come not from the room but from what the camera saw (:class:`SeenWalls`:
the wall points in its field of view over the last ``seen_s``, held in the room's frame,
a map with perfect perception and perfect odometry, or with ``seen_moving`` False kept at
the heading they were seen at, as a polar map's bins); a bearing it has not seen falls
back to the edges of the view of the moment. It turns with the short turn that the study
on the three shipped rooms found (at least ``turn_min_s`` 0.533 s, on while detected, at
most ``turn_max_s`` 0.941 s, |command| 0.813), or with ``clear_s`` at ``command`` until
the path ahead is free for ``clear_s`` of flight.

:class:`OracleFlight` makes an oracle the pilot of a flight (``FlightConfig.pilot``):
:func:`delfly_avoid.sim.lockstep.fly` flies it with the same vehicle model, drafts, start
poses, clock and collision rule as every flight; it sees no frames (the world is not
rendered), commands the vehicle straight (no radio), and, fed the truth, knows of a
relaunch (its turn ends there). The study that flies them is ``tools/bench/oracle.py``.
No rclpy.
"""

from dataclasses import dataclass
import math

import numpy as np

from .truth import path_distance
from ..control.points import HeldPoints
from ..control.polar_map import wrap
from ..vision.lens import FOV_HORIZONTAL_DEG

# the short turn of tune_controller's study on the three shipped rooms
SHORT_TURN = {'command': 0.813, 'turn_min_s': 0.533, 'turn_max_s': 0.941}


class SeenWalls:
    """
    The wall points the camera saw over the last ``keep_s``, in the room's frame.

    What a map fed by perfect perception holds with perfect odometry: each frame, the true
    hits of ``rays`` rays across the lens's field of view (``fov_deg``, deg), held in the
    package's own store of seen points (:class:`~delfly_avoid.control.points.HeldPoints`,
    in metres here, where the moving map holds the flow's columns in seconds of flight);
    the free distance along a bearing is the nearest held point within ``cone_deg`` of it.
    With ``moving`` False each hit keeps the heading and the range it was seen at instead,
    as a polar map's bins do (the MAV's flight since then not taken into account).

    Parameters
    ----------
    keep_s : float
        How long a point seen is kept (s).
    fov_deg : float
        The camera's horizontal field of view (deg).
    rays : int
        Rays cast across it a frame.
    cone_deg : float
        The half-width (deg) of the cone round a bearing whose kept points count.
    moving : bool
        Hold each hit where it was in the room (True) or at its heading and range.

    """

    def __init__(self, keep_s, fov_deg=FOV_HORIZONTAL_DEG, rays=121, cone_deg=3.0,
                 moving=True):
        self.cone = math.radians(cone_deg)
        half = math.radians(fov_deg) / 2
        self.bearings = np.linspace(-half, half, rays)
        self.moving = bool(moving)
        # the hits: (x m, y m) in the room, or (heading rad, range m)
        self.points = HeldPoints(keep_s)

    def see(self, room, state, t):
        """Keep the true hits of the view at pose ``state`` (stamp ``t``, s)."""
        b = state.yaw + self.bearings
        d, _, _ = room.ray_hits(state.x, state.y, np.cos(b), np.sin(b))
        ok = np.isfinite(d)
        if self.moving:
            self.points.add(t, state.x + d[ok] * np.cos(b[ok]),
                            state.y + d[ok] * np.sin(b[ok]))
        else:
            self.points.add(t, b[ok], d[ok])
        self.points.age_out(t)

    def free_distance(self, x, y, bearing):
        """Return the distance (m) to the nearest kept point near ``bearing`` (rad), NaN unseen."""
        if not len(self.points):
            return math.nan
        if self.moving:
            a, b = self.points.polar_from(x, y)
        else:
            a, b = self.points.a, self.points.b
        off = np.abs(wrap(a - bearing))
        near = off <= self.cone
        return float(np.min(b[near])) if near.any() else math.nan


@dataclass(frozen=True)
class Oracle:
    """One oracle controller: when it detects, which side it takes, how it turns."""

    detect_s: float = 2.0                 # s: true time-to-impact that starts a turn
    look_deg: float = 30.0                # deg: the bearings compared; 0 = always right
    width_m: float = 0.0                  # m: the side rays' offset (0 = the centre ray only)
    clear_s: float = 0.0                  # s: turn until the path is free this long (0 = short)
    command: float = SHORT_TURN['command']
    turn_min_s: float = SHORT_TURN['turn_min_s']
    turn_max_s: float = SHORT_TURN['turn_max_s']
    side_memory_s: float = 0.0            # s: a turn this soon after the last keeps its side
    seen_s: float = 0.0                   # s: the side from what was seen so long (0: room)
    seen_moving: bool = True              # ... held where it was (False: at its heading)

    def side(self, room, state, seen=None):
        """
        Return -1 (right) or +1 (left): the freer of the bearings +-look_deg.

        From the room itself, or, given ``seen`` (:class:`SeenWalls`), from what the camera
        saw; when either bearing was not seen, from the edges of the view of the moment.
        """
        if self.look_deg <= 0:
            return -1
        a = math.radians(self.look_deg)
        if seen is None:
            left = room.distance_ahead(state.x, state.y, state.yaw + a)
            right = room.distance_ahead(state.x, state.y, state.yaw - a)
        else:
            left = seen.free_distance(state.x, state.y, state.yaw + a)
            right = seen.free_distance(state.x, state.y, state.yaw - a)
            if math.isnan(left) or math.isnan(right):
                edge = float(seen.bearings[-1])
                left = room.distance_ahead(state.x, state.y, state.yaw + edge)
                right = room.distance_ahead(state.x, state.y, state.yaw - edge)
        return 1 if left > right else -1

    def time_to_impact(self, room, state, speed):
        """Return the true time-to-impact (s) of the centre line, or of the body's path."""
        return path_distance(room, state, self.width_m) / speed


# the detection and clear times of the last three were chosen on generated:30-89 (seed 1)
_UNTIL_CLEAR = {'command': 1.0, 'width_m': 0.25}
ORACLES = {
    'always right, short turn, detect 2 s': Oracle(look_deg=0.0),
    'side from +-30 deg (in view), short turn, 2 s': Oracle(),
    'the same, on the path of the body (+-0.25 m)': Oracle(width_m=0.25),
    'in view, path, full rudder until 3 s are free, detect 3 s': Oracle(
        detect_s=3.0, clear_s=3.0, **_UNTIL_CLEAR),
    'in view, path, full rudder until 5 s are free, detect 3 s': Oracle(
        detect_s=3.0, clear_s=5.0, **_UNTIL_CLEAR),
    'side from +-60 deg (out of view), path, until 4 s free, 2.5 s': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, **_UNTIL_CLEAR),
    # seen_s chosen on generated:30-89 and generated:FAMILY:0-9 (3, 6, 10, 20 s)
    'the same, +-60 deg from what the view saw (a map)': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, seen_s=10.0, **_UNTIL_CLEAR),
    'the same, what was seen kept at its heading (a polar map)': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, seen_s=10.0, seen_moving=False,
        **_UNTIL_CLEAR),
}


class OraclePilot:
    """An oracle as a flight's pilot: detects and turns on the truth, frame by frame."""

    sees = False          # no camera: the truth is the room's
    radio = False         # its command goes to the vehicle as it is

    def __init__(self, oracle):
        self.oracle = oracle
        self.seen = SeenWalls(oracle.seen_s, moving=oracle.seen_moving) \
            if oracle.seen_s > 0 else None
        self.turn_start, self.turn_end, self.sign = None, -math.inf, -1

    def step(self, world, t):
        """Return this frame's command, turn state, new turn's event and true tau (s)."""
        o, room, vehicle = self.oracle, world.room, world.vehicle
        s = vehicle.state
        if self.seen is not None:
            self.seen.see(room, s, t)
        tti = o.time_to_impact(room, s, vehicle.config.speed)
        detected = tti < o.detect_s
        event = None
        if self.turn_start is None and detected:
            if not (o.side_memory_s > 0 and t - self.turn_end <= o.side_memory_s):
                self.sign = o.side(room, s, self.seen)
            self.turn_start = t
            event = {'t': t, 'stamp': t, 'cues': ['truth'],
                     'direction': 'left' if self.sign > 0 else 'right', 'tau': tti}
        elif self.turn_start is not None:
            elapsed = t - self.turn_start
            if o.clear_s > 0:
                done = tti > o.clear_s
            else:
                done = (not detected and elapsed >= o.turn_min_s - 1e-9) or \
                    elapsed >= o.turn_max_s - 1e-9
            if done:
                self.turn_start, self.turn_end = None, t
        turning = self.turn_start is not None
        return (self.sign * o.command if turning else 0.0), turning, event, {'tau': tti}

    def relaunched(self):
        """End a running turn: the MAV was caught and launched again."""
        self.turn_start = None


@dataclass(frozen=True)
class OracleFlight:
    """The (picklable) pilot of a flight under an oracle: ``OracleFlight(oracle)(cfg)``."""

    oracle: Oracle

    def __call__(self, cfg):
        """Return the flight's pilot (:class:`OraclePilot`)."""
        return OraclePilot(self.oracle)
