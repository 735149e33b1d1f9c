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

"""The heading memory (control/memory.py) and the side it gives the adaptive policy."""

import math

from delfly_avoid.control import ControlConfig, HeadingMemory, Image, RudderController
from delfly_avoid.control.memory import MAX_NEARNESS
from delfly_avoid.vision.lens import half_bearing
import numpy as np
import pytest
from test_policies import AS_PAPER

HALF_OFFSET = half_bearing()

DEG = math.pi / 180


def test_the_heading_is_the_yaw_rate_integrated_on_the_stamps():
    m = HeadingMemory(horizon=10.0)
    stamps = np.arange(61) / 30
    for t in stamps:                                   # 0.5 rad/s for 2 s, 20 deg/s after
        m.add(Image(t, yaw_rate=0.5, tau_left=2.0, tau_right=math.nan))
    assert m.heading == pytest.approx(1.0, abs=1e-9)
    m.add(Image(1.5, yaw_rate=9.0))                    # older than the last: ignored
    assert m.heading == pytest.approx(1.0, abs=1e-9) and len(m.seen) == 61
    # every left half looked at heading + HALF_OFFSET at its time
    headings = np.array([h for _, h, _ in m.seen])
    assert headings == pytest.approx(0.5 * stamps + HALF_OFFSET, abs=1e-9)


def test_the_halves_look_where_the_lens_says():
    """A 120 deg lens: the halves' centres at +-30 deg, from the controller's setting."""
    m = HeadingMemory(horizon=10.0)
    m.add(Image(0.0, fov_horizontal_deg=120.0, yaw_rate=0.0, tau_left=1.0, tau_right=2.0))
    assert [h for _, h, _ in m.seen] == pytest.approx([30 * DEG, -30 * DEG], abs=1e-12)
    ctl = RudderController(ControlConfig(fov_horizontal_deg=120.0))
    ctl.update('appearance', 1.0, (4.0,))
    ctl.update('flow', 1.0, (9.0, 0.5, 0.0))
    assert ctl.sync.next_image(1.0).half_bearing == pytest.approx(30 * DEG, abs=1e-12)
    assert HALF_OFFSET == pytest.approx(61.3 / 4 * DEG, abs=1e-12)     # the DelFly's lens


def test_what_was_seen_is_kept_for_the_horizon_and_a_gap_forgets_it():
    m = HeadingMemory(horizon=1.0)
    for t in np.arange(91) / 30:                       # 3 s of images, both halves seen
        m.add(Image(t, yaw_rate=0.0, tau_left=0.5, tau_right=0.1))
    assert min(s for s, _, _ in m.seen) >= 3.0 - 1.0 - 1e-9
    left, right = m.sides(0.0, math.pi / 2)
    assert left == pytest.approx(2.0) and right == pytest.approx(MAX_NEARNESS)   # 10 1/s
    m.add(Image(4.0, yaw_rate=0.0, tau_left=0.5, tau_right=math.nan))   # a 0.97 s gap
    assert len(m.seen) == 1 and m.heading == 0.0
    assert m.sides(0.0, math.pi / 2) == (pytest.approx(math.nan, nan_ok=True),) * 2


def test_a_wall_seen_before_a_turn_stays_on_its_side_out_of_view():
    m = HeadingMemory(horizon=5.0)
    t = 0.0
    for _ in range(30):                                # a wall on the left: 2 1/s
        m.add(Image(t, yaw_rate=0.0, tau_left=0.5, tau_right=10.0))
        t += 1 / 30
    for _ in range(30):                                # 1 s yawing right at 60 deg/s,
        m.add(Image(t, yaw_rate=-60 * DEG))            # nothing seen
        t += 1 / 30
    # the wall's half looked at +15.3 deg, now (60 deg to the right) at +74.7 deg: left
    # of the heading, as is the far half's -15.3 deg, now at +44.7 deg; nothing right
    left, right = m.sides(0.0, 90 * DEG)
    assert left == pytest.approx((2.0 + 0.1) / 2) and math.isnan(right)
    assert m.sides(0.0, 50 * DEG)[0] == pytest.approx(0.1)   # the far half alone


def adaptive(**kw):
    return ControlConfig.of('adaptive', **{**AS_PAPER, **kw})


def fly_past_a_wall(direction, wall_on):
    """
    Fly by a wall on one side, yaw 30 deg away from it, then see the other half nearer.

    1 s straight with the wall's half at 0.6 s and the other at 8 s; 0.5 s yawing away
    from the wall at 60 deg/s, the halves unseen; 0.5 s straight (to 2 s, images at 30
    Hz) with the halves at 8 s
    (the wall's side) and 2 s (the other, a second wall ahead of the new heading); then
    tau_OF 1 s fires. Returns the event.
    """
    ctl = RudderController(adaptive(side_rule=direction, side_margin=0.05,
                                    side_tau_max=100.0,
                                    **{'memory.keep_s': 5.0, 'memory.sector_deg': 90.0}))
    away = -1.0 if wall_on == 'left' else 1.0           # the yaw away from the wall
    for t in np.arange(61) / 30:
        yaw, sides = 0.0, (0.6, 8.0)
        if 1.0 <= t < 1.5:
            yaw, sides = away * 60 * DEG, (math.nan, math.nan)
        elif t >= 1.5:
            sides = (8.0, 2.0)
        if wall_on == 'right':
            sides = sides[::-1]
        ctl.update('flow_halves', t, tuple(sides))
        ctl.update('flow', t, (1.0 if t >= 2.0 - 1e-9 else 9.0, 0.3, yaw))
        ctl.update('appearance', t, (4.0,))
        d = ctl.step(t)
        if d.event is not None:
            return d.event
    return None


@pytest.mark.parametrize('wall_on, turn', [('left', 'right'), ('right', 'left')])
def test_memory_turns_away_from_a_wall_turned_away_from_before(wall_on, turn):
    e = fly_past_a_wall('memory', wall_on)
    assert e.t == pytest.approx(2.0) and (e.direction, e.side_from) == (turn, 'memory')
    # the wall's side: 30 images of 1/0.6 at +-45.3 deg and 46 of 1/8 (30 of the far
    # half before the yaw, now at +-14.7 deg, and the wall's half in the 16 images from
    # 1.5 s to 2 s at +-15.3 deg); the other side: those 16 images at 1/2
    wall, other = (30 / 0.6 + 46 / 8) / 76, 1 / 2
    got = (e.values['memory_left'], e.values['memory_right'])
    assert got == pytest.approx((wall, other) if wall_on == 'left' else (other, wall))
    # the image of the moment says the other way: 'away' turns back into the wall
    e = fly_past_a_wall('away', wall_on)
    assert (e.direction, e.side_from) == (wall_on, 'halves')


def test_memory_with_too_little_seen_turns_as_away():
    ctl = RudderController(adaptive(side_rule='memory', side_tau_max=100.0))
    ctl.update('flow_halves', 0.0, (0.5, 5.0))
    ctl.update('flow', 0.0, (1.0, 0.3, 0.0))
    ctl.update('appearance', 0.0, (4.0,))
    e = ctl.step(0.0).event
    assert (e.direction, e.side_from) == ('right', 'halves')
