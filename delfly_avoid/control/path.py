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
The path policy: the oracles' form, flown on the camera's cues (``controller: path``).

The form of the oracle that flies best (:data:`delfly_avoid.sim.oracle.ORACLES`: "side
from +-60 deg, path, until 4 s free, 2.5 s", from what the view saw): it detects on the
time-to-contact along the body's path, the nearest of the optic flow's columns within
``path_deg`` of the axis (``tau_columns``; tau_OF where no column has come); it turns at
``turn_command`` (full rudder) until the path is free for ``clear_s`` of flight; it takes
the side that the moving map (:class:`~.polar_map.MovingMap`, what the view saw held
where it was) holds freer at +-``look_deg``, and, where the map knows neither, turns away
from the nearer image half, else to the last side. There is no yaw gate and no fixed
turn length: the turn ends by the path, bounded only by ``TURN_MAX_STEP_S``.

The same policy fed the simulator's truth (``sim/truth.py``, every cue made true) is the
oracle's form with this package's map and columns; the oracle itself
(``tools/bench/oracle.py``) is the bound. No rclpy.
"""

from dataclasses import dataclass
from functools import partial
import math

import numpy as np

from .decisions import Decision, direction_of, Event
from .halves import nearer_half
from .memory import nearness
from .polar_map import MovingMap, wrap
from .policy import (HALF_CUES, Plugin, PolicyBase, Range, STRAIGHT, TIME_EPS,
                     TURN_MAX_STEP_S, TURNING)
from ..base.configs import config_from, field_default
from ..base.spec import Param
from ..vision.lens import column_bearings


@dataclass
class PathConfig:
    """The path policy's detection, turn and map (the ``path.*`` parameters)."""

    detect_s: float = 2.5          # s: the path's time-to-contact below this starts a turn
    clear_s: float = 4.0           # s: the turn goes on until the path's is above this
    path_deg: float = 15.0         # deg: the columns this near the axis are the body's path
    turn_command: float = 1.0      # |command| of a turn
    look_deg: float = 60.0         # deg: the bearings the map compares (0 = always right)
    map_keep_s: float = 10.0       # s: how long the map holds what the view saw
    map_bin_deg: float = 5.0       # deg: its bins

    @classmethod
    def from_params(cls, values):
        """
        Build from the policy's parameters (names without ``path.``).

        Parameters
        ----------
        values : dict
            The parameters by name.

        Returns
        -------
        PathConfig
            The config.

        """
        return config_from(cls, values)

    def check(self):
        """Return None when consistent, else the reason."""
        if self.clear_s < self.detect_s:
            return (f'path.clear_s ({self.clear_s} s) must be at least path.detect_s '
                    f'({self.detect_s} s): a turn would end where it started')
        return None


_default = partial(field_default, PathConfig)

PARAMS = (
    Param('detect_s', _default('detect_s'),
          "Path: a turn starts when the time-to-contact along the body's path (the optic "
          'flow columns within path.path_deg of the axis) is below this.', lo=0.1, hi=20.0,
          unit='s'),
    Param('clear_s', _default('clear_s'),
          "Path: the turn goes on until the path's time-to-contact is above this (>= "
          'path.detect_s).', lo=0.1, hi=30.0, unit='s'),
    Param('path_deg', _default('path_deg'),
          'Path: the columns whose centre bearing is this near the axis are the path.',
          lo=1.0, hi=60.0, unit='deg'),
    Param('turn_command', _default('turn_command'),
          'Path: |rudder command| of a turn.', lo=0.01, hi=1.0),
    Param('look_deg', _default('look_deg'),
          'Path: the turn goes to the side the moving map holds freer at +- this bearing; '
          '0 = always right.', lo=0.0, hi=170.0, unit='deg'),
    Param('map_keep_s', _default('map_keep_s'),
          'Path: how long the moving map holds what the view saw.', lo=0.1, hi=60.0,
          unit='s'),
    Param('map_bin_deg', _default('map_bin_deg'),
          "Path: the moving map's bins.", lo=1.0, hi=90.0, unit='deg'),
)


def path_tau(image, path_deg):
    """
    Return the time-to-contact (s) along the body's path: the nearest centre column's.

    Parameters
    ----------
    image : Image
        One image's cues (:class:`~.decisions.Image`).
    path_deg : float
        The columns whose centre bearing is this near the axis (deg) count.

    Returns
    -------
    float
        The smallest positive column time-to-impact there (s); inf when they all recede;
        tau_OF when the image has no columns; NaN when nothing is known.

    """
    taus = np.asarray(image.get('tau_columns', math.nan), float)
    if taus.ndim != 1 or len(taus) == 0:
        return image.tau
    b = column_bearings(len(taus), image.fov_horizontal_deg)
    near = np.abs(b) <= math.radians(path_deg) + 1e-12
    if not near.any():                                  # fewer columns: the centre one
        near = np.abs(b) == np.abs(b).min()
    known = taus[near][np.isfinite(taus[near])]
    if not len(known):
        return math.nan
    ahead = known[known > 0]
    return float(ahead.min()) if len(ahead) else math.inf


class PathPolicy(PolicyBase):
    """STRAIGHT -> TURNING until the path is free -> STRAIGHT; see the module docstring."""

    name = 'path'
    needs = frozenset(HALF_CUES) | frozenset({'flow_columns'})

    def __init__(self, config):
        self.map = None
        self.turn_start, self.sign, self.turn_end = None, 0, None
        super().__init__(config)

    def configured(self):
        """Take the map's settings into use (a new bin width starts a new map)."""
        own = self.own
        if self.map is None or self.map.n != MovingMap.bins(own.map_bin_deg):
            self.map = MovingMap(own.map_bin_deg, own.map_keep_s)
        self.map.keep_s = own.map_keep_s

    def abort(self):
        """End a running turn at once and forget the map (stale inputs, time backwards)."""
        ended = self.state == TURNING
        self.state, self.turn_start = STRAIGHT, None
        self.map.reset()
        return ended

    def side(self, image):
        """
        Return the new turn's sign (-1 right, +1 left) and where it came from.

        Parameters
        ----------
        image : Image
            The image that starts the turn.

        Returns
        -------
        tuple
            (sign, why): 'map' (the map's freer bearing), 'halves' (the nearer half's
            other side), 'fixed' (look_deg 0) or 'tie' (the last side; right at first).

        """
        own = self.own
        if own.look_deg <= 0:
            return -1, 'fixed'
        bearing, near, conf = self.map.egocentric()
        look = math.radians(own.look_deg)
        sides = {}
        for sign in (1, -1):
            at = np.abs(wrap(bearing - sign * look)) <= self.map.width
            ok = at & (conf > 0) & np.isfinite(near)
            sides[sign] = float(np.max(near[ok])) if ok.any() else math.nan
        left, right = sides[1], sides[-1]
        if math.isfinite(left) and math.isfinite(right) and left != right:
            return (1 if left < right else -1), 'map'
        halves = nearness(image.tau_left), nearness(image.tau_right)
        if all(math.isfinite(h) for h in halves) and halves[0] != halves[1] and \
                math.isfinite(nearer_half(image)):
            return (-1 if halves[0] > halves[1] else 1), 'halves'
        return (self.sign or -1), 'tie'

    def detects(self, image):
        """Return the cues that fire on an image ('path' when the path is near), no turn."""
        tau = path_tau(image, self.own.path_deg)
        return ['path'] if 0 <= tau < self.own.detect_s else []

    def decide(self, t, image):
        """Return the Decision for the image due now (or None); t is the time (s)."""
        own = self.own
        if image is None:
            return Decision(self.sign * own.turn_command if self.state == TURNING else 0.0,
                            self.state)
        self.map.add(image)
        tau = path_tau(image, own.path_deg)
        if self.state == TURNING:
            elapsed = image.stamp - self.turn_start
            free = tau > own.clear_s            # NaN (nothing known) turns on
            if free or elapsed >= TURN_MAX_STEP_S - TIME_EPS:
                self.state, self.turn_start, self.turn_end = STRAIGHT, None, image.stamp
                return Decision(0.0, STRAIGHT)
            return Decision(self.sign * own.turn_command, TURNING)
        if not 0 <= tau < own.detect_s:
            return Decision(0.0, STRAIGHT)
        self.sign, why = self.side(image)
        self.state, self.turn_start = TURNING, image.stamp
        self.turns += 1
        c = self.sign * own.turn_command
        values = {**image.reported, 'path_tau': tau}
        event = Event(t, ['path'], values, image.stamp, direction_of(c), why)
        return Decision(c, TURNING, event=event, detections=['path'])


PLUGIN = Plugin(
    name='path', policy=PathPolicy, config=PathConfig, params=PARAMS,
    summary="the oracles' form on the camera's cues: detection on the time-to-contact "
            "along the body's path (the centre flow columns), a full-rudder turn until the "
            'path is free, to the side the moving map holds freer at +-60 deg; the path.* '
            'parameters (control/path.py)',
    space={'detect_s': Range(1.0, 4.0), 'clear_s': Range(2.0, 8.0),
           'path_deg': Range(5.0, 30.0), 'look_deg': Range(20.0, 90.0),
           'map_keep_s': Range(2.0, 20.0)})
