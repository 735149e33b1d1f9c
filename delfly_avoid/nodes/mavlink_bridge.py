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
Node mavlink_bridge: rudder/command -> MAVLink 2 to the ground-station radio.

Safety never waits on anything else: the staleness deadline and the release run on a
thread of their own (``timing.Deadline``, a condition variable that sleeps until
``command_timeout`` after the last command), so no callback of the node's executor (a
parameter change reading a key file, a new link, a burst of service calls) can hold the
rudder past its timeout. A stream link (TCP, serial) is opened off both, with a bounded
connect timeout. One lock guards the link and the command state, held only for single,
non-blocking writes and reads. (A MultiThreadedExecutor with a callback group for safety
did the same, but cost half a core of CPU doing nothing.) While commands come faster than
send_rate_hz, the repeat and the link-read timers never fire: each is restarted by the
command path, which reads the link itself (an rclpy wake-up costs about 0.5 ms of CPU).
"""

from collections import deque
import math
import sys
import threading
import time

from geometry_msgs.msg import Vector3Stamped
import numpy as np
from rclpy.clock import Clock
from rclpy.node import Node

from .common import run
from .diagnostics import Diagnostics, Stats, STEADY, throttled_error
from .messages import stamp_seconds
from .parameters import Parameters
from .. import topics as T
from ..base.timing import Deadline
from ..link.mavlink import LinkConfig, load_signing_key, MavLink

POLL_PERIOD = 0.1       # s (steady clock): the longest time between two reads of the link


class MavlinkBridgeNode(Node):
    """Forward fresh rudder commands at once, repeat them, release the rudder when stale."""

    def __init__(self):
        super().__init__('mavlink_bridge')
        self.stats = Stats()
        self.command = None
        self.command_time = None        # steady clock, never sim time
        self.overriding = False
        self.releases_pending = 0
        self.latencies = deque(maxlen=10000)   # ms from the image's stamp to its packet
        self.release_delays = deque(maxlen=1000)   # ms from the last command to the release
        self._stamp = None                     # stamp (s) of the command not yet sent
        self._measured = None                  # the newest image stamp measured
        self._io = threading.RLock()           # the link and the command state
        self.params = Parameters(self, 'mavlink_bridge', self._prepare, self._apply)
        self.link = None
        self._open_link(self.params.prepared)
        # a deadline, not a poll, on its own thread: every command moves it to
        # command_timeout after that command (steady clock); it sleeps while none is fresh
        self.watchdog = Deadline(self._watchdog, name='rudder-release')
        self.watchdog.start()
        self.sub = self.create_subscription(Vector3Stamped, T.RUDDER, self._on_command, 10)
        steady = Clock(clock_type=STEADY)
        self.send_timer = self.create_timer(1.0 / self.params['send_rate_hz'], self._send_tick,
                                            clock=steady)
        self.hb_timer = self.create_timer(1.0 / self.params['heartbeat_rate_hz'],
                                          self._heartbeat, clock=steady)
        self._polled = -math.inf                # steady clock of the last link read
        self.poll_timer = self.create_timer(POLL_PERIOD, self._poll, clock=steady)
        self.diagnostics = Diagnostics(self, self._status)
        self._heartbeat()

    @staticmethod
    def _prepare(v):
        """Read the signing key and build the LinkConfig of a proposed set (ValueError)."""
        key = load_signing_key(v['signing_key_file']) if v['signing_key_file'] else None
        return LinkConfig.from_params(v, signing_key=key)

    def _open_link(self, cfg):
        """Open a link with ``cfg`` in place of the old one (released first if ours)."""
        with self._io:
            old = self.link
            if old is not None:
                if self.overriding:
                    old.send_release()
                old.close()
            self.link = MavLink(cfg)
            self.overriding = False
            self.link.ensure_open()             # a stream link: opened off this thread
        self.get_logger().info(f'MAVLink {cfg.connection} ({cfg.output}, signing '
                               f'{"on" if cfg.signing_key else "off"}), link {self.link.state}')

    def _apply(self, cfg, changed):
        # a new link only when it changes: send_rate_hz or command_timeout keep the radio
        if cfg != self.link.config:
            self._open_link(cfg)
        v = self.params.values
        if 'send_rate_hz' in changed:
            self.send_timer.timer_period_ns = int(1e9 / v['send_rate_hz'])
            self.send_timer.reset()
        if 'heartbeat_rate_hz' in changed:
            self.hb_timer.timer_period_ns = int(1e9 / v['heartbeat_rate_hz'])
            self.hb_timer.reset()
        with self._io:                          # command_time is the deadline thread's too
            if 'command_timeout' in changed and self.command_time is not None:
                self.watchdog.arm(self.command_time + v['command_timeout'])

    def _fresh(self):
        return (self.command_time is not None and
                time.monotonic() - self.command_time <= self.params['command_timeout'])

    def _on_command(self, msg):
        value = msg.vector.x
        if not math.isfinite(value):
            self.stats.count('commands_invalid')
            throttled_error(self, f'ignoring a non-finite rudder command {value}')
            return
        stamp = stamp_seconds(msg.header.stamp)
        with self._io:
            self.stats.count('commands_received')
            self.command = max(-1.0, min(1.0, float(value)))
            self.command_time = time.monotonic()
            # an image's latency is its first command's: a keep-alive repeat of the same
            # decision (same stamp) is not a new answer
            new = stamp != 0.0 and (self._measured is None or stamp > self._measured)
            self._stamp = stamp if new else None
            self.watchdog.arm(self.command_time + self.params['command_timeout'])
            self._send_command()                # at once, not on the next tick
            # the repeat is due 1 / send_rate_hz after the last packet, and the link is
            # read here at most every POLL_PERIOD: faster commands leave both timers idle
            self.send_timer.reset()
            if self.command_time - self._polled >= POLL_PERIOD:
                self._poll_link()

    def _send_command(self):
        if self.link.send_command(self.command):
            self.overriding = True
            self.releases_pending = 0
            self.stats.count('commands_sent')
            if self._stamp is not None:         # the first packet of a command: its age
                now = self.get_clock().now().nanoseconds * 1e-9
                self.latencies.append(1e3 * (now - self._stamp))
                self._measured, self._stamp = self._stamp, None

    def _send_tick(self):
        with self._io:
            if self._fresh():
                self._send_command()
            elif self.releases_pending:           # repeat the release on a lossy radio
                self._release()

    def _watchdog(self):
        # on the deadline thread; a command that came meanwhile has moved the deadline on
        with self._io:
            if self.command_time is not None and time.monotonic() - self.command_time < \
                    self.params['command_timeout'] - 0.001:
                return
            last, self.command_time = self.command_time, None   # spent: never repeated
            if not self.overriding:
                return
            self.overriding = False
            self.releases_pending = 3
            self._release()
            if last is not None:                # from the last command to the release
                self.release_delays.append(1e3 * (time.monotonic() - last))
        self.get_logger().warning('rudder/command stale: rudder released to the pilot')

    def _release(self):
        if self.link.send_release():
            self.releases_pending -= 1
            self.stats.count('releases_sent')

    def _heartbeat(self):
        with self._io:
            self.link.send_heartbeat()

    def _poll(self):
        with self._io:
            self._poll_link()

    def _poll_link(self):
        """Read the link (with self._io held); the poll timer restarts from now."""
        self._polled = time.monotonic()
        self.poll_timer.reset()
        was = self.link.state
        self.link.poll()
        if self.link.state != was and self.link.state == 'down':
            throttled_error(self, f'MAVLink link down ({self.link.last_error}); '
                            'retrying with backoff')

    def on_shutdown(self):
        """Hand the rudder back to the pilot before exiting (also on SIGINT)."""
        self.watchdog.stop()
        if self.link is not None:
            with self._io:
                self.link.wait_connected(0.5)     # a stream link being opened: briefly
                for _ in range(3):
                    self.link.send_release()
                self.link.close()

    def _status(self):
        link = self.link
        if link.state == 'connecting':
            level, text = Diagnostics.WARN, f'connecting to {link.config.connection}'
        elif link.conn is None:
            level, text = Diagnostics.ERROR, f'link down: {link.last_error}'
        elif not link.vehicle_alive():
            level, text = Diagnostics.WARN, 'no vehicle heartbeat'
        else:
            level, text = Diagnostics.OK, 'overriding rudder' if self.overriding \
                else 'rudder with the pilot'
        c = self.stats.counts
        lat = np.array(self.latencies) if self.latencies else np.array([math.nan])
        return level, text, {
            'connection': link.config.connection, 'link_state': link.state,
            'link': link.summary(),
            'vehicle_heartbeat_seen': link.vehicle_alive(), 'packets_sent': link.packets_sent,
            'send_errors': link.send_errors, 'link_opens': link.opens,
            'bad_frames_received': link.bad_frames, 'last_error': link.last_error,
            'overriding': self.overriding, 'output': link.config.output,
            'signing': link.config.signing_key is not None,
            'last_command': self.command if self.command is not None else math.nan,
            'commands_received': c.get('commands_received', 0),
            'releases_sent': c.get('releases_sent', 0),
            # since start: from the capture stamp of the image a command answers to the
            # moment its first packet was written to the link (node clock)
            'image_to_packet_ms_median': float(np.median(lat)),
            'image_to_packet_ms_p99': float(np.percentile(lat, 99)),
            'image_to_packet_samples': len(self.latencies),
            # steady clock, from the last command to the release packet written
            'release_after_ms_last': self.release_delays[-1] if self.release_delays
            else math.nan,
            'release_after_ms_max': max(self.release_delays) if self.release_delays
            else math.nan,
            'releases_on_timeout': len(self.release_delays),
        }


def main(args=None):
    """Run the mavlink_bridge node."""
    return run(MavlinkBridgeNode, args)


if __name__ == '__main__':
    sys.exit(main())
