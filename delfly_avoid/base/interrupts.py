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
The first signal stops what runs, every later one is ignored: the handler under every stop.

A terminal's Ctrl-C signals the whole process group, and ``ros2 launch`` or a tool
forwards SIGINT again, so a process gets two or more. :class:`FirstSignal` notes the
first in ``stopping`` and raises KeyboardInterrupt on it only when ``raising`` (a
worker's running flight, which has no rclpy); it ignores every later one, so none lands
in the middle of the cleanup the first one started. A node's shell raises nothing
(``delfly_avoid.nodes.common.Interrupts``). No rclpy.
"""

import signal
import sys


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
        quiet_signal_races(self.signals)
        for sig in self.signals:
            signal.signal(sig, signal.SIG_IGN)


class _QuietRaces:
    """sys.unraisablehook: drop the interpreter's report of a signal it was told to ignore."""

    def __init__(self, previous, signals):
        self.previous = previous
        self.texts = {f'Signal {int(s)} ignored due to race condition' for s in signals}

    def __call__(self, unraisable):
        e = unraisable.exc_value
        if isinstance(e, OSError) and str(e) in self.texts:
            return                           # ignored, as asked: nothing to report
        self.previous(unraisable)


def quiet_signal_races(signals):
    """
    Keep the interpreter quiet about a signal that came as its handler became SIG_IGN.

    A signal that trips the C handler just before :meth:`FirstSignal.ignore` sets SIG_IGN
    is handled by the interpreter with no Python handler left, which it reports through
    ``sys.unraisablehook`` as a traceback ending in "OSError: Signal 2 ignored due to race
    condition" (seen on a double Ctrl-C). The signal is ignored, as asked; only that
    report is dropped, every other one still goes to the hook there was.
    """
    hook = sys.unraisablehook
    if isinstance(hook, _QuietRaces):
        hook.texts |= {f'Signal {int(s)} ignored due to race condition' for s in signals}
        return hook
    sys.unraisablehook = _QuietRaces(hook, signals)
    return sys.unraisablehook
