# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Closed loop through ROS and MAVLink: the simulator and the four nodes as processes."""

import json
import os

from delfly_avoid.tools import demo
from delfly_avoid.tools import flight_analysis
from delfly_avoid.tools.flight_analysis import read_flight
from delfly_avoid.tools.plot import flight_segments, turn_groups
from harness import read_bag
import numpy as np
import pytest

ROOM, SEED, SECONDS = 'plain', 2, 20.0


def flight(tmp_path, name, rule, controller=None):
    sets = ['--set', f'controller={controller}'] if controller else []
    opts = demo.parser().parse_args(['--room', ROOM, '--seed', str(SEED), '--rule', rule,
                                     '--duration', str(SECONDS),
                                     '--output', str(tmp_path / name), *sets])
    return demo.run(opts)


@pytest.fixture(scope='module')
def flights(tmp_path_factory):
    base = tmp_path_factory.mktemp('closed_loop')
    # fig. 6's controller, the package's default (adaptive), and the rudder released
    return {name: flight(base, name, rule, controller) for name, rule, controller in (
        ('paper', 'paper', 'paper'), ('adaptive', 'paper', None), ('none', 'none', None))}


@pytest.mark.parametrize('name', ['paper', 'adaptive'])
def test_the_controllers_fly_without_collision(flights, name):
    s = flights[name]
    assert s['controller'] == name
    assert s['flight_time_s'] == pytest.approx(SECONDS, abs=0.1)
    assert s['collisions'] == 0, s
    assert s['turns'] >= 1 and s['closest_approach_m'] > 0.14
    assert all(code == 0 for code in s['exit_codes'].values()), s['exit_codes']


def test_released_rudder_hits_a_wall(flights):
    s = flights['none']
    assert s['collisions'] >= 1 and s['turns'] == 0, s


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


def test_a_relaunch_is_not_drawn_as_flight(flights):
    # the released rudder hits walls; each hit relaunches the DelFly at the room's start
    s = flights['none']
    data, _turns, collisions, _counts = read_flight(
        os.path.join(os.path.dirname(s['figure']), 'bag'))
    pose = np.array(data['pose'])
    t, xy = pose[:, 0], pose[:, 1:3]
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert len(collisions) >= 1 and steps.max() > 1.0     # the track does jump somewhere
    segments = flight_segments(t, [c['t'] for c in collisions])
    assert len(segments) == len(collisions) + 1
    # 0.6 m/s at 30 Hz is 0.02 m a frame: within a segment nothing jumps, even with frames
    # lost on a loaded machine
    for seg in segments:
        if len(seg) > 1:
            assert np.hypot(*np.diff(xy[seg], axis=0).T).max() < 0.2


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
