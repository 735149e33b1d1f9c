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


def test_a_nodes_stop_signal_raises_nothing_and_only_a_late_one_counts_as_late():
    from delfly_avoid.nodes.common import Interrupts
    stop = Interrupts(echo_s=2.0)
    assert stop(signal.SIGINT, None) is None and stop.stopping     # no KeyboardInterrupt
    assert not stop.late(100.0)           # the first
    assert not stop.late(100.05)          # launch's copy of the same Ctrl-C
    assert not stop.late(102.0)           # still within echo_s
    assert stop.late(102.01)              # a stop that hangs: the user's second Ctrl-C


# a node whose shutdown waits in C (a read of stdin, where no Python handler can run) until
# the test writes a line; argv[1] is its echo_s
WAITING_NODE = textwrap.dedent("""
    import sys
    import rclpy.node
    from delfly_avoid.nodes import common

    common.Interrupts.ECHO_S = float(sys.argv[1])

    class Waits(rclpy.node.Node):
        def __init__(self):
            super().__init__('waits')
            self.timer = self.create_timer(0.01, self.tick)

        def tick(self):
            print('spinning', flush=True)
            self.timer.cancel()

        def on_shutdown(self):
            print('stopping', flush=True)
            sys.stdin.readline()

    sys.exit(common.run(Waits, args=['--ros-args', '--log-level', 'warn']))
""")


def _waiting_node(echo_s, executor):
    import os
    env = dict(os.environ, DELFLY_AVOID_EXECUTOR=executor)
    p = subprocess.Popen([sys.executable, '-c', WAITING_NODE, str(echo_s)],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env)
    assert p.stdout.readline().strip() == 'spinning'
    return p


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_the_copies_of_one_ctrl_c_let_the_node_stop_in_its_own_time(executor):
    p = _waiting_node(60.0, executor)
    try:
        p.send_signal(signal.SIGINT)
        p.send_signal(signal.SIGINT)        # its copy, as ros2 launch forwards it
        assert p.stdout.readline().strip() == 'stopping'   # spin returned by itself
        p.stdin.write('go on\n')
        p.stdin.flush()
        rc = p.wait(timeout=60)
    finally:
        p.kill()
        p.wait()
    err = p.stderr.read()
    assert rc == 0 and 'Traceback' not in err and 'ending now' not in err, err


@pytest.mark.parametrize('executor', ['single', 'events'])
def test_a_stop_that_hangs_ends_at_once_on_a_late_signal(executor):
    p = _waiting_node(0.0, executor)        # every signal after the first is late
    try:
        p.send_signal(signal.SIGINT)
        assert p.stdout.readline().strip() == 'stopping'
        p.send_signal(signal.SIGTERM)       # launch's escalation; the main thread is in C
        rc = p.wait(timeout=60)             # without it, the node waits for ever
    finally:
        p.kill()
        p.wait()
    err = p.stderr.read()
    assert rc == 128 + signal.SIGTERM, err
    assert 'ending now' in err and 'Traceback' not in err, err
