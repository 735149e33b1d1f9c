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

"""Time helpers (no rclpy): the frame-rate gate of nodes and simulator, a deadline thread."""

import threading
import time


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
        """
        Return True when the frame at time t (s) should be processed.

        Parameters
        ----------
        t : float
            The frame's time (s); a time before the last one seen, or one more than a
            period past the next due time, restarts the gate at it.

        Returns
        -------
        bool

        """
        if self._next is None or (self._last is not None and t < self._last) \
                or t - self._next > self.period:
            self._next = t
        self._last = t
        if t + 1e-6 >= self._next:
            self._next += self.period
            return True
        return False


class Deadline(threading.Thread):
    """
    Call ``expire()`` on this thread once the armed deadline (time.monotonic()) passes.

    :meth:`arm` sets or moves the deadline, :meth:`disarm` clears it; while none is set,
    the thread sleeps on its condition variable and costs nothing.
    """

    def __init__(self, expire, name='deadline'):
        super().__init__(name=name, daemon=True)
        self._expire = expire
        self._cv = threading.Condition()
        self._at = None
        self._stopped = False

    def arm(self, at):
        """Expire at ``at`` (monotonic seconds)."""
        with self._cv:
            # a later deadline needs no wake-up: the thread wakes at the earlier one, finds
            # the new one and sleeps on (so a 30 Hz command stream wakes it twice a second)
            earlier = self._at is None or at < self._at
            self._at = at
            if earlier:
                self._cv.notify()

    def disarm(self):
        """Expire never (until armed again)."""
        with self._cv:
            self._at = None
            self._cv.notify()

    def stop(self):
        """End the thread."""
        with self._cv:
            self._stopped = True
            self._cv.notify()

    def run(self):
        """Sleep until the deadline, then expire; again for every new deadline."""
        with self._cv:
            while not self._stopped:
                if self._at is None:
                    self._cv.wait()
                    continue
                left = self._at - time.monotonic()
                if left > 0:
                    self._cv.wait(left)
                    continue
                self._at = None
                self._cv.release()
                try:
                    self._expire()
                finally:
                    self._cv.acquire()
