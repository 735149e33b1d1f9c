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

"""Closed loop through ROS and MAVLink: the simulator and the four nodes as processes."""

import json
import os

from delfly_avoid.tools import demo
from delfly_avoid.tools import flight_analysis
from delfly_avoid.tools.plot import turn_groups
from harness import read_bag
import pytest

ROOM, SEED, SECONDS = 'plain', 1, 20.0


def flight(tmp_path, name, cues, controller=None):
    sets = ['--set', f'controller={controller}'] if controller else []
    opts = demo.parser().parse_args(['--room', ROOM, '--seed', str(SEED), '--cues', cues,
                                     '--duration', str(SECONDS),
                                     '--output', str(tmp_path / name), *sets])
    return demo.run(opts)


@pytest.fixture(scope='module')
def flights(tmp_path_factory):
    base = tmp_path_factory.mktemp('closed_loop')
    # fig. 6's controller and the package's default (adaptive); the released rudder flies
    # in lock-step (test_lockstep_nodes.py: it hits a wall, and its relaunches)
    return {name: flight(base, name, cues, controller) for name, cues, controller in (
        ('paper', 'both', 'paper'), ('adaptive', 'both', None))}


# A real-time flight is not a replay: where the 13 Hz entropy and each command fall
# between the frames changes with the machine's load, so one seed flies a slightly
# different track every run (the exact flights are pinned in lock-step, in
# test_lockstep_nodes.py). In lock-step this seed's 20 s come no closer to a wall than
# 0.55 m (fig. 6) and 0.76 m (adaptive); seed 2's came within 0.17-0.18 m, which a
# real-time run's jitter crossed. Fig. 6 hits this room's walls 0.13 times a minute on
# held-out seeds, so it may touch one here; the released rudder hits them about 3 times
# in 20 s. The flight time is measured on the pose stamps, on the wall clock, while the
# simulator stops after its frames' 20 s: with a core kept busy its 30 Hz timer ran 1 %
# late (20.2 s).
MOST_COLLISIONS = {'paper': 1, 'adaptive': 0}


@pytest.mark.parametrize('name', ['paper', 'adaptive'])
def test_the_controllers_avoid_the_walls_in_real_time(flights, name):
    s = flights[name]
    assert s['controller'] == name
    assert s['flight_time_s'] == pytest.approx(SECONDS, abs=0.5)
    assert s['collisions'] <= MOST_COLLISIONS[name], s
    assert s['turns'] >= 1
    if s['collisions'] == 0:
        assert s['closest_approach_m'] > 0.14
    assert all(code == 0 for code in s['exit_codes'].values()), s['exit_codes']


def test_output_folder_bag_and_figure(flights):
    s = flights['paper']
    out = os.path.dirname(s['figure'])
    assert os.path.getsize(s['figure']) > 10000
    assert json.load(open(os.path.join(out, 'summary.json')))['turns'] == s['turns']
    topics = {}
    for topic, _t, msg in read_bag(os.path.join(out, 'bag')):  # rclpy reads the rosbags bag
        topics[topic] = topics.get(topic, 0) + 1
    for topic in ('/camera/image_raw', '/appearance/cues', '/optic_flow/cues',
                  '/rudder/command', '/avoidance/event', '/sim/pose', '/diagnostics'):
        assert topics.get(topic, 0) > 0, (topic, topics)
    # a 30 Hz camera; half of it is a bound that a loaded machine cannot break
    assert topics['/camera/image_raw'] >= 15 * SECONDS
    assert topics['/avoidance/event'] == s['turns']


def test_the_analysis_runs_on_its_own_on_the_bag(flights, tmp_path):
    s = flights['paper']
    bag = os.path.join(os.path.dirname(s['figure']), 'bag')
    assert flight_analysis.main([bag, '--room', ROOM, '--output', str(tmp_path)]) == 0
    again = json.load(open(tmp_path / 'summary.json'))
    assert (again['turns'], again['collisions']) == (s['turns'], s['collisions'])
    assert os.path.getsize(tmp_path / 'flight.png') > 10000


def test_every_combination_of_cues_gets_its_own_turn_colour():
    cues = [['optic_flow'], ['flow_lost'], ['half_appearance'], ['appearance', 'flow_lost'],
            ['flow_lost'], ['optic_flow', 'half']]
    turns = [{'t': float(k), 'x': 0.0, 'y': 0.0, 'cues': c} for k, c in enumerate(cues)]
    groups = turn_groups(turns)
    keys = [k for k, _, _ in groups]
    assert keys == ['optic_flow', 'optic_flow+half', 'appearance+flow_lost', 'flow_lost',
                    'half_appearance']                 # the listed first, then sorted
    assert len({c for _, c, _ in groups}) == len(groups)
    assert sorted(tr['t'] for _, _, pts in groups for tr in pts) == [0.0, 1, 2, 3, 4, 5]
    assert [tr['t'] for k, _, pts in groups if k == 'flow_lost' for tr in pts] == [1.0, 4.0]
