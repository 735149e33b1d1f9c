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
Latency probe: cue messages in, MAVLink packets out, timed on one monotonic clock.

Run by ``python -m delfly_avoid.tools.bench.latency``, which starts rudder_controller and
mavlink_bridge next to it. The probe publishes safe cues, then an obstacle (tau_OF 0.8 s)
and times until the vehicle end (a pymavlink udpin socket on 127.0.0.1 in this process)
receives the turn's RC_CHANNELS_OVERRIDE; then the same for rudder/command -> packet.
"""

import argparse
import json
import sys
import time

from geometry_msgs.msg import Vector3Stamped
import rclpy
from rclpy.node import Node
from std_msgs.msg import Header

from ... import topics as T
from ...link.mavlink import loopback, mavutil_v2
from ...nodes.messages import cue_message

SAFE = {'tau': 6.0, 'tau_sigma': 0.5, 'yaw_rate': 0.0, 'entropy': 4.0}


class LatencyProbe(Node):
    """Publish cues / commands and time the MAVLink packets that follow."""

    def __init__(self, port):
        super().__init__('latency_probe')
        self.flow_pub = self.create_publisher(Vector3Stamped, T.FLOW, 10)
        self.appearance_pub = self.create_publisher(Vector3Stamped, T.APPEARANCE, 10)
        self.cmd_pub = self.create_publisher(Vector3Stamped, T.RUDDER, 10)
        self.commands = []                  # monotonic receive times of rudder/command
        self.cmd_sub = self.create_subscription(
            Vector3Stamped, T.RUDDER, lambda _m: self.commands.append(time.monotonic()), 10)
        self.heartbeats = []                # monotonic receive times of the GCS HEARTBEAT
        self.peer = mavutil_v2().mavlink_connection(loopback('udpin', port),
                                                    source_system=1)

    def _recv(self, blocking=False, timeout=None):
        m = self.peer.recv_match(blocking=blocking, timeout=timeout)
        if m is not None and m.get_type() == 'HEARTBEAT':
            self.heartbeats.append(time.monotonic())
        return m

    def spin_for(self, seconds):
        """Spin briefly and drain the peer."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.002)
            while self._recv() is not None:
                pass

    def publish_cues(self, **values):
        """Publish the cues of one image (stamped now); return the time of the flow's."""
        v = dict(SAFE, **values)
        header = Header(stamp=self.get_clock().now().to_msg())
        self.appearance_pub.publish(cue_message(header, v['entropy'], 100, 0.0))
        self.flow_pub.publish(cue_message(header, v['tau'], v['tau_sigma'], v['yaw_rate']))
        return time.monotonic()

    def publish_command(self, value):
        """Publish one rudder command, stamped now."""
        header = Header(stamp=self.get_clock().now().to_msg())
        self.cmd_pub.publish(cue_message(header, value, 0.0, 0.0))

    def wait_packet(self, pwm, timeout=1.0):
        """Return the receive time of the first override with chan4 == pwm, or None."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self._recv(blocking=True, timeout=0.01)
            if m is not None and m.get_type() == 'RC_CHANNELS_OVERRIDE' and m.chan4_raw == pwm:
                return time.monotonic()
        return None


def main(args=None):
    """Measure and print JSON lines with the latencies (ms)."""
    argv = rclpy.utilities.remove_ros_args(args if args is not None else sys.argv)[1:]
    ap = argparse.ArgumentParser()
    ap.add_argument('--port', type=int, required=True)
    ap.add_argument('--cycles', type=int, default=60)
    opts = ap.parse_args(argv)
    rclpy.init(args=args)
    probe = LatencyProbe(opts.port)
    try:
        end = time.monotonic() + 10
        while probe.count_subscribers(T.FLOW) == 0 or \
                probe.count_subscribers(T.RUDDER) < 1:
            probe.spin_for(0.05)
            if time.monotonic() > end:
                raise RuntimeError('controller and bridge not found')
        results = {'cue_to_packet': [], 'command_to_packet': []}
        for _ in range(opts.cycles):
            for _k in range(6):                           # straight flight
                probe.publish_cues()
                probe.spin_for(1 / 30)
            t0 = probe.publish_cues(tau=0.8)              # obstacle: the turn starts
            t1 = probe.wait_packet(1100)
            if t1 is not None:
                results['cue_to_packet'].append(1e3 * (t1 - t0))
            probe.spin_for(0.12)                          # the short test turn ends
        for k in range(opts.cycles):
            value = 0.2 if k % 2 else -0.2
            probe.spin_for(0.03)
            t0 = time.monotonic()
            probe.publish_command(value)
            t1 = probe.wait_packet(1600 if k % 2 else 1400)
            if t1 is not None:
                results['command_to_packet'].append(1e3 * (t1 - t0))
        # rudder/command rate while the cues are fresh (30 Hz cues for 2 s)
        start = time.monotonic()
        while time.monotonic() - start < 2.0:
            probe.publish_cues()
            probe.spin_for(1 / 30)
        n = sum(1 for t in probe.commands if start + 0.5 <= t <= start + 2.0)
        results['command_rate_hz'] = n / 1.5
        # release: the last command, then the bridge's release (chan4 = 0) after the timeout
        probe.spin_for(1.5)                               # the controller goes quiet
        results['release_ms'] = []
        for _ in range(max(3, opts.cycles // 10)):
            for _k in range(10):
                probe.publish_command(0.3)
                last = time.monotonic()
                probe.spin_for(1 / 30)
            t1 = probe.wait_packet(0, timeout=3.0)
            if t1 is not None:
                results['release_ms'].append(1e3 * (t1 - last))
            probe.spin_for(0.3)
        hb = probe.heartbeats
        results['heartbeat_gap_ms'] = [1e3 * (b - a) for a, b in zip(hb, hb[1:])]
        print(json.dumps(results), flush=True)
    finally:
        probe.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
