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
The first signal stops what runs, every later one is ignored: one handler for nodes and workers.

A terminal's Ctrl-C signals the whole process group, and ``ros2 launch`` or a tool
forwards SIGINT again, so a process gets two or more. :class:`FirstSignal` raises
KeyboardInterrupt on the first (when ``raising``: a node's spin, a worker's running
flight) and ignores every later one, so none lands in the middle of the cleanup the
first one started. No rclpy.
"""

import signal


class FirstSignal:
    """
    A Python signal handler: the first signal raises KeyboardInterrupt, later ones nothing.

    Parameters
    ----------
    signals : tuple of int
        The signals it handles (``install``) and ignores for good (``ignore``).
    raising : bool
        Whether the first signal raises KeyboardInterrupt (else it is only noted in
        ``stopping``).

    """

    def __init__(self, signals=(signal.SIGINT,), raising=True):
        self.signals = tuple(signals)
        self.raising = raising
        self.stopping = False            # a signal has come (or shutdown has begun)

    def install(self):
        """Make this the Python handler of its signals."""
        for sig in self.signals:
            signal.signal(sig, self)

    def __call__(self, signum, frame):
        """Raise KeyboardInterrupt once (when raising); ignore every signal after the first."""
        if self.stopping:
            return
        self.stopping = True
        if self.raising:
            raise KeyboardInterrupt

    def ignore(self):
        """
        From here on its signals change nothing, to the end of the process.

        SIG_IGN, not a Python handler: the interpreter's finalization resets every signal
        with a Python handler to SIG_DFL (``_PySignal_Fini``), and a later signal would
        then kill the process; an ignored one stays ignored.
        """
        self.stopping = True
        for sig in self.signals:
            signal.signal(sig, signal.SIG_IGN)
