# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""rudder_controller as a process, and end to end: cue messages in, MAVLink packets out."""

import json
import math
import time

from harness import NodeProcess, RosTester
from mav_peer import free_port, Peer
import pytest
from std_msgs.msg import Float32, String

CUES = {'tau': 'optic_flow/tau', 'tau_sigma': 'optic_flow/tau_sigma',
        'yaw_rate': 'optic_flow/yaw_rate', 'entropy': 'appearance/entropy'}
SAFE = {'tau': 6.0, 'tau_sigma': 0.5, 'yaw_rate': 0.0, 'entropy': 4.0}


@pytest.fixture
def tester():
    with RosTester('rudder_test') as t:
        yield t


def cues(tester, seconds, rate=30.0, **values):
    v = dict(SAFE, **values)
    end = time.monotonic() + seconds
    while True:
        for k, topic in CUES.items():
            tester.publish(topic, Float32(data=float(v[k])))
        tester.spin(1.0 / rate)
        if time.monotonic() >= end:
            return


def controller(tester, **params):
    node = NodeProcess('rudder_controller', params=params)
    cmd = tester.collect('rudder/command', Float32)
    ev = tester.collect('avoidance/event', String)
    for topic in CUES.values():
        assert tester.wait_for_subscribers(topic), node.output()
    return node, cmd, ev


def test_controller_turns_reports_and_goes_quiet_when_stale(tester):
    node, cmd, ev = controller(tester)
    with node:
        cues(tester, 0.5)
        assert cmd.values() and set(cmd.values()) == {0.0}
        n = len(cmd)
        cues(tester, 0.2, entropy=1.5)                    # appearance detection
        assert tester.wait_for(lambda: len(ev) == 1, 2)
        e = json.loads(ev.msgs[0].data)
        assert e['cues'] == ['appearance'] and e['entropy'] == 1.5
        cues(tester, 1.0, tau=1.0, tau_sigma=0.5)         # still turning: no new event
        assert len(ev) == 1
        turn = cmd.values()[n:]
        assert turn and all(c == pytest.approx(-0.8) for c in turn[2:])
        cues(tester, 1.0)                                 # turn over: straight again
        assert cmd.values()[-1] == 0.0
        # 30 Hz while fresh
        start = len(cmd)
        cues(tester, 1.0)
        assert 25 <= len(cmd) - start <= 95              # timer + on-change publications
        # stale: no commands at all
        tester.spin(0.6)
        quiet = len(cmd)
        tester.spin(1.0)
        assert len(cmd) == quiet, 'commands went on without inputs'
        assert 'inputs stale' in node.output()


def test_controller_parameters_live(tester):
    node, cmd, ev = controller(tester)
    with node:
        name = '/rudder_controller'
        assert tester.set_parameters(name, {'entropy_threshold': 4.5}) == [(True, '')]
        cues(tester, 0.3)                                 # entropy 4.0 < 4.5 now fires
        assert tester.wait_for(lambda: len(ev) == 1, 2)
        # like `ros2 param set`, the service takes the parameters one at a time
        assert tester.set_parameters(name, {'use_optic_flow': False}) == [(True, '')]
        for change in ({'tau_max': -1.0}, {'turn_sequence': [-0.8, 0.2, 0.1]},
                       {'use_appearance': False}, {'turn_sequence': [-2.0, 1.0]},
                       {'turn_sequence': [-0.8, -1.0]}, {'input_timeout': 'x'}):
            (ok, reason), = tester.set_parameters(name, change)
            assert not ok and reason, change
        got = tester.get_parameters(name, ['tau_max', 'turn_sequence', 'use_appearance'])
        assert got == {'tau_max': 2.0, 'turn_sequence': [-0.8, 1.5], 'use_appearance': True}
        ok = tester.set_parameters(name, {'turn_sequence': [0.6, 0.2, -0.3, 0.2],
                                          'entropy_threshold': 2.2, 'use_optic_flow': True})
        assert all(o for o, _ in ok)
        cues(tester, 0.5, entropy=1.0)
        assert 0.6 in [round(c, 3) for c in cmd.values()]
        assert -0.3 in [round(c, 3) for c in cmd.values()]


def test_end_to_end_cues_to_mavlink(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    node, cmd, ev = controller(tester)
    bridge = NodeProcess('mavlink_bridge', params={'connection': f'udpout:127.0.0.1:{port}'})
    with node, bridge:
        assert tester.wait_for_subscribers('rudder/command', 2)
        cues(tester, 0.5)
        assert peer.wait_for(lambda m: m.get_type() == 'RC_CHANNELS_OVERRIDE'
                             and m.chan4_raw == 1500)
        t0 = time.monotonic()
        for k, topic in CUES.items():
            tester.publish(topic, Float32(data=float({**SAFE, 'tau': 0.8}[k])))
        hit = peer.wait_for(lambda m: m.get_type() == 'RC_CHANNELS_OVERRIDE'
                            and m.chan4_raw == 1100, 2)
        assert hit, bridge.output()
        print(f'cue -> packet {1e3 * (hit[0] - t0):.1f} ms')
        assert tester.wait_for(lambda: len(ev) == 1, 2)
        assert json.loads(ev.msgs[0].data)['cues'] == ['optic_flow']
        # inputs stop -> controller quiet -> bridge hands the rudder back within ~1 s
        t_stop = time.monotonic()
        rel = peer.wait_for(lambda m: m.get_type() == 'RC_CHANNELS_OVERRIDE'
                            and m.chan4_raw == 0, 3)
        assert rel and rel[0] - t_stop < 1.3
        assert not math.isnan(rel[0])
    peer.close()
