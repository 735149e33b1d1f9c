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
Faults flown in real time, one at a time, in the simulated office through the real nodes.

Each scenario flies the simulation (every node a process, the recorder among them) until
the ground station holds the rudder, makes one fault, ends it, and measures:

* the rudder released while the commands are missing: by the bridge within
  ``command_timeout`` + 50 ms of the last command (its own steady-clock figure,
  ``release_after_ms_last``), or by the vehicle's override timeout when the bridge itself
  or its link is gone;
* the controller back in control: from the end of the fault to the simulator's log saying
  the rudder is the ground station's again;
* the bag whole: the recorder closes it at the stop and ``rosbags`` reads every message;
* no node left running after the stop (SIGINT, each one's exit code 0).

The faults: SIGKILL of a node and its start 1 s later (``ground_station.launch.py``'s
``respawn_delay``, done here by the test as launch does it); the MAVLink link cut for 2 s
(a relay on 127.0.0.1 between the bridge and the vehicle that drops every packet); the
camera stalled for 2 s (the simulator stopped with SIGSTOP: no frame reaches the ground
station, the vehicle waits with it); one core starved by a CPU hog for 10 s. ``make test``
flies two of them, ``make faults`` all, each printing its row.
"""

import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time

from delfly_avoid import system
from delfly_avoid import topics as T
from delfly_avoid.base import params as P
from delfly_avoid.link.mavlink import loopback
from delfly_avoid.sim.system import RUDDER_FROM
from delfly_avoid.tools import demo
from diagnostic_msgs.msg import DiagnosticArray
from harness import diagnostic_values, NodeProcess
import pytest

pytestmark = pytest.mark.faults
LONG = int(os.environ.get('DELFLY_FAULTS_N', '200')) > 1000
TIMEOUT_MS = 1e3 * P.defaults('mavlink_bridge')['command_timeout']
OVERRIDE_S = P.defaults('delfly_sim')['override_timeout']
STOP_ORDER = ('texton_entropy', 'optic_flow', 'rudder_controller', 'mavlink_bridge',
              'delfly_sim', 'bag_recorder')


class Relay:
    """UDP between the bridge and the vehicle on 127.0.0.1; ``cut`` drops every packet."""

    def __init__(self, vehicle_port):
        self.vehicle = ('127.0.0.1', vehicle_port)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # the bridge's end
        self.front.bind(('127.0.0.1', 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)    # the vehicle's
        self.back.bind(('127.0.0.1', 0))
        for s in (self.front, self.back):
            s.settimeout(0.1)
        self.port = self.front.getsockname()[1]
        self.bridge, self.cut, self.running = None, threading.Event(), True
        self.threads = [threading.Thread(target=self._pump, args=(s,), daemon=True)
                        for s in (self.front, self.back)]
        for t in self.threads:
            t.start()

    def _pump(self, sock):
        while self.running:
            try:
                data, source = sock.recvfrom(65536)
            except (socket.timeout, OSError):
                continue
            if sock is self.front:
                self.bridge = source
            if self.cut.is_set():
                continue
            if sock is self.front:
                self.back.sendto(data, self.vehicle)
            elif self.bridge is not None:
                self.front.sendto(data, self.bridge)

    def close(self):
        self.running = False
        for t in self.threads:
            t.join(2.0)
        self.front.close()
        self.back.close()


class Flight:
    """The simulation's processes flying the office in real time, and what they say."""

    def __init__(self, tester, tmp_path, relay=False):
        port = demo.free_udp_port()
        self.relay = Relay(port) if relay else None
        opts = demo.parser().parse_args(['--room', 'office', '--seed', '3', '--output',
                                         str(tmp_path)])
        self.bag = tmp_path / 'bag'
        self.plan = dict(demo.plan(opts, str(tmp_path), port))
        if self.relay is not None:
            bridge = self.plan['mavlink_bridge']
            key = next(k for k, v in bridge.items() if v == loopback('udpout', port))
            bridge[key] = loopback('udpout', self.relay.port)
        self.diag = tester.collect(T.DIAGNOSTICS, DiagnosticArray)
        self.tester = tester
        self.nodes = {}
        for exe in ('bag_recorder', *[e for e in self.plan if e != 'bag_recorder']):
            self.start(exe)
            if exe == 'bag_recorder':
                assert tester.wait_for(lambda: 'recording ' in self.nodes[exe].output(), 60)

    def start(self, exe):
        """Start one node (again, as launch's respawn does)."""
        if exe in self.nodes:
            self.nodes[exe].__exit__()           # the dead one's log goes
        self.nodes[exe] = NodeProcess(exe, params=self.plan[exe])

    def changes(self):
        """Return how many times the simulator said who has the rudder, and the last."""
        found = re.findall(f'{RUDDER_FROM} (pilot|ground station)',
                           self.nodes['delfly_sim'].output())
        return len(found), (found[-1] if found else None)

    def wait_rudder(self, who, timeout=30.0, after=0):
        """Wait until the simulator says ``who`` has the rudder (after ``after`` changes)."""
        def said():
            n, last = self.changes()
            return n > after and last == who
        assert self.tester.wait_for(said, timeout), self.tail()
        return time.monotonic()

    def bridge(self, key):
        values = list(diagnostic_values(self.diag, 'mavlink_bridge'))
        return values[-1].get(key) if values else None

    def releases(self):
        return int(self.bridge('releases_on_timeout') or 0)

    def tail(self):
        return '\n'.join(f'--- {name} ---\n{n.output()[-1500:]}'
                         for name, n in self.nodes.items())

    def stop(self):
        """SIGINT every node, the recorder last; return the exit codes."""
        codes = {}
        for name in STOP_ORDER:
            n = self.nodes.get(name)
            if n is not None:
                codes[name] = n.stop(signal.SIGINT, timeout=30.0)
        if self.relay is not None:
            self.relay.close()
        return codes


def _bag_count(bag):
    from rosbags.rosbag2 import Reader
    with Reader(bag) as r:
        return sum(1 for _ in r.messages()), r.message_count


def _kill_and_respawn(flight, victim):
    """SIGKILL ``victim``; start it again 1 s after it died. Return what was measured."""
    releases = flight.releases()
    n, _ = flight.changes()
    killed = time.monotonic()
    flight.nodes[victim].kill()
    if victim == 'mavlink_bridge':       # no bridge: the vehicle's own override timeout
        pilot = flight.wait_rudder('pilot', 10.0, after=n)
        released = f'vehicle {pilot - killed:.2f} s'
        bound_ok = pilot - killed <= OVERRIDE_S + 0.5
    else:
        assert flight.tester.wait_for(lambda: flight.releases() > releases, 10), flight.tail()
        ms = float(flight.bridge('release_after_ms_last'))
        released, bound_ok = f'bridge {ms:.0f} ms', ms <= TIMEOUT_MS + 50.0
        flight.wait_rudder('pilot', 10.0, after=n)
    flight.tester.spin(system.RESPAWN_DELAY_S)       # launch's respawn_delay
    n, _ = flight.changes()
    ended = time.monotonic()
    flight.start(victim)
    back = flight.wait_rudder('ground station', 60.0, after=n) - ended
    return released, bound_ok, back


def _link_cut(flight, seconds=2.0):
    n, _ = flight.changes()
    cut = time.monotonic()
    flight.relay.cut.set()
    pilot = flight.wait_rudder('pilot', 10.0, after=n)
    flight.tester.spin(max(0.0, seconds - (time.monotonic() - cut)))
    n, _ = flight.changes()
    ended = time.monotonic()
    flight.relay.cut.clear()
    back = flight.wait_rudder('ground station', 30.0, after=n) - ended
    return f'vehicle {pilot - cut:.2f} s', pilot - cut <= OVERRIDE_S + 0.5, back


def _camera_stall(flight, seconds=2.0):
    releases = flight.releases()
    sim = flight.nodes['delfly_sim'].proc
    sim.send_signal(signal.SIGSTOP)
    try:
        assert flight.tester.wait_for(lambda: flight.releases() > releases, 10), flight.tail()
        flight.tester.spin(seconds)
        n, _ = flight.changes()
    finally:
        ended = time.monotonic()
        sim.send_signal(signal.SIGCONT)
    ms = float(flight.bridge('release_after_ms_last'))
    back = flight.wait_rudder('ground station', 30.0, after=n) - ended
    return f'bridge {ms:.0f} ms', ms <= TIMEOUT_MS + 50.0, back


HOG = 'import sys, time\nend = time.monotonic() + float(sys.argv[1])\n' \
    'while time.monotonic() < end:\n    pass\n'


def _cpu_hog(flight, seconds=10.0):
    releases = flight.releases()
    n, _ = flight.changes()
    hog = subprocess.Popen([sys.executable, '-c', HOG, str(seconds)])   # one core, busy
    try:
        flight.tester.spin(seconds)
    finally:
        hog.wait(30)
    lost = flight.releases() - releases
    changed = flight.changes()[0] - n
    return f'{lost} releases, {changed} changes', lost == 0 and changed == 0, 0.0


FAULTS = {
    'kill -9 optic_flow, respawn': lambda f: _kill_and_respawn(f, 'optic_flow'),
    'MAVLink link cut 2 s': _link_cut,
}
if LONG:
    FAULTS.update({
        'kill -9 texton_entropy, respawn': lambda f: _kill_and_respawn(f, 'texton_entropy'),
        'kill -9 rudder_controller, respawn':
            lambda f: _kill_and_respawn(f, 'rudder_controller'),
        'kill -9 mavlink_bridge, respawn': lambda f: _kill_and_respawn(f, 'mavlink_bridge'),
        'camera stalled 2 s': _camera_stall,
        'one core starved 10 s': _cpu_hog,
    })


@pytest.mark.parametrize('fault', list(FAULTS))
def test_a_fault_in_flight_releases_the_rudder_and_control_comes_back(
        tester, tmp_path, fault):
    flight = Flight(tester, tmp_path, relay='link' in fault)
    try:
        flight.wait_rudder('ground station', 90.0)
        flight.tester.spin(2.0)              # flying under the ground station a while
        released, bound_ok, back = FAULTS[fault](flight)
        flight.tester.spin(2.0)              # and on after it
    finally:
        codes = flight.stop()
    left = [name for name, n in flight.nodes.items() if n.alive()]
    messages, counted = _bag_count(flight.bag)
    print(f'\nfault | {fault} | released: {released} | back in control {back:.2f} s | '
          f'bag {messages} messages, whole | nodes left {len(left)}')
    assert bound_ok, (fault, released)
    assert back < 10.0, (fault, back)
    assert not left and all(code == 0 for code in codes.values()), (codes, flight.tail())
    assert messages == counted > 0
