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

"""Command encoding and key handling of the MAVLink core, without ROS."""

import hashlib
import os

from delfly_avoid.link import mavlink as ml
import pytest


@pytest.mark.parametrize('cmd, reverse, pwm', [
    (0.0, False, 1500), (1.0, False, 2000), (-1.0, False, 1000), (-0.8, False, 1100),
    (0.5, True, 1250), (3.0, False, 2000), (-7.0, False, 1000), (0.0011, False, 1501)])
def test_pwm(cmd, reverse, pwm):
    assert ml.command_to_pwm(cmd, 1500, 500, reverse) == pwm


def test_channels_ignore_all_but_the_rudder_and_never_release_them():
    ch = ml.rc_override_channels(4, 1100)
    assert len(ch) == 18 and ch[3] == 1100
    assert all(v == 65535 for i, v in enumerate(ch) if i != 3)
    assert ml.rc_release_channels(4)[3] == 0
    assert ml.rc_release_channels(12)[11] == 65534          # channels 9-18 release value
    assert all(v == 65535 for i, v in enumerate(ml.rc_release_channels(12)) if i != 11)


def test_manual_control_axes():
    assert ml.manual_control_axes(-0.8) == (32767, 32767, 32767, -800)
    assert ml.manual_control_axes(2.0)[3] == 1000


def test_signing_key_forms(tmp_path):
    raw = bytes(range(32))
    p = tmp_path / 'k'
    p.write_bytes(raw)
    assert ml.load_signing_key(str(p)) == raw
    p.write_text(raw.hex() + '\n')
    assert ml.load_signing_key(str(p)) == raw
    p.write_text('correct horse battery staple\n')
    assert ml.load_signing_key(str(p)) == hashlib.sha256(b'correct horse battery staple').digest()
    p.write_text('')
    with pytest.raises(ValueError):
        ml.load_signing_key(str(p))
    with pytest.raises(ValueError, match='cannot read'):
        ml.load_signing_key(str(tmp_path / 'missing'))


@pytest.mark.faults
def test_link_faults_never_raise_and_back_off():
    t = [0.0]
    cfg = ml.LinkConfig(connection='/nonexistent/radio', reconnect_max_interval=2.0)
    link = ml.MavLink(cfg, clock=lambda: t[0])
    # a serial device is opened off the caller's thread: the send returns at once (the
    # attempt may already have failed by the time the call looks back)
    assert not link.send_command(0.5) and link.state in ('connecting', 'down')
    assert not link.wait_connected(5.0) and link.state == 'down' and link.last_error
    tries = link.opens
    intervals = []
    last = 0.0
    for k in range(400):
        t[0] = k * 0.05
        before = link._next_open
        link.send_heartbeat()
        link.wait_connected(5.0)
        if link._next_open != before:
            intervals.append(round(t[0] - last, 2))
            last = t[0]
    assert link.opens == tries == 0
    assert max(intervals) <= 2.05 and intervals[-1] >= 1.95     # capped exponential backoff


@pytest.mark.faults
def test_a_huge_signing_key_file_is_refused_unread(tmp_path):
    import time
    from delfly_avoid.link.mavlink import load_signing_key
    big = tmp_path / 'key'
    with open(big, 'wb') as f:
        f.truncate(1 << 30)                                    # 1 GB, sparse
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match='larger than'):
        load_signing_key(str(big))
    assert time.perf_counter() - t0 < 1.0


def test_importing_the_link_module_changes_no_environment():
    """MAVLINK20 is set when a link is made (mavutil_v2), not on import."""
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != 'MAVLINK20'}
    code = ('import os, delfly_avoid.link.mavlink as m; a = "MAVLINK20" in os.environ; '
            'v = m.mavutil_v2().mavlink.WIRE_PROTOCOL_VERSION; print(a, v)')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.stdout.split() == ['False', '2.0'], out.stderr
    code = ('from pymavlink import mavutil; import delfly_avoid.link.mavlink as m; '
            'm.mavutil_v2()')
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode != 0 and 'MAVLink 1' in out.stderr


def _listener():
    import socket
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(('127.0.0.1', 0))
    srv.listen(5)
    return srv


def _poll_until(link, predicate, seconds=10.0):
    import time
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        link.poll()
        if predicate():
            return True
        time.sleep(0.01)
    return False


@pytest.mark.faults
def test_a_tcp_peer_that_never_sends_heartbeat_is_reconnected_after_it_restarts():
    srv = _listener()
    port = srv.getsockname()[1]
    cfg = ml.LinkConfig(connection=f'tcp:127.0.0.1:{port}', reconnect_max_interval=0.2)
    link = ml.MavLink(cfg)
    try:
        assert link.wait_connected(5.0) and link.opens == 1
        peer, _ = srv.accept()
        assert link.send_heartbeat()
        assert link.summary() == 'open, nothing heard'
        peer.close()                                   # the peer goes away: EOF
        srv.close()
        assert _poll_until(link, lambda: link.state != 'open'), link.state
        assert 'EOF' in link.last_error or 'reset' in link.last_error, link.last_error
        import socket                                  # ... and comes back on its port
        srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        srv.bind(('127.0.0.1', port))
        srv.listen(5)
        assert _poll_until(link, lambda: link.state == 'open' and link.opens == 2), \
            (link.state, link.last_error)
        peer, _ = srv.accept()
        assert link.send_command(0.5)
        peer.settimeout(5.0)
        assert len(peer.recv(1024)) > 0                # the new connection carries frames
        peer.close()
    finally:
        link.close()
        srv.close()


@pytest.mark.faults
def test_a_connect_that_hangs_never_blocks_the_caller_and_times_out():
    import time
    from mav_peer import FullBacklog
    listener = FullBacklog()                           # connects to it hang
    port = listener.port
    cfg = ml.LinkConfig(connection=f'tcp:127.0.0.1:{port}', connect_timeout=2.0)
    link = ml.MavLink(cfg)
    try:
        t0 = time.monotonic()
        for _ in range(20):                            # every call returns at once
            assert not link.send_command(0.5)
            link.poll()
        assert time.monotonic() - t0 < 1.0 and link.state == 'connecting'
        assert not link.wait_connected(5.0)
        assert link.state == 'down' and 'timed out' in link.last_error, link.last_error
    finally:
        link.close()
        listener.close()


def test_the_link_summary_tells_heard_from_nothing_heard():
    link = ml.MavLink(ml.LinkConfig(connection='udpout:127.0.0.1:9'))
    try:
        assert link.ensure_open() and link.summary() == 'open, nothing heard'
        link.vehicle_last_seen = link.clock()
        assert link.summary() == 'open, vehicle heard'
    finally:
        link.close()
    assert link.summary() == 'closed'
