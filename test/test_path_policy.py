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
The path policy (control/path.py): the oracles' form on the camera's cues.

* The path's time-to-contact is the nearest centre column's.
* A near path starts a full-rudder turn, away from the side the moving map holds nearer
  (or from the nearer half where the map knows neither), that ends once the path is free.
"""

import math

from delfly_avoid.control import ControlConfig, RudderController
from delfly_avoid.control.decisions import Image
from delfly_avoid.control.path import path_tau
import numpy as np
import pytest

FPS = 30.0


def test_the_path_is_the_nearest_centre_column():
    cols = np.array([5.0, 3.0, 1.5, 3.2, 0.4])          # the left edge column nearest
    assert path_tau(Image(0.0, tau_columns=cols), 15.0) == 1.5   # +-12.3 and 0 deg count
    assert path_tau(Image(0.0, tau_columns=cols), 30.0) == 0.4
    assert path_tau(Image(0.0, tau_columns=np.array([-2.0, -1.0, -3.0])), 15.0) == math.inf
    assert path_tau(Image(0.0, tau=2.2), 15.0) == 2.2           # no columns: tau_OF
    assert math.isnan(path_tau(Image(0.0, tau_columns=np.full(5, np.nan)), 15.0))


def fly(frames, **params):
    """Feed (taus right to left, tau_left, tau_right, yaw_rate) a frame; return decisions."""
    cfg = ControlConfig.of('path', **params)
    ctl = RudderController(cfg)
    out = []
    for k, (cols, left, right, yaw) in enumerate(frames):
        t = 10.0 + k / FPS
        ctl.update('flow_columns', t, (np.asarray(cols, float), np.full(5, 40.0)))
        ctl.update('flow_halves', t, (left, right))
        ctl.update('appearance_halves', t, (4.0, 4.0))
        ctl.update('appearance', t, (4.0,))
        ctl.update('flow', t, (min(cols), 0.3, yaw))
        out.append(ctl.step(t))
    return out


def test_a_near_path_turns_away_from_the_nearer_half_until_the_path_is_free():
    free, near_left = [6.0] * 5, [6.0, 6.0, 1.5, 0.9, 0.9]     # right to left
    frames = [(free, 6.0, 6.0, 0.0)] * 30 + [(near_left, 0.9, 6.0, 0.0)] * 3 + \
        [(near_left, 0.9, 6.0, -1.0)] * 20 + [(free, 6.0, 6.0, -1.0)] * 10
    d = fly(frames)
    first = next(k for k, x in enumerate(d) if x.event is not None)
    assert first == 30 and d[first].event.direction == 'right'
    assert d[first].event.side_from == 'halves'     # the map knows nothing at +-60 deg
    assert all(x.command == -1.0 for x in d[30:53])             # full rudder, on
    assert d[53].command == 0.0 and d[53].state == 'straight'   # the path is free: ends
    assert sum(x.event is not None for x in d) == 1


def test_the_side_is_the_one_the_map_holds_freer_out_of_view():
    near, free = [1.0] * 5, [8.0] * 5
    yaw = math.radians(60.0) * FPS / 20        # 60 deg in 20 frames
    frames = [(free, 8.0, 8.0, 0.0)] * 5
    frames += [(near, 1.0, 1.0, yaw)] * 20       # look left: a wall near at +60 deg
    frames += [(free, 8.0, 8.0, -yaw)] * 40      # back through ahead to -60: free there
    frames += [(free, 8.0, 8.0, yaw)] * 20       # and ahead again
    frames += [([8.0, 8.0, 2.0, 8.0, 8.0], 8.0, 8.0, 0.0)] * 2   # the path near, halves even
    with pytest.raises(StopIteration):
        next(k for k, x in enumerate(fly(frames, detect_s=0.5)) if x.event is not None)
    d = fly(frames, detect_s=2.5)[-2:]
    assert d[0].event is not None and d[0].event.side_from == 'map'
    assert d[0].event.direction == 'right'       # away from the wall seen at +60 deg
    assert d[0].command == -1.0
