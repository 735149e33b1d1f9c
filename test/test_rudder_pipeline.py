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

"""rudder_controller as a process, and end to end: cue messages in, MAVLink packets out."""

import json
import math
import time

from delfly_avoid import cues as C
from delfly_avoid import topics as T
from delfly_avoid.base import params as P
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from harness import cue_msg, diagnostic_values, NodeProcess, paper_params
from mav_peer import free_port, Peer
import pytest
from std_msgs.msg import String

SAFE = {'tau': 6.0, 'tau_sigma': 0.5, 'yaw_rate': 0.0, 'entropy': 4.0}
RC = 'RC_CHANNELS_OVERRIDE'


def send_flow(tester, t, tau, tau_sigma, yaw_rate):
    tester.publish(T.FLOW, cue_msg(t, tau, tau_sigma, yaw_rate))


def send_entropy(tester, t, entropy):
    tester.publish(T.APPEARANCE, cue_msg(t, entropy, 100, math.log2(30)))


def send_cues(tester, stamp=None, **values):
    """Publish the cues of one image, stamped now (or ``stamp``)."""
    v = dict(SAFE, **values)
    t = tester.now() if stamp is None else stamp
    send_flow(tester, t, v['tau'], v['tau_sigma'], v['yaw_rate'])
    send_entropy(tester, t, v['entropy'])


def cues(tester, seconds, rate=30.0, **values):
    """Publish cue sets at ``rate`` for ``seconds``."""
    end = time.monotonic() + seconds
    while True:
        send_cues(tester, **values)
        tester.spin(1.0 / rate)
        if time.monotonic() >= end:
            return


def controller(tester, env=None, **params):
    """
    Start rudder_controller; return (node, commands, events) once it has answered.

    These are fig. 6's tests through the node: the paper's controller, unless a test
    names another.
    """
    node = NodeProcess('rudder_controller', params={'controller': 'paper',
                                                    **paper_params(**params)}, env=env)
    # the event collector first: discovery announces our readers in creation order, so
    # once the node's commands reach us it has matched the event reader too
    ev = tester.collect(T.EVENT, String)
    cmd = tester.collect(T.RUDDER, Vector3Stamped)
    if not tester.until(lambda: send_cues(tester), lambda: len(cmd) > 0):
        node.__exit__()
        raise AssertionError('rudder_controller never answered:\n' + node.output())
    cmd.msgs.clear()
    return node, cmd, ev


def test_controller_turns_reports_and_goes_quiet_when_stale(tester):
    # a turn (3 s) and an input timeout (2 s) long enough that a stalled, loaded machine
    # cannot end the turn or make the inputs stale in the middle of a phase of this test
    # the paper's entropy threshold, so that entropy 1.5 fires (the default is calibrated)
    node, cmd, ev = controller(tester, turn_sequence=[-0.8, 3.0], input_timeout=2.0,
                               entropy_threshold=2.2)
    with node:
        cues(tester, 0.5)
        assert cmd.values() and set(cmd.values()) == {0.0}
        n = len(cmd)
        cues(tester, 0.2, entropy=1.5)                    # appearance detection
        assert tester.wait_for(lambda: len(ev) == 1, 10)
        e = json.loads(ev.msgs[0].data)
        assert e['cues'] == ['appearance'] and e['entropy'] == 1.5
        cues(tester, 1.0, tau=1.0, tau_sigma=0.5)         # still turning: no new event
        assert len(ev) == 1
        turn = cmd.values()[n:]
        first = [round(c, 3) for c in turn].index(-0.8)
        assert all(c == pytest.approx(-0.8) for c in turn[first:])
        # the turn runs to its end, then straight again
        assert tester.until(lambda: cues(tester, 0.1), lambda: cmd.values()[-1] == 0.0, 10)
        assert len(ev) == 1
        # commands go on while the inputs are fresh (the rate itself: make bench)
        start = len(cmd)
        said = node.output().count('inputs stale')        # said once at start-up
        cues(tester, 1.0)
        assert len(cmd) - start >= 5
        # stale: no commands at all
        assert tester.wait_for(lambda: node.output().count('inputs stale') > said, 10)
        tester.spin(0.2)                                  # what was sent before arrives
        quiet = len(cmd)
        tester.spin(1.0)
        assert len(cmd) == quiet, 'commands went on without inputs'


def test_slow_images_get_the_keep_alive_at_rate_hz(tester):
    """
    The keep-alive timer is restarted by every command, yet still keeps rate_hz.

    With images at 2 Hz and rate_hz = 10 Hz the decision of each image is repeated (same
    stamp) until the next one; with 30 Hz images it never wakes the node (make bench).
    """
    node, cmd, _ = controller(tester, rate_hz=10.0, input_timeout=2.0)
    with node:
        for _ in range(4):
            send_cues(tester)
            tester.spin(0.5)
        stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in cmd.msgs]
        # about 4 images x 5 commands; a loaded machine may delay a few timer calls
        assert len(stamps) >= 10, len(stamps)
        assert len(set(stamps)) <= 5 and len(stamps) - len(set(stamps)) >= 6


MISSING_FILE = '/no/such/delfly_detector.json'


def test_the_old_names_of_the_plugins_rows_are_taken_at_start_and_refused_later(tester):
    """adaptive.memory_s and adaptive.turn_direction (old names) set the new rows at start."""
    node, cmd, ev = controller(tester, **{'adaptive.memory_s': 6.0,
                                          'adaptive.turn_direction': 'map'})
    with node:
        name = '/rudder_controller'
        got = tester.get_parameters(name, ['adaptive.memory.keep_s', 'adaptive.side_rule'])
        assert got == {'adaptive.memory.keep_s': 6.0, 'adaptive.side_rule': 'map'}
        (ok, reason), = tester.set_parameters(name, {'adaptive.memory_s': 2.0})
        assert not ok and 'adaptive.memory.keep_s' in reason
        assert node.alive()
        log = node.output()
    assert 'adaptive.memory_s is now adaptive.memory.keep_s' in log
    assert 'adaptive.turn_direction is now adaptive.side_rule' in log


def test_controller_parameters_live(tester):
    node, cmd, ev = controller(tester)
    with node:
        name = '/rudder_controller'
        assert tester.set_parameters(name, {'paper.entropy_threshold': 4.5}) == [(True, '')]
        cues(tester, 0.3)                                 # entropy 4.0 < 4.5 now fires
        assert tester.wait_for(lambda: len(ev) == 1, 10)
        # like `ros2 param set`, the service takes the parameters one at a time
        assert tester.set_parameters(name, {'use_optic_flow': False}) == [(True, '')]
        for change in ({'paper.tau_max': -1.0}, {'paper.turn_sequence': [-0.8, 0.2, 0.1]},
                       {'use_appearance': False}, {'paper.turn_sequence': [-2.0, 1.0]},
                       {'paper.turn_sequence': [-0.8, -1.0]}, {'input_timeout': 'x'}):
            (ok, reason), = tester.set_parameters(name, change)
            assert not ok and reason, change
        (ok, reason), = tester.set_parameters(name, {'adaptive.learned.file': MISSING_FILE})
        assert not ok and reason.startswith('adaptive.learned.file: cannot read detector')
        assert tester.set_parameters(name, {'adaptive.learned.file': 'default'}) == \
            [(True, '')]
        assert tester.get_parameters(name, ['adaptive.learned.file']) == \
            {'adaptive.learned.file': 'default'}
        got = tester.get_parameters(name, ['paper.tau_max', 'paper.turn_sequence',
                                           'use_appearance'])
        assert got == {'paper.tau_max': P.defaults('rudder_controller')['paper.tau_max'],
                       'paper.turn_sequence': [-0.8, 1.5], 'use_appearance': True}
        ok = tester.set_parameters(name, {'paper.turn_sequence': [0.6, 0.2, -0.3, 0.2],
                                          'paper.entropy_threshold': 2.2, 'use_optic_flow': True})
        assert all(o for o, _ in ok)
        assert tester.until(lambda: cues(tester, 0.1, entropy=1.0),
                            lambda: -0.3 in [round(c, 3) for c in cmd.values()], 10)
        assert 0.6 in [round(c, 3) for c in cmd.values()]


def test_the_controller_subscribes_to_the_cues_its_policy_reads_and_follows_a_change(
        tester):
    """An image's own cues and the policy's needs; a side rule set while running brings its."""
    with NodeProcess('rudder_controller') as node:           # adaptive, side rule memory
        def subscribers(topic):
            return tester.node.count_subscribers(topic)
        assert tester.wait_for(lambda: subscribers(T.FLOW) == 1, 30), node.output()
        assert tester.wait_for(lambda: subscribers(T.APPEARANCE_HALVES) == 1, 10)
        assert subscribers(C.FLOW_COLUMNS.topic) == 0 and subscribers(T.APPEARANCE) == 1
        assert tester.set_parameters('/rudder_controller', {'adaptive.side_rule': 'map'}) == \
            [(True, '')]
        assert tester.wait_for(lambda: subscribers(C.FLOW_COLUMNS.topic) == 1, 10)   # the map's
        assert tester.set_parameters('/rudder_controller', {'controller': 'paper'}) == \
            [(True, '')]
        assert tester.wait_for(lambda: subscribers(C.FLOW_COLUMNS.topic) == 0 and
                               subscribers(T.FLOW_HALVES) == 0, 10)       # fig. 6 reads none
        assert subscribers(T.FLOW) == 1 and subscribers(T.APPEARANCE) == 1


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_end_to_end_cues_to_mavlink(tester, executor):
    """Either executor (nodes/common.run): the same commands, turn and release."""
    env = {'DELFLY_AVOID_EXECUTOR': executor}
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    node, cmd, ev = controller(tester, env=env)
    bridge = NodeProcess('mavlink_bridge', params={'connection': f'udpout:127.0.0.1:{port}'},
                         env=env)
    with node, bridge:
        assert tester.until(lambda: cues(tester, 0.1),
                            lambda: peer.wait_for(lambda m: m.get_type() == RC
                                                  and m.chan4_raw == 1500, 0.01), 20), \
            bridge.output()
        t0 = time.monotonic()
        send_cues(tester, tau=0.8)
        hit = peer.wait_for(lambda m: m.get_type() == RC and m.chan4_raw == 1100, 10)
        assert hit, bridge.output()
        print(f'cue -> packet {1e3 * (hit[0] - t0):.1f} ms (figures: make bench)')
        assert tester.wait_for(lambda: len(ev) == 1, 10)
        assert json.loads(ev.msgs[0].data)['cues'] == ['optic_flow']
        # inputs stop -> controller quiet after input_timeout -> bridge releases after
        # command_timeout: 0.5 s + 0.5 s, with 1 s to spare for a loaded machine
        t_stop = time.monotonic()
        rel = peer.wait_for(lambda m: m.get_type() == RC and m.chan4_raw == 0, 5)
        assert rel and rel[0] - t_stop < 0.5 + 0.5 + 1.0
    peer.close()


def test_no_decision_mixes_images_reordered_or_dropped(tester):
    """
    Cues of interleaved images, reordered and thinned: each decision is one image's.

    Odd images fire the optic-flow rule while the MAV yaws at 20 deg/s (the gate blocks
    them); even images see nothing while it flies straight. Deciding tau_OF of an odd
    image with the yaw rate of an even one, as three separate topics allowed, turns; one
    image at a time, no turn may start. Nor may the entropy of a later image decide an
    earlier one. A turn's event carries the stamp of the image that started it.
    """
    node, cmd, ev = controller(tester, input_timeout=5.0, entropy_threshold=2.2)
    with node:
        diag = tester.collect(T.DIAGNOSTICS, DiagnosticArray)

        def report(since=0.0):
            got = list(diagnostic_values(diag, 'rudder_controller', since))
            return {k: int(v) for k, v in got[-1].items() if v.isdigit()} if got else None
        tester.spin(0.2)                        # the probes' cues are in
        since = time.monotonic()
        assert tester.wait_for(lambda: report(since), 15)
        base = report(since)
        t0 = tester.now()
        stamps = [t0 + 0.01 * k for k in range(1, 121)]
        order = list(range(120))
        for k in range(0, 120, 10):            # every tenth pair swapped: a late image
            order[k], order[k + 1] = order[k + 1], order[k]
        sent = sent_odd = late = 0
        newest = -1.0
        for k in order:
            if k % 7 == 3:                      # dropped
                continue
            late += stamps[k] < newest
            newest = max(newest, stamps[k])
            blocked = k % 2 == 1
            send_entropy(tester, stamps[k], 4.0)
            send_flow(tester, stamps[k], 1.0 if blocked else 6.0, 0.5,
                      math.radians(20.0) if blocked else 0.0)
            sent, sent_odd = sent + 1, sent_odd + blocked
            tester.spin(0.01)

        def settled():                          # two reports in a row with the same count
            got = [int(v['flow_received'])
                   for v in diagnostic_values(diag, 'rudder_controller', since)]
            return len(got) >= 2 and got[-1] == got[-2] and got[-1] > base['flow_received']
        tester.spin(0.3)
        assert tester.wait_for(settled, 20), node.output()
        r = report(since)
        keys = ('flow_received', 'late_images', 'detections_blocked_by_yaw_gate', 'turns')
        got = {k: r[k] - base[k] for k in keys}
        assert got['turns'] == 0 and len(ev) == 0, [m.data for m in ev.msgs]
        assert set(cmd.values()) == {0.0}
        assert late >= 5 and got['late_images'] >= 1, (got, late)
        if got['flow_received'] == sent:        # nothing lost on the way: exact
            assert got['late_images'] == late, (got, late)
            assert got['detections_blocked_by_yaw_gate'] == sent_odd, (got, sent_odd)
        else:                                   # a loaded machine may drop a few (depth 10)
            assert got['flow_received'] >= sent // 2, (got, sent)
            assert got['detections_blocked_by_yaw_gate'] >= sent_odd // 3, (got, sent_odd)
        # the entropy of a later image (a wall) is there before an earlier image's flow
        t1 = max(tester.now(), stamps[-1] + 0.1)
        have = r['appearance_received']
        send_entropy(tester, t1, 4.0)
        send_entropy(tester, t1 + 0.02, 1.0)
        assert tester.wait_for(lambda: report()['appearance_received'] >= have + 2, 15)
        send_flow(tester, t1, 6.0, 0.5, 0.0)          # decided with its own 4.0: no turn
        send_flow(tester, t1 + 0.02, 6.0, 0.5, 0.0)   # its own 1.0 bits: a turn
        assert tester.wait_for(lambda: len(ev) >= 1, 10), node.output()
        tester.spin(0.3)
        assert len(ev) == 1
        e = json.loads(ev.msgs[0].data)
        assert e['cues'] == ['appearance'] and e['stamp'] == pytest.approx(t1 + 0.02, abs=1e-6)
        # the turn's first command answers that image, and carries its stamp exactly
        assert tester.wait_for(lambda: -0.8 in [round(c, 3) for c in cmd.values()], 10)
        first = next(m for m in cmd.msgs if round(m.vector.x, 3) == -0.8)
        sent = cue_msg(t1 + 0.02, 0.0).header.stamp
        assert (first.header.stamp.sec, first.header.stamp.nanosec) == (sent.sec, sent.nanosec)


def test_the_plumbing_benchmark_carries_every_frame_to_the_vehicle_end():
    """bench.plumbing (the pipeline's lower bound) flies its graph and counts what it measures."""
    from delfly_avoid.tools.bench import plumbing as bench_plumbing
    r = bench_plumbing.main(['--duration', '3', '--warm-up', '2'])
    # 30 Hz frames stamped in 3 s, one answer at most each: at most 91. It carried 90 of
    # them (29.9-30.0 packets a second) here on 2026-12-25 under load, and 81-85 at
    # bd79938; the 45-54 seen on 2026-12-24 (about half) did not come back. The lower
    # bound is what the graph must carry on a loaded machine: half the frames
    assert 45 <= r['n'] <= 91, r
    assert 10.0 <= r['packets_hz'] <= 32.0, r
    assert 0.0 < r['median_ms'] <= r['p99_ms'] < 1000.0, r
    assert set(r['cpu']) == set(bench_plumbing.ROLES) and all(
        0.0 < v < 200.0 for v in r['cpu'].values()), r
