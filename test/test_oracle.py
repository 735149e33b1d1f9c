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

"""The oracle probe (tools/bench/oracle.py): the vehicle flown on the simulator's truth."""

import math

from delfly_avoid.sim.vehicle import VehicleConfig, VehicleState
from delfly_avoid.sim.world import single_wall
from delfly_avoid.tools.bench.oracle import fly, Oracle
import numpy as np
import pytest

FPS = 30.0


def test_the_oracle_turns_when_the_true_time_to_impact_falls_below_its_threshold():
    room = single_wall(3.0)                  # the start pose (1, 1, 0 deg): the wall 2 m ahead
    speed = VehicleConfig().speed
    out = fly(room, 1, Oracle(look_deg=0.0, detect_s=2.0), duration=20.0, fps=FPS)
    k = int(np.argmax(out['commands'] != 0))
    assert k / FPS == pytest.approx((2.0 - 2.0 * speed) / speed, abs=0.1)
    assert out['commands'][k] == pytest.approx(-Oracle().command)      # right, REP 103
    assert out['collisions'] == 0
    # a threshold below the time-to-impact at contact (half-span / speed) never turns: a
    # collision about every (2 - 0.14) / 0.6 = 3.1 s, the DelFly launched again each time
    out = fly(room, 1, Oracle(look_deg=0.0, detect_s=0.1), duration=20.0, fps=FPS)
    assert not np.any(out['commands'])
    assert out['collisions'] == 6
    assert out['collisions_per_min'] == pytest.approx(18.0)


def test_the_oracle_turns_to_the_freer_bearing_or_always_right():
    room = single_wall(3.0)
    heading_left = VehicleState(1.0, 0.0, math.radians(20.0))
    heading_right = VehicleState(1.0, 0.0, math.radians(-20.0))
    # at +20 deg the bearing 30 deg to the left meets the wall at 2 / cos(50 deg) = 3.1 m,
    # the one to the right at 2 / cos(10 deg) = 2.0 m: the left is freer
    assert Oracle(look_deg=30.0).side(room, heading_left) == 1
    assert Oracle(look_deg=30.0).side(room, heading_right) == -1
    assert Oracle(look_deg=0.0).side(room, heading_left) == -1
