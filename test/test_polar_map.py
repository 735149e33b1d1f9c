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
The nearness map round the MAV (control/polar_map.py) and the side rule that steers by it.

Known answers: the bins in view are overwritten and the ones out of view kept, their
confidence falling to 0 over keep_s; the heading is the yaw rate integrated on the
stamps; the escape direction of a wall on the left is to the right; a dead end's turn
goes round, a corridor's side opening is where a turn ends.
"""

import math

from delfly_avoid.control import ControlConfig, Image, RudderController
from delfly_avoid.control.polar_map import PolarMap, wrap
from delfly_avoid.control.sides import Map
from delfly_avoid.vision.lens import column_bearings
import numpy as np
import pytest

DEG = math.pi / 180


def image(t, taus, yaw_rate=0.0, vectors=20, fov=61.3):
    """Return an image whose profile (right to left) is ``taus`` (s)."""
    taus = np.asarray(taus, float)
    return Image(t, fov_horizontal_deg=fov, yaw_rate=yaw_rate, tau_columns=taus,
                 column_vectors=np.full(len(taus), vectors))


def test_the_view_overwrites_its_bins_and_the_rest_is_kept_and_aged():
    m = PolarMap(bin_deg=5.0, keep_s=2.0)
    m.add(image(0.0, [1.0, 2.0, 4.0, 2.0, 1.0]))      # 5 columns of 12.26 deg
    bearing, near, conf = m.egocentric()
    seen = np.isfinite(near)
    # the bins whose centres lie within the +-30.65 deg field of view, and only those
    assert set(np.round(bearing[seen] / DEG).astype(int)) == set(range(-30, 31, 5))
    centre = np.argmin(np.abs(bearing))
    assert near[centre] == pytest.approx(0.25) and conf[centre] == 1.0
    left = np.argmin(np.abs(bearing - 24.52 * DEG))
    assert near[left] == pytest.approx(1.0)                # the left column (last)
    # yaw 90 deg left in 1 s: the old bins now lie to the right, kept, half as sure
    for k in range(1, 31):
        m.add(image(k / 30, [np.nan] * 5, yaw_rate=math.pi / 2))
    assert m.heading == pytest.approx(math.pi / 2, abs=1e-9)
    bearing, near, conf = m.egocentric()
    old = np.argmin(np.abs(bearing + 90 * DEG))
    assert near[old] == pytest.approx(0.25) and conf[old] == pytest.approx(0.5)
    m.add(image(1.0 + 1 / 30, [9.0, 9.0, 9.0, 9.0, 9.0]))     # in view now: overwritten
    bearing, near, conf = m.egocentric()
    assert near[np.argmin(np.abs(bearing))] == pytest.approx(1 / 9)
    # 2 s after it was seen, the first view is forgotten; the new one is kept
    for k in range(32, 62):
        m.add(image(k / 30, [np.nan] * 5))
    bearing, near, conf = m.egocentric()
    assert np.isnan(near[np.argmin(np.abs(bearing + 90 * DEG))])
    assert near[np.argmin(np.abs(bearing))] == pytest.approx(1 / 9)


def test_a_receding_column_is_free_and_a_gap_forgets_the_map():
    m = PolarMap()
    m.add(image(0.0, [-3.0] * 5))
    assert np.nanmax(m.egocentric()[1]) == 0.0
    m.add(image(1.0, [np.nan] * 5))                   # a gap longer than 0.5 s
    assert np.all(np.isnan(m.egocentric()[1])) and m.heading == 0.0


def test_a_wall_on_the_left_escapes_to_the_right():
    m = PolarMap()
    m.add(image(0.0, [5.0, 5.0, 2.0, 0.8, 0.5]))          # the left columns near
    escape = m.escape()
    assert -180 * DEG < escape < -90 * DEG                 # behind and to the right
    cfg = ControlConfig().adaptive
    rule = Map(cfg, cfg.plugins['map'])
    rule.observe(image(0.0, [5.0, 5.0, 2.0, 0.8, 0.5]))
    rule.at_turn_start()
    assert rule.choose(None, 0) == (-1, 'map')           # the free valley on the right


def test_a_dead_end_turns_round_and_a_side_opening_ends_the_turn_there():
    cfg = ControlConfig().adaptive
    # a dead end: near ahead, and on both sides (seen by yawing left, then right)
    rule = Map(cfg, cfg.plugins['map'])
    t = 0.0
    for yaw in [0.0] + [math.pi] * 10 + [-math.pi] * 20 + [math.pi] * 10:
        rule.observe(image(t, [0.8] * 5, yaw_rate=yaw))
        t += 1 / 30
    rule.at_turn_start()
    assert abs(rule.map.heading) < 1e-9
    assert np.isnan(rule.valleys[1]) and np.isnan(rule.valleys[-1])     # nothing free
    assert rule.goes_on(None, False, -1) and rule.target_of(-1) == pytest.approx(math.pi)
    rule.map.heading = -170 * DEG                          # round, nearly
    assert rule.goes_on(None, False, -1)
    rule.map.heading = -181 * DEG
    assert not rule.goes_on(None, False, -1)
    # the same with the right side open: the turn ends once it points there
    rule = Map(cfg, cfg.plugins['map'])
    t = 0.0
    profile = {0: [0.8] * 5}
    for k, yaw in enumerate([0.0] + [-math.pi] * 15 + [math.pi] * 15):
        heading = rule.map.heading
        taus = [10.0] * 5 if heading < -40 * DEG else [0.8] * 5   # free beyond 40 deg right
        rule.observe(image(t, profile.get(k, taus), yaw_rate=yaw))
        t += 1 / 30
    rule.at_turn_start()
    assert rule.choose(None, 0) == (-1, 'map')
    assert rule.goes_on(None, False, -1)                    # not there yet
    valley = rule.target_of(-1)
    assert 45 * DEG < valley < 90 * DEG
    rule.map.heading = -(valley + 1e-6)                    # turned that far right
    assert not rule.goes_on(None, False, -1)               # ends ...
    assert rule.goes_on(None, True, -1)                    # ... unless the view still fires


def test_the_map_rule_flies_through_the_controller():
    cfg = ControlConfig.from_params({'adaptive.side_rule': 'map'})
    ctl = RudderController(cfg)
    assert ctl.policy.needs >= {'flow_columns', 'flow_halves'}
    bearings = column_bearings(5)
    assert bearings[-1] == pytest.approx(61.3 * 0.4 * DEG)
    assert wrap(3 * math.pi) == pytest.approx(math.pi)


def test_the_moving_map_holds_a_wall_where_it_was_seen_as_the_mav_flies_past_it():
    from delfly_avoid.control.polar_map import MovingMap
    m = MovingMap(bin_deg=1.0, keep_s=2.0)
    # the left column (the last, 18.4-30.65 deg) sees a wall 2 s of flight deep; the
    # rest too few vectors
    m.add(image(0.0, [np.nan] * 4 + [2.0]))
    bearing, near, _ = m.egocentric()
    known = np.isfinite(near)
    assert bearing[known].min() >= 17.5 * DEG and bearing[known].max() <= 31.5 * DEG
    # 1 s of straight flight on: the plane 2 s deep is 1 s ahead, the wall's stretch now
    # at atan(2 tan b / 1): 33.7-49.8 deg, and a bin at bearing beta at range 1 / cos beta
    for k in range(1, 31):
        m.add(image(k / 30, [np.nan] * 5))
    bearing, near, conf = m.egocentric()
    known = np.isfinite(near)
    lo, hi = math.atan(2 * math.tan(18.39 * DEG)), math.atan(2 * math.tan(30.65 * DEG))
    assert bearing[known].min() >= lo - 0.6 * DEG and bearing[known].max() <= hi + 0.6 * DEG
    assert known.sum() >= 14
    assert near[known] == pytest.approx(np.cos(bearing[known]), abs=0.012)
    assert conf[known] == pytest.approx(0.5)                      # 1 s of 2 s kept
    # the heading-only map keeps it at the bearings it was seen at
    p = PolarMap(bin_deg=1.0, keep_s=2.0)
    for k in range(0, 31):
        p.add(image(k / 30, ([np.nan] * 4 + [2.0]) if k == 0 else [np.nan] * 5))
    b, n, _ = p.egocentric()
    assert b[np.isfinite(n)].max() <= 31 * DEG
    # out of view, the wall beside the path makes the left blocked and the escape right
    assert -math.pi < m.escape() < 0
    # a receding column is free; past keep_s what is left is forgotten
    m.add(image(1.0 + 1 / 30, [-3.0] * 5))
    _, near, _ = m.egocentric()
    assert np.nanmin(near[np.abs(wrap(m.centres - m.heading)) < 25 * DEG]) < 0.01
    for k in range(32, 95):
        m.add(image(k / 30, [np.nan] * 5))
    assert np.all(np.isnan(m.egocentric()[1])) and len(m.points) == 0


def test_what_comes_into_view_again_overwrites_the_moving_maps_points():
    from delfly_avoid.control.polar_map import MovingMap
    m = MovingMap(bin_deg=5.0, keep_s=6.0)
    m.add(image(0.0, [1.0] * 5))                   # a wall 1 s ahead across the view
    m.add(image(1 / 30, [8.0] * 5))                # ... not there after all: 8 s
    bearing, near, _ = m.egocentric()
    ahead = np.abs(bearing) < 25 * DEG
    # only the new points are left in the view (range 8 / cos b, less the 1/30 s flown)
    assert np.nanmax(near[ahead]) < 1 / 7.5
    cfg = ControlConfig.of('adaptive', **{'map.moving': True}).adaptive
    rule = Map(cfg, cfg.plugins['map'])
    assert isinstance(rule.map, MovingMap)
    default = ControlConfig().adaptive
    rule.configure(default, default.plugins['map'])
    assert not isinstance(rule.map, MovingMap)


def test_held_points_age_out_at_keep_s_and_read_back_as_bearings_and_ranges():
    from delfly_avoid.control.points import HeldPoints
    p = HeldPoints(keep_s=2.0)
    p.add(0.0, [1.0, 0.0], [0.0, 2.0])
    p.add(1.0, [-3.0], [0.0], quality=0.5)
    bearing, rng = p.polar_from(0.0, 0.0)
    assert np.allclose(bearing, [0.0, math.pi / 2, math.pi]) and np.allclose(rng, [1, 2, 3])
    assert np.allclose(p.confidence(1.0), [0.5, 0.5, 0.5])
    p.age_out(2.0)                       # exactly keep_s old: still held
    assert len(p) == 3
    p.age_out(2.5)
    assert len(p) == 1 and p.a[0] == -3.0 and p.quality[0] == 0.5


def test_the_moving_map_and_the_oracles_map_hold_their_points_in_one_store():
    """The maps exist once: what differs is what feeds the store (flow columns or true hits)."""
    from delfly_avoid.control.points import HeldPoints
    from delfly_avoid.control.polar_map import MovingMap
    from delfly_avoid.sim.oracle import SeenWalls
    m, seen = MovingMap(keep_s=3.0), SeenWalls(4.0)
    assert isinstance(m.points, HeldPoints) and isinstance(seen.points, HeldPoints)
    m.keep_s = 5.0                       # a plug-in's row, set while running
    assert m.points.keep_s == 5.0 and seen.points.keep_s == 4.0
