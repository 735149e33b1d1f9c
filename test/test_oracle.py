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
The oracles (sim/oracle.py): pilots fed the simulator's truth, flown by the flight loop.

* An oracle turns on the true time-to-impact, to the freer bearing, for its turn's length.
* It flies through the one flight loop (``sim.lockstep.fly``, ``runs.fly_job``): the
  recorded oracle flights (docs/results/oracles.json) fly again to the same figures.
* The truth-cue probe is a pilot too: the camera's, with the named cues made true.
"""

import math

from delfly_avoid.sim.lockstep import FlightConfig, fly as fly_flight
from delfly_avoid.sim.oracle import Oracle, OracleFlight
from delfly_avoid.sim.vehicle import VehicleConfig, VehicleState
from delfly_avoid.sim.world import single_wall
import numpy as np
import pytest

FPS = 30.0


def fly(room, seed, oracle, duration, fps=FPS):
    """Fly an oracle through the flight loop; return its commands and collisions."""
    f = fly_flight(FlightConfig(room=room, seed=seed, duration=duration, fps=fps,
                                pilot=OracleFlight(oracle)))
    return {'commands': f.rows['command'], 'collisions': len(f.collisions),
            'turning': f.rows['turn_command'], 'turns': len(f.turns)}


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


def test_the_oracle_turns_to_the_freer_bearing_or_always_right():
    room = single_wall(3.0)
    heading_left = VehicleState(1.0, 0.0, math.radians(20.0))
    heading_right = VehicleState(1.0, 0.0, math.radians(-20.0))
    # at +20 deg the bearing 30 deg to the left meets the wall at 2 / cos(50 deg) = 3.1 m,
    # the one to the right at 2 / cos(10 deg) = 2.0 m: the left is freer
    assert Oracle(look_deg=30.0).side(room, heading_left) == 1
    assert Oracle(look_deg=30.0).side(room, heading_right) == -1
    assert Oracle(look_deg=0.0).side(room, heading_left) == -1


def test_the_path_of_the_body_sees_a_wall_end_that_the_centre_line_misses():
    room = single_wall(3.0, width=1.0)              # the wall spans y = -0.5 .. 0.5 m
    beside = VehicleState(1.0, 0.6, 0.0)            # its centre line passes 0.1 m beyond it
    speed = VehicleConfig().speed
    assert Oracle(width_m=0.0).time_to_impact(room, beside, speed) == math.inf
    assert Oracle(width_m=0.25).time_to_impact(room, beside, speed) == pytest.approx(2.0 / speed)


def test_a_turn_until_the_path_is_clear_runs_past_the_short_turns_longest():
    room = single_wall(3.0)
    out = fly(room, 1, Oracle(look_deg=0.0, detect_s=2.0, clear_s=3.0, command=1.0),
              duration=10.0, fps=FPS)
    turning = np.flatnonzero(out['commands'])
    assert out['commands'][turning[0]] == -1.0
    # one turn, on until the path ahead is free for 3 s (1.8 m at 0.6 m/s)
    assert np.all(np.diff(turning) == 1)
    assert len(turning) / FPS > Oracle().turn_max_s
    assert out['collisions'] == 0


def test_cues_made_true_are_the_simulators_truth_image_by_image():
    import argparse
    from delfly_avoid.sim.lockstep import cached_room, FlightConfig, fly as fly_cues
    from delfly_avoid.sim.truth import TruthCues
    from delfly_avoid.tools.bench.truth_cues import truth_set
    room = cached_room('office')
    true = fly_cues(FlightConfig(room='office', seed=3, duration=4.0,
                                 pilot=TruthCues(('halves', 'tau', 'yaw')))).rows
    speed, half = VehicleConfig().speed, math.radians(61.3) / 4
    for k in range(0, len(true['t']), 7):
        x, y, yaw = true['x'][k], true['y'][k], true['yaw'][k]
        ox, oy = -math.sin(yaw) * 0.25, math.cos(yaw) * 0.25
        path = min(room.distance_ahead(x + a * ox, y + a * oy, yaw) for a in (-1, 0, 1))
        assert true['tau'][k] == pytest.approx(path / speed, rel=1e-9)
        assert true['tau'][k] <= true['tti_true'][k] + 1e-9       # the path, not the line
        assert true['tau_left'][k] == pytest.approx(
            room.distance_ahead(x, y, yaw + half) * math.cos(half) / speed, rel=1e-9)
        assert true['tau_right'][k] == pytest.approx(
            room.distance_ahead(x, y, yaw - half) * math.cos(half) / speed, rel=1e-9)
    assert np.all(true['tau_sigma'] == 0.0)
    assert np.array_equal(true['yaw_rate'], true['yaw_rate_true'])
    # only what is named is replaced: the yaw rate alone leaves tau_OF the camera's
    yaw_only = fly_cues(FlightConfig(room='office', seed=3, duration=4.0,
                                     pilot=TruthCues(('yaw',)))).rows
    assert np.array_equal(yaw_only['yaw_rate'], yaw_only['yaw_rate_true'])
    assert not np.allclose(yaw_only['tau'], true['tau'], equal_nan=True)
    assert truth_set('none') == () and truth_set('yaw,tau') == ('tau', 'yaw')
    with pytest.raises(argparse.ArgumentTypeError):
        truth_set('tau,depth')


def test_the_halves_probe_counts_agreement_with_the_true_halves_and_bearings():
    from delfly_avoid.vision.lens import half_bearing
    HALF_OFFSET = half_bearing()
    from delfly_avoid.sim.lockstep import Flight, FlightConfig
    from delfly_avoid.tools.bench.halves import free_distances, markdown, measure
    room = single_wall(3.0)
    speed = VehicleConfig().speed
    # 0.6 m from the wall, heading 45 deg to it: the right half (bearing 29.7 deg) sees
    # the wall 0.69 m away, the left one (60.3 deg) 1.21 m: true nearness 0.90 and 0.51 1/s
    x, y, yaw = 2.4, 0.0, math.radians(45.0)
    got = free_distances(room, x, y, yaw, [HALF_OFFSET, -HALF_OFFSET])
    assert got == pytest.approx([0.6 / math.cos(yaw + HALF_OFFSET),
                                 0.6 / math.cos(yaw - HALF_OFFSET)], rel=1e-9)
    tau = got * math.cos(HALF_OFFSET) / speed
    n = 20
    command = np.r_[np.zeros(8), np.full(12, -1.0)]   # 8 images straight, 12 in a turn

    def flight(tau_left, tau_right, turns=()):
        rows = {'x': np.full(n, x), 'y': np.full(n, y), 'yaw': np.full(n, yaw),
                'tau_left': np.full(n, tau_left), 'tau_right': np.full(n, tau_right),
                'command': command}
        return Flight(room, rows, list(turns), [], FlightConfig(fps=30.0))
    right = measure(flight(*tau))                        # the camera's halves are the truth
    assert (right['straight'], right['turning']) == ((8, 8), (12, 12))
    swapped = measure(flight(*tau[::-1]))                # ... or say the other half
    assert (swapped['straight'], swapped['turning']) == ((0, 8), (0, 12))
    unknown = measure(flight(math.nan, tau[1]))          # a half without a tau: not judged
    assert (unknown['straight'], unknown['turning']) == ((0, 0), (0, 0))
    # a turn at image 5, facing the wall at 45 deg: the freer side at +-60 deg is the left
    # (105 deg: no wall; -15 deg: 0.62 m), as at every narrower bearing; a turn facing the
    # wall square (image 9: 0 deg) has both sides alike and is not judged
    rows_yaw = np.full(n, yaw)
    rows_yaw[9] = 0.0
    f = flight(*tau, turns=[{'stamp': 5 / 30}, {'stamp': 9 / 30}])
    f.rows['yaw'] = rows_yaw
    counts = measure(f)
    assert all(counts[b] == (1, 1) for b in (15.3, 23.0, 30.0, 45.0, 60.0))
    text = '\n'.join(markdown(counts))
    assert '| straight | 1.00 | 8 |' in text and '| 45 | 1.00 | 1 |' in text


def _room_with_a_left_wall():
    """Return a room with a wall across x = 3 m and one along y = +1 m (the left)."""
    from delfly_avoid.sim.world import Room
    plain = {'texture': 'plain', 'seed': 1, 'scale': 2.0}
    return Room({'name': 'corner', 'height': 3.0, 'lighting': {'lamps': []},
                 'floor': {'texture': 'carpet', 'seed': 1, 'scale': 2.0},
                 'ceiling': {'texture': 'ceiling', 'seed': 2, 'scale': 2.0},
                 'walls': [{'from': [3.0, 20.0], 'to': [3.0, -20.0], **plain},
                           {'from': [-20.0, 1.0], 'to': [3.0, 1.0], **plain}]})


def test_the_seen_walls_hold_what_the_view_saw_in_the_rooms_frame_and_forget_it():
    from delfly_avoid.sim.oracle import SeenWalls
    room = _room_with_a_left_wall()
    seen = SeenWalls(keep_s=6.0)
    seen.see(room, VehicleState(0.0, 0.0, 0.0), 0.0)
    # from (0, 0) the view (+-30.65 deg) meets the wall ahead 3 m away, and the left wall
    # from 18.4 deg on (tan b > 1 / 3): nothing was seen 60 deg to the left
    assert seen.free_distance(0.0, 0.0, 0.0) == pytest.approx(3.0, rel=1e-9)
    assert math.isnan(seen.free_distance(0.0, 0.0, math.radians(60.0)))
    # 2 m on, the left wall at 60 deg (1 / sin 60 = 1.155 m) is out of view but was seen
    # (x = 1.69 .. 3 m); to the right at -60 deg the wall ahead, 1 / cos 60 = 2 m. The
    # nearest kept point in the +-3 deg cone: at most these, at least the cone's nearer
    # edge (1 / sin 63 deg, 1 / cos 57 deg)
    here = VehicleState(2.0, 0.0, 0.0)
    seen.see(room, here, 1.0)
    left = seen.free_distance(2.0, 0.0, math.radians(60.0))
    right = seen.free_distance(2.0, 0.0, math.radians(-60.0))
    deg = math.radians
    assert 1.0 / math.sin(deg(63.0)) - 0.01 <= left <= 1.0 / math.sin(deg(60.0)) + 1e-9
    assert 1.0 / math.cos(deg(57.0)) - 0.01 <= right <= 2.0 + 1e-9
    oracle = Oracle(look_deg=60.0, seen_s=6.0)
    assert oracle.side(room, here, seen) == oracle.side(room, here) == -1
    # past keep_s only the newest view is left: 60 deg unseen, the side from the view's
    # edges, as an oracle that looks only at the image of the moment
    seen.see(room, here, 6.5)
    assert math.isnan(seen.free_distance(2.0, 0.0, math.radians(60.0)))
    assert oracle.side(room, here, seen) == Oracle(look_deg=30.65).side(room, here)


def test_the_true_columns_are_each_columns_depth_over_the_speed_left_to_right():
    from delfly_avoid.vision.lens import column_bearings
    from delfly_avoid.sim.vehicle import Vehicle
    from delfly_avoid.sim.truth import true_columns, true_cues
    room, speed = single_wall(3.0), VehicleConfig().speed
    # heading 20 deg to the left of the wall's normal, 2 m from it: a column at bearing b
    # meets it 2 / cos(20 deg + b) m away, at a depth along the axis of that times cos b
    yaw = math.radians(20.0)
    got = true_columns(room, 1.0, 0.0, yaw, speed, 5)
    b = column_bearings(5)[::-1]
    assert got == pytest.approx(2.0 / np.cos(yaw + b) * np.cos(b) / speed, rel=1e-9)
    assert np.all(np.diff(got) < 0)          # left to right: the left columns farther
    square = true_columns(room, 1.0, 0.0, 0.0, speed, 4)
    assert square == pytest.approx(np.full(4, 2.0 / speed), rel=1e-9)    # a wall square on
    vehicle = Vehicle(room, VehicleConfig(), seed=1)
    s = vehicle.state
    got = true_cues(room, vehicle, ('columns',), columns=7)
    assert got['tau_columns'] == pytest.approx(true_columns(room, s.x, s.y, s.yaw, speed, 7))
    assert len(got['column_vectors']) == 7
    assert set(got) == {'tau_columns', 'column_vectors'}         # only what is named


def test_a_polar_map_of_the_view_keeps_each_hit_at_the_heading_it_was_seen_at():
    from delfly_avoid.sim.oracle import SeenWalls
    room = _room_with_a_left_wall()
    polar, moving = SeenWalls(6.0, moving=False), SeenWalls(6.0)
    for seen in (polar, moving):
        seen.see(room, VehicleState(0.0, 0.0, 0.0), 0.0)
    # straight ahead from (0, 0): 3 m either way; 2 m on, the kept hit ahead is still
    # 3 m away at 0 deg for the polar map, 1 m for the one that holds it in the room
    assert polar.free_distance(2.0, 0.0, 0.0) == pytest.approx(3.0, rel=1e-9)
    assert moving.free_distance(2.0, 0.0, 0.0) == pytest.approx(1.0, rel=1e-9)
    # the left wall seen at 18.4-30.65 deg stays there; 60 deg is unseen by the polar map
    assert math.isnan(polar.free_distance(2.0, 0.0, math.radians(60.0)))
    assert polar.free_distance(2.0, 0.0, math.radians(25.0)) == pytest.approx(
        1.0 / math.sin(math.radians(28.0)), abs=0.05)   # the cone's nearest edge


def test_the_keeps_asked_for_replace_the_map_oracles_own():
    from delfly_avoid.tools.bench.oracle import ORACLES, parser, with_keeps
    got = with_keeps(parser().parse_args(['--seen-s', '3', '20']).seen_s)
    maps = [label for label, o in ORACLES.items() if o.seen_s > 0]
    assert len(got) == len(ORACLES) + len(maps)
    for label in maps:
        assert got[f'{label} [3 s]'].seen_s == 3.0 and got[f'{label} [20 s]'].seen_s == 20.0
        assert got[f'{label} [3 s]'].seen_moving == ORACLES[label].seen_moving
    assert with_keeps(None) == ORACLES


def test_the_recorded_oracle_flights_fly_again_to_the_same_figures():
    from delfly_avoid.runs import fly_oracle, oracle_jobs
    from delfly_avoid.tools.results import KEPT, load
    recorded = {(r['room'], r['label']): r for r in load('oracles')['flights']
                if r['seed'] == 1}
    # two rooms of the test range, every oracle, through the flight library
    for job in oracle_jobs(['generated:20000', 'generated:island:20003'], [1], 60.0):
        got = fly_oracle(job)
        want = recorded[(got['room'], job.label)]
        for key in KEPT:
            if key == 'closest_approach_m' and isinstance(want[key], float) \
                    and math.isnan(want[key]):
                continue           # the old loop did not measure it
            assert got[key] == want[key], (job.label, got['room'], key)


def test_the_oracle_table_is_the_same_on_processes_and_on_a_local_dask_cluster():
    """--scheduler: the same flights on a LocalCluster's workers (127.0.0.1) as on processes."""
    pytest.importorskip('distributed')
    from delfly_avoid.runs.cluster import local_client
    from delfly_avoid.sim.oracle import ORACLES
    from delfly_avoid.tools.bench.oracle import table
    oracles = dict(list(ORACLES.items())[:2])
    rooms = ['generated:20000', 'generated:island:20003']
    on_processes = table(rooms, [1], oracles, duration=20.0, jobs=2)
    client = local_client(2)
    try:
        assert client.scheduler.address.startswith('tcp://127.0.0.1:')
        on_dask = table(rooms, [1], oracles, duration=20.0, client=client)
    finally:
        client.close()
        client.cluster.close()
    assert on_dask == on_processes
    assert [r['oracle'] for r in on_dask] == list(oracles)
