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

"""Appearance relative to the room (control/baseline.py) and the thresholds it sets."""

import math

from delfly_avoid.control import ControlConfig, RudderController
from delfly_avoid.control.baseline import EntropyBaseline, MIN_SAMPLES
import pytest


def test_the_baseline_is_a_quantile_of_the_recent_tmg():
    b = EntropyBaseline(window_s=1.0, quantile=0.9)
    for k in range(MIN_SAMPLES - 1):
        b.add(k * 0.1, 3.0)
    assert math.isnan(b.value())                      # too few samples yet
    b.add(0.9, 4.0)
    assert b.value() == pytest.approx(3.1)            # 9 x 3.0 and one 4.0: the 0.9 quantile
    b.add(0.95, math.nan)                             # no TMG: left out
    b.add(0.5, 9.0)                                   # older than the newest: left out
    assert len(b.samples) == MIN_SAMPLES
    for k in range(11):                               # a second later: the old ones gone
        b.add(1.0 + k * 0.1, 2.0)
    assert b.value() == pytest.approx(2.0)


def test_the_relative_rule_fires_on_a_fall_not_on_a_level():
    """A plain room's TMG of 2.3 bits stays below the absolute 2.557 but not below itself."""
    def flight(relative):
        cfg = ControlConfig.from_params({'adaptive.entropy_relative_s': relative,
                                         'use_optic_flow': False})
        ctl = RudderController(cfg)
        fired = []
        for k in range(60):
            t = 1.0 + k / 13
            h = 2.3 if k < 40 else 2.3 - 0.05 * (k - 39)       # level, then a fall
            ctl.update('appearance', t, (h,))
            d = ctl.step(t)
            if d.event is not None:
                fired.append((k, round(h, 3)))
        return fired
    absolute = [k for k, _ in flight(0.0)]
    assert absolute == [0, 40]          # on the level: 3 s turns (turn_max_s) back to back
    # relative: until the window holds MIN_SAMPLES the absolute threshold (one turn at
    # the start); then nothing on the level, and a turn once the TMG is more than 0.8
    # bit below it (1.45 < 2.3 - 0.8)
    rel = flight(10.0)
    assert [k for k, _ in rel if k >= MIN_SAMPLES] == [56] and rel[-1][1] == 1.45
    policy = RudderController(ControlConfig.from_params(
        {'adaptive.entropy_relative_s': 10.0})).policy
    for k in range(MIN_SAMPLES):
        policy.baseline.add(k, 3.0)
    rule, clear = policy.thresholds()
    assert (rule.entropy_threshold, clear.entropy_threshold) == (pytest.approx(2.2),
                                                                 pytest.approx(2.6))
