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
The first signal stops, later ones are ignored, and ignoring them stays quiet.

The interpreter reports a signal that came just as its handler became SIG_IGN through
``sys.unraisablehook`` ("OSError: Signal 2 ignored due to race condition", seen in the
double Ctrl-C test); after ``FirstSignal.ignore`` that report, and only that one, is
dropped. The reports are made here the way the interpreter makes them: an exception in
``__del__`` goes through the same hook.
"""

import signal
import subprocess
import sys
import textwrap

from delfly_avoid.base.interrupts import FirstSignal
import pytest

SCRIPT = textwrap.dedent("""
    import signal
    from delfly_avoid.base.interrupts import FirstSignal

    class Report:
        def __init__(self, text):
            self.text = text

        def __del__(self):
            raise OSError(self.text)

    handler = FirstSignal((signal.SIGINT, signal.SIGTERM))
    handler.install()
    handler.ignore()
    handler.ignore()                      # twice, as nodes/common.run does
    Report('Signal 2 ignored due to race condition')
    Report('Signal 15 ignored due to race condition')
    Report('Signal 10 ignored due to race condition')    # not one of its signals
    Report('a real fault')
    assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    print('done')
""")


def test_after_ignore_only_the_race_report_of_its_own_signals_is_dropped():
    p = subprocess.run([sys.executable, '-c', SCRIPT], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == 'done', p.stderr
    assert 'Signal 2 ignored' not in p.stderr and 'Signal 15 ignored' not in p.stderr
    assert 'OSError: Signal 10 ignored due to race condition' in p.stderr
    assert 'OSError: a real fault' in p.stderr


def test_the_first_signal_raises_and_every_later_one_is_ignored():
    handler = FirstSignal((signal.SIGINT,))
    with pytest.raises(KeyboardInterrupt):
        handler(signal.SIGINT, None)
    assert handler(signal.SIGINT, None) is None and handler.stopping


CUT_OFF = textwrap.dedent("""
    import signal
    import sys
    from rclpy.task import Task
    from delfly_avoid.base.interrupts import FirstSignal

    def half_made_task():
        # what a KeyboardInterrupt inside Task.__init__ leaves: a Task whose
        # Future.__init__ never ran, collected at once
        Task.__new__(Task)

    handler = FirstSignal((signal.SIGINT,))
    handler.install()
    half_made_task()                      # before any signal: reported as ever
    print('before', file=sys.stderr, flush=True)
    try:
        handler(signal.SIGINT, None)
    except KeyboardInterrupt:
        pass
    half_made_task()                      # after the stop signal: dropped
    class Other:
        def __del__(self):
            raise AttributeError('a real fault')
    Other()
    print('done')
""")


def test_after_the_first_signal_a_cut_off_rclpy_future_is_not_reported():
    p = subprocess.run([sys.executable, '-c', CUT_OFF], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == 'done', p.stderr
    before, after = p.stderr.split('before\n')
    assert "AttributeError: 'Task' object has no attribute '_exception'" in before
    assert '_exception' not in after
    assert 'AttributeError: a real fault' in after
