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

"""The mavlink_bridge node against an independent pymavlink peer on 127.0.0.1."""

import os
import signal
import time
import tty

from delfly_avoid import topics as T
from diagnostic_msgs.msg import DiagnosticArray
from harness import cue_msg, NodeProcess
from mav_peer import free_port, FullBacklog, Peer
import pytest

RC = 'RC_CHANNELS_OVERRIDE'


def chan(m, k):
    return getattr(m, f'chan{k}_raw')


def bridge(tester, connection, **params):
    node = NodeProcess('mavlink_bridge', params={'connection': connection, **params})
    assert tester.wait_for_subscribers(T.RUDDER), node.output()
    return node


def command(tester, value, seconds=0.0, rate=30.0):
    """Publish one rudder command value, repeated for ``seconds``."""
    end = time.monotonic() + seconds
    while True:
        tester.publish(T.RUDDER, cue_msg(tester.now(), value))
        if time.monotonic() >= end:
            return
        tester.spin(1.0 / rate)


def is_override(m, pwm=None, ch=4):
    return m.get_type() == RC and (pwm is None or chan(m, ch) == pwm)


def until_seen(tester, peer, value, predicate, timeout=20.0):
    """
    Command ``value`` until the peer receives a message that satisfies predicate.

    The first command after a start is resent until it is answered, since a message sent
    before the bridge has matched our publisher is lost. Return (time, msg).
    """
    hit = []

    def seen():
        hit.extend(peer.wait_for(predicate, 0.01) or [])
        return bool(hit)
    assert tester.until(lambda: command(tester, value), seen, timeout), 'nothing seen'
    return tuple(hit)


def until_override(tester, peer, value, pwm, ch=4):
    """Command ``value`` until the peer sees the override ``pwm`` on channel ``ch``."""
    return until_seen(tester, peer, value, lambda m: is_override(m, pwm, ch))


def test_exact_pwm_channels_ids_and_release_after_timeout(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    with bridge(tester, f'udpout:127.0.0.1:{port}') as node:
        m = until_override(tester, peer, 0.5, 1750)[1]
        assert (m.target_system, m.target_component) == (1, 1)
        assert (m.get_srcSystem(), m.get_srcComponent()) == (255, 190)
        assert all(chan(m, k) == 65535 for k in range(1, 19) if k != 4)
        command(tester, -0.8, seconds=1.0)
        last = time.monotonic()
        rel = peer.wait_for(lambda m: is_override(m, 0), timeout=5.0)
        assert rel, 'no release after the command stopped'
        delay = rel[0] - last
        print(f'release {delay * 1e3:.0f} ms after the last command (figures: make bench)')
        # never before command_timeout (0.5 s); the 1 s beyond it is for a loaded machine
        assert 0.45 <= delay <= 0.5 + 1.0
        assert any(is_override(m, 1100) for _, m in peer.received)
        # after the release: no more overrides of the rudder
        peer.pump(1.0)
        after = [m for t, m in peer.of_type(RC, since=rel[0] + 0.2)]
        assert all(chan(m, 4) == 0 for m in after)
        assert node.alive()
    peer.close()


def test_heartbeat_rate_and_ids(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    with bridge(tester, f'udpout:127.0.0.1:{port}'):
        assert peer.wait_for(lambda m: m.get_type() == 'HEARTBEAT', 10)
        start = time.monotonic()
        assert peer.wait_for(lambda m: len(peer.of_type('HEARTBEAT', since=start)) >= 3, 10)
        hbs = peer.of_type('HEARTBEAT', since=start)
    # 1 Hz; the exact rate and jitter are in make bench, here only what load cannot move
    gaps = [b[0] - a[0] for a, b in zip(hbs, hbs[1:])]
    assert all(0.5 < g < 2.0 for g in gaps), gaps
    m = hbs[0][1]
    assert (m.get_srcSystem(), m.get_srcComponent(), m.type) == (255, 190, 6)   # MAV_TYPE_GCS
    peer.close()


@pytest.mark.faults
def test_release_on_sigint_and_clean_exit(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    node = bridge(tester, f'udpout:127.0.0.1:{port}')
    until_override(tester, peer, 0.3, 1650)
    t_sig = time.monotonic()
    rc = node.stop(signal.SIGINT)
    rel = peer.wait_for(lambda m: is_override(m, 0), timeout=5.0)
    # released on the way out, long before command_timeout would have (figures: make bench)
    assert rel and rel[0] - t_sig < 5.0, node.output()
    assert rc == 0, node.output()
    peer.close()


def test_manual_control_reverse_and_other_channel(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    with bridge(tester, f'udpout:127.0.0.1:{port}', output='manual_control'):
        m = until_seen(tester, peer, -0.8, lambda m: m.get_type() == 'MANUAL_CONTROL')[1]
        assert (m.target, m.x, m.y, m.z, m.r) == (1, 32767, 32767, 32767, -800)
    port = free_port()
    peer2 = Peer(f'udpin:127.0.0.1:{port}')
    with bridge(tester, f'udpout:127.0.0.1:{port}', rc_channel=10, reverse=True):
        hit = until_override(tester, peer2, 0.5, 1250, ch=10)
        assert chan(hit[1], 4) == 65535
        rel = peer2.wait_for(lambda m: is_override(m, 65534, ch=10), timeout=5.0)
        assert rel                                   # channels 9-18 release with 65534
    peer.close()
    peer2.close()


def diagnostics(tester):
    out = tester.collect(T.DIAGNOSTICS, DiagnosticArray)

    def latest(key):
        for msg in reversed(out.msgs):
            for st in msg.status:
                if st.name.endswith('mavlink_bridge'):
                    return {kv.key: kv.value for kv in st.values}.get(key)
        return None
    return latest


@pytest.mark.faults
def test_signing_wrong_key_ignored(tester, tmp_path):
    import hashlib
    key_file = tmp_path / 'key'
    key_file.write_text('delfly passphrase\n')
    key = hashlib.sha256(b'delfly passphrase').digest()          # as MAVProxy derives it
    port, bad_port = free_port(), free_port()
    good = Peer(f'udpin:127.0.0.1:{port}', key=key)
    wrong = Peer(f'udpin:127.0.0.1:{bad_port}', key=bytes(32))
    with bridge(tester, f'udpout:127.0.0.1:{port}', signing_key_file=str(key_file)) as node:
        hit = until_override(tester, good, 0.2, 1600)
        assert hit[1]._signed
        log = node.output()
    assert 'delfly passphrase' not in log and key.hex() not in log
    with bridge(tester, f'udpout:127.0.0.1:{bad_port}', signing_key_file=str(key_file)):
        # the frames arrive (as data it cannot read) while commands flow for a second
        until_seen(tester, wrong, 0.2, lambda m: m.get_type() == 'BAD_DATA')
        command(tester, 0.2, seconds=1.0)
        wrong.pump(0.5)
    assert not any(is_override(m) for _, m in wrong.received)   # a wrong key reads nothing
    good.close()
    wrong.close()


@pytest.mark.parametrize('vehicle_key, seen',
                         [('wrong', False), ('none', False), ('right', True)])
@pytest.mark.faults
def test_signed_bridge_accepts_only_the_right_keys_heartbeats(tester, tmp_path,
                                                              vehicle_key, seen):
    import hashlib
    key_file = tmp_path / 'key'
    key_file.write_text('delfly passphrase\n')
    key = {'wrong': bytes(32), 'none': None,
           'right': hashlib.sha256(b'delfly passphrase').digest()}[vehicle_key]
    port = free_port()
    vehicle = Peer(f'udpin:127.0.0.1:{port}', key=key)
    latest = diagnostics(tester)
    with bridge(tester, f'udpout:127.0.0.1:{port}', signing_key_file=str(key_file)):
        assert vehicle.wait_for(lambda m: m.get_type() == 'HEARTBEAT' or
                                m.get_type() == 'BAD_DATA', 10)     # learn the address
        if seen:
            done = lambda: latest('vehicle_heartbeat_seen') == 'True'  # noqa: E731
        else:          # the bridge has read our heartbeats, counted them bad, not as seen
            done = lambda: latest('bad_frames_received') not in (None, '0') \
                and latest('vehicle_heartbeat_seen') == 'False'  # noqa: E731
        assert tester.until(vehicle.heartbeat, done, 20, period=0.25)
    vehicle.close()


def test_serial_radio_through_a_pty(tester, tmp_path):
    master, slave = os.openpty()
    tty.setraw(master)
    os.set_blocking(master, False)
    peer = Peer(fd=master)
    with bridge(tester, os.ttyname(slave), baudrate=57600):
        until_override(tester, peer, -0.8, 1100)
        assert peer.wait_for(lambda m: m.get_type() == 'HEARTBEAT', timeout=10)
    os.close(master)
    os.close(slave)


@pytest.mark.faults
def test_missing_radio_then_plugged_in_then_unplugged(tester, tmp_path):
    dev = tmp_path / 'ttyRADIO'
    latest = diagnostics(tester)
    with bridge(tester, str(dev), reconnect_max_interval=0.5) as node:
        command(tester, 0.1, seconds=1.5)
        assert node.alive()
        assert tester.wait_for(lambda: latest('link_state') == 'down', 10), node.output()
        master, slave = os.openpty()
        tty.setraw(master)
        os.set_blocking(master, False)
        os.symlink(os.ttyname(slave), dev)
        peer = Peer(fd=master)
        until_override(tester, peer, 0.1, 1550)
        os.close(master)                          # radio unplugged
        os.close(slave)
        os.unlink(dev)
        command(tester, 0.1, seconds=2.0)
        assert node.alive()
        assert tester.wait_for(lambda: latest('link_state') == 'down', 10)


@pytest.mark.faults
def test_tcp_peer_refused_then_listening(tester):
    port = free_port(kind=1)
    latest = diagnostics(tester)
    with bridge(tester, f'tcp:127.0.0.1:{port}', reconnect_max_interval=0.5) as node:
        command(tester, 0.0, seconds=1.0)
        assert node.alive()
        assert tester.wait_for(lambda: latest('link_state') == 'down', 10), node.output()
        peer = Peer(f'tcpin:127.0.0.1:{port}')
        until_override(tester, peer, 0.4, 1700)
        peer.close()


def test_commands_faster_than_the_repeat_rate_go_out_once_each_and_then_repeat(tester):
    """
    Each command is sent at once and the repeat is due 1 / send_rate_hz after it.

    So 30 Hz commands are not repeated on top at 20 Hz (about 50 packets a second before
    the repeat timer was restarted by every command); when they stop, the repeats go on
    until command_timeout.
    """
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    with bridge(tester, f'udpout:127.0.0.1:{port}', command_timeout=5.0):
        until_override(tester, peer, 0.2, 1600)
        peer.pump(0.1)
        start = time.monotonic()
        sent = 0
        while time.monotonic() < start + 2.0:
            tester.publish(T.RUDDER, cue_msg(tester.now(), 0.2))
            sent += 1
            tester.spin(1.0 / 30)
        # the last command's packet: every command has been answered by then
        assert peer.wait_for(lambda m: len(peer.of_type(RC, since=start)) >= sent, 10)
        got = len(peer.of_type(RC, since=start))
        # a repeat only where the stream stalled for more than 50 ms (a loaded machine)
        assert sent <= got <= 1.25 * sent, (sent, got)
        last = time.monotonic()
        assert peer.wait_for(lambda m: len(peer.of_type(RC, since=last)) >= 5, 10)
        assert all(is_override(m, 1600) for _, m in peer.of_type(RC, since=last))
    peer.close()


def test_live_parameter_changes(tester):
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    latest = diagnostics(tester)
    # a command_timeout that a slow parameter-service call cannot outlast on a loaded
    # machine: a release in this test comes from the channel change alone
    with bridge(tester, f'udpout:127.0.0.1:{port}', command_timeout=5.0):
        until_override(tester, peer, 0.2, 1600)
        # the repeat rate changes without reopening the radio: no release, overriding goes on
        changed = time.monotonic()
        assert tester.set_parameters('/mavlink_bridge', {'send_rate_hz': 5.0}) == [(True, '')]
        command(tester, 0.2, seconds=0.4)
        peer.pump(0.1)
        assert not any(is_override(m, 0) for _, m in peer.of_type(RC, since=changed))
        assert tester.wait_for(lambda: latest('overriding') == 'True', 10)
        # the rudder channel changes: the old one is released, the new one commanded
        assert tester.set_parameters('/mavlink_bridge', {'rc_channel': 5}) == [(True, '')]
        assert peer.wait_for(lambda m: is_override(m, 0), 10)
        until_override(tester, peer, 0.2, 1600, ch=5)
        (ok, reason), = tester.set_parameters('/mavlink_bridge', {'connection': 'http://x'})
        assert not ok and reason
    peer.close()


@pytest.mark.faults
def test_release_on_time_while_parameter_changes_and_cpu_load_keep_the_node_busy(tester):
    import subprocess
    import sys
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    latest = diagnostics(tester)
    hog = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    client = tester.node.create_client(SetParameters, '/mavlink_bridge/set_parameters')
    try:
        with bridge(tester, f'udpout:127.0.0.1:{port}') as node:
            assert client.wait_for_service(timeout_sec=10.0)
            # the reply path is matched once a request is answered (harness.RosTester._call)
            assert tester.answered(client, SetParameters.Request()) is not None
            until_override(tester, peer, -0.8, 1100)
            command(tester, -0.8, seconds=0.5)
            last = time.monotonic()
            # the turn ends; parameter changes keep the default group busy meanwhile, in
            # bursts of 5 (a service queue holds 10 requests)
            done = 0
            k = 0
            while time.monotonic() - last < 1.5:
                futures = []
                for _ in range(5):
                    k += 1
                    req = SetParameters.Request(parameters=[
                        Parameter('heartbeat_rate_hz', value=1.0 + (k % 2)).to_parameter_msg(),
                        Parameter('send_rate_hz', value=20.0 + (k % 2)).to_parameter_msg()])
                    futures.append(client.call_async(req))
                assert tester.wait_for(lambda: all(f.done() for f in futures), 10)
                assert all(r.successful for f in futures for r in f.result().results)
                done += len(futures)
            rel = peer.wait_for(lambda m: is_override(m, 0), timeout=5.0)
            assert rel, 'no release after the command stopped'
            assert tester.wait_for(lambda: latest('releases_on_timeout') == '1', 10)
            delay = float(latest('release_after_ms_last'))
            print(f'release {delay:.1f} ms after the last command (node clock), with '
                  f'{done} parameter changes in 1.5 s and one core busy')
            # command_timeout (0.5 s) plus a margin that load cannot break (559.5 ms seen in
            # a CI run), well short of the 1.5 s the busy callbacks would hold a release
            # that ran on the executor
            assert 500.0 - 2.0 <= delay <= 1000.0, delay
            assert node.alive()
    finally:
        tester.node.destroy_client(client)
        hog.kill()
        hog.wait()
        peer.close()


@pytest.mark.faults
def test_a_connect_that_hangs_leaves_diagnostics_and_parameters_answering(tester):
    listener = FullBacklog()
    port = listener.port
    out = tester.collect(T.DIAGNOSTICS, DiagnosticArray)
    latest = diagnostics(tester)
    try:
        with bridge(tester, f'tcp:127.0.0.1:{port}', connect_timeout=3.0) as node:
            t0 = time.monotonic()
            assert tester.wait_for(lambda: latest('link_state') == 'connecting', 10)
            # while the connect hangs, the node answers its parameter service ...
            assert tester.get_parameters('/mavlink_bridge', ['connect_timeout']) == \
                {'connect_timeout': 3.0}
            # ... and goes on reporting (before: no diagnostics for 28 s)
            n = len(out.msgs)
            assert tester.wait_for(lambda: len(out.msgs) >= n + 2, 10)
            assert tester.wait_for(lambda: latest('link_state') == 'down', 15)
            assert 'timed out' in latest('last_error'), latest('last_error')
            assert time.monotonic() - t0 < 15 and node.alive()
    finally:
        listener.close()
