# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Frame-time helpers shared by the nodes and the lock-step simulator (no rclpy)."""


class RateGate:
    """
    Decide which frames to process so that, on average, ``rate_hz`` are processed.

    Driven by frame times (header stamps), so replay at any speed gives the same choice;
    a jump back in time restarts the schedule.
    """

    def __init__(self, rate_hz):
        self.period = 1.0 / rate_hz
        self._next = None
        self._last = None

    def set_rate(self, rate_hz):
        """Change the rate; the next frame is processed."""
        self.period = 1.0 / rate_hz
        self._next = None

    def due(self, t):
        """Return True when the frame at time t (s) should be processed."""
        if self._next is None or (self._last is not None and t < self._last) \
                or t - self._next > self.period:
            self._next = t
        self._last = t
        if t + 1e-6 >= self._next:
            self._next += self.period
            return True
        return False
