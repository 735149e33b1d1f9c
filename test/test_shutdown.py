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
Ctrl-C as a ROS user gives it: two SIGINTs, and every node exits 0 without a traceback.

A terminal's Ctrl-C signals the whole process group and ``ros2 launch`` forwards SIGINT
to each node again, so every node gets (at least) two; the second must not land inside
``destroy_node()`` or in the interpreter's finalization (exit code -2, "process has
died"). Here every node gets two SIGINTs 50 ms apart, alone and as one launched group,
and the bridge still hands the rudder back to the pilot on the way out.
"""

import contextlib
import os
import signal
import subprocess
import threading
import time

import cv2
from delfly_avoid import topics as T
from harness import cue_msg, NodeProcess, RosTester
from mav_peer import free_port, Peer
import numpy as np
import pytest

RC = 'RC_CHANNELS_OVERRIDE'


@contextlib.contextmanager
def station(tmp_path):
    """Yield (tester, the radio's end, {exe: params}); kill what is left at the end."""
    port = free_port()
    peer = Peer(f'udpin:127.0.0.1:{port}')
    procs = {}
    try:
        with RosTester('shutdown_test') as tester:
            yield tester, peer, nodes(tmp_path, port), procs
    finally:
        for p in procs.values():
            p.stop(signal.SIGKILL)
        peer.close()


def released(peer):
    """Return whether the radio's last override handed the rudder back to the pilot (PWM 0)."""
    peer.pump(0.2)                            # what is still on its way
    overrides = [m for _t, m in peer.received if m.get_type() == RC]
    return bool(overrides) and overrides[-1].chan4_raw == 0


@contextlib.contextmanager
def listening(peer):
    """
    Keep reading the radio's socket meanwhile.

    The bridge streams its overrides at the repeat rate; unread, they fill the socket's
    receive buffer (about 256 datagrams) within seconds, and the kernel drops what comes
    after: the release that the bridge sends last.
    """
    stop = threading.Event()

    def pump():
        while not stop.is_set():
            peer.pump(0.02)
    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    try:
        yield
    finally:
        stop.set()
        reader.join()


def nodes(tmp_path, bridge_port):
    """Return {executable: parameters} of every node, each doing its work when stopped."""
    folder = tmp_path / 'frames'
    folder.mkdir()
    rng = np.random.default_rng(0)
    for k in range(5):
        cv2.imwrite(str(folder / f'image_{k}.png'),
                    rng.integers(0, 255, (120, 160), dtype=np.uint8))
    return {
        'camera_source': {'source': str(folder), 'loop': True, 'rate_hz': 100.0,
                          'wait_for_subscriber': False},
        'texton_entropy': {},
        'optic_flow': {},
        'rudder_controller': {},
        'mavlink_bridge': {'connection': f'udpout:127.0.0.1:{bridge_port}'},
        'delfly_sim': {'mavlink_connection': f'udpin:127.0.0.1:{free_port()}'},
        'bag_recorder': {'output': str(tmp_path / 'bag')},
    }


def wait_until_up(tester, procs):
    """Wait until every node's parameter service answers: constructed and spinning."""
    for name, p in procs.items():
        assert tester.get_parameters(f'/{name}', ['use_sim_time']), p.output()


def twice(send):
    """Send SIGINT twice, 50 ms apart, as a terminal and ``ros2 launch`` do."""
    send()
    time.sleep(0.05)
    send()


def assert_clean_exits(procs, timeout=30.0):
    end = time.monotonic() + timeout
    for name, p in procs.items():
        try:
            p.proc.wait(max(end - time.monotonic(), 1.0))
        except subprocess.TimeoutExpired:
            p.proc.send_signal(signal.SIGUSR1)    # the node's faulthandler: where it waits
            time.sleep(1.0)
            raise AssertionError(f'{name} did not exit:\n{p.output()[-4000:]}') from None
        out = p.output()
        assert p.proc.returncode == 0, f'{name} exit code {p.proc.returncode}:\n{out[-2000:]}'
        assert 'Traceback' not in out and 'KeyboardInterrupt' not in out, f'{name}:\n{out}'


def test_every_node_exits_0_without_a_traceback_on_two_sigints(tmp_path):
    with station(tmp_path) as (tester, peer, every, procs):
        with listening(peer):
            procs.update({exe: NodeProcess(exe, params=params)
                          for exe, params in every.items()})
            wait_until_up(tester, procs)
            for p in procs.values():
                twice(lambda: p.proc.send_signal(signal.SIGINT))
            assert_clean_exits(procs)
        assert released(peer)                 # the bridge's last word: back to the pilot


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_a_launched_group_stops_cleanly_on_a_double_ctrl_c(tmp_path, executor):
    """The ground station as `ros2 launch` runs it: one process group, SIGINT forwarded."""
    names = ['camera_source', 'texton_entropy', 'optic_flow', 'rudder_controller',
             'mavlink_bridge']
    env = {'DELFLY_AVOID_EXECUTOR': executor}
    with station(tmp_path) as (tester, peer, every, procs):
        first = NodeProcess(names[0], params=every[names[0]], process_group=0, env=env)
        group = os.getpgid(first.proc.pid)
        procs[names[0]] = first
        procs.update({exe: NodeProcess(exe, params=every[exe], process_group=group, env=env)
                      for exe in names[1:]})
        wait_until_up(tester, procs)
        # the controller is steering: a command reaches the radio before the Ctrl-C
        assert tester.until(lambda: tester.publish(T.RUDDER, cue_msg(tester.now(), 0.5)),
                            lambda: peer.wait_for(lambda m: m.get_type() == RC, 0.01),
                            20.0)
        assert {os.getpgid(p.proc.pid) for p in procs.values()} == {group}

        def ctrl_c():                  # the terminal signals the group, launch each node
            os.killpg(group, signal.SIGINT)
            for p in procs.values():
                if p.alive():
                    p.proc.send_signal(signal.SIGINT)
        with listening(peer):
            twice(ctrl_c)
            assert_clean_exits(procs)
        assert released(peer)
