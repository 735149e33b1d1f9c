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

"""Diagnostics: counters and timings, a 1 Hz /diagnostics report, throttled errors."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType

from .. import topics as T

STEADY = ClockType.STEADY_TIME
OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN,
                          DiagnosticStatus.ERROR, DiagnosticStatus.STALE)


class Stats:
    """Counters and timings a node reports on /diagnostics."""

    def __init__(self, clock=time.monotonic):
        self.counts = {}
        self._times = []
        self._window = []
        self._clock = clock

    def count(self, key, n=1):
        """Increase a counter."""
        self.counts[key] = self.counts.get(key, 0) + n

    def processed(self, seconds):
        """Record one processed item and its processing time."""
        self._times.append(seconds)
        self._window.append(self._clock())
        self.count('processed')

    def take_window(self):
        """Return (rate over the last second, mean ms, max ms) and reset the window."""
        now = self._clock()
        recent = [t for t in self._window if now - t <= 1.0]
        times = self._times
        self._window, self._times = recent, []
        if not times:
            return len(recent), float('nan'), float('nan')
        return len(recent), 1e3 * sum(times) / len(times), 1e3 * max(times)


class Diagnostics:
    """
    Publish a DiagnosticArray on /diagnostics at 1 Hz (steady clock).

    ``status()`` returns (level, message, {key: value}).
    """

    OK, WARN, ERROR, STALE = OK, WARN, ERROR, STALE

    def __init__(self, node, status, period=1.0):
        self._node = node
        self._status = status
        self._pub = node.create_publisher(DiagnosticArray, T.DIAGNOSTICS, 10)
        self._timer = node.create_timer(period, self.publish, clock=Clock(clock_type=STEADY))

    def publish(self):
        """Publish the current status once."""
        level, message, values = self._status()
        st = DiagnosticStatus(level=level, name=f'{self._node.get_fully_qualified_name()}',
                              message=message, hardware_id='delfly')
        st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def _fmt(v):
    if isinstance(v, float):
        return 'nan' if math.isnan(v) else f'{v:.4g}'
    return str(v)


def throttled_error(node, text, period=5.0):
    """Log an error at most once per ``period`` seconds (steady clock)."""
    node.get_logger().error(text, throttle_duration_sec=period)
