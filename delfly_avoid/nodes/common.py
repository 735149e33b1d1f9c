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
How every node runs: the Jazzy idiom of ros2/examples, and a shutdown hook.

The rest of the shared plumbing lives in focused modules: ``parameters`` (declaring and
binding parameters), ``diagnostics`` (counters, /diagnostics, throttled errors) and
``messages`` (QoS, stamps, cue messages, the camera input).
"""

import faulthandler
import gc
import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from ..base.interrupts import FirstSignal


class StartupError(Exception):
    """A node that cannot start as configured; its message is the one line the user sees."""


class Interrupts(FirstSignal):
    """
    SIGINT and SIGTERM: the first asks the node to stop, a late one ends the process at once.

    Nothing is raised from the handler, so no signal lands as an exception in whatever
    line runs. The first signal sets ``stopping``; rclpy's own handler, which chains to
    this one (installed before ``rclpy.init``), shuts the context down and wakes the
    executor, and :func:`spin` returns between two callbacks, on either executor.

    A terminal's Ctrl-C signals the whole process group and ``ros2 launch`` forwards
    SIGINT again, so the copies of one Ctrl-C that come within ``echo_s`` of the first
    are the same request. A signal after that (the user's second Ctrl-C, or launch's
    SIGTERM once its ``sigterm_timeout`` has run out) means the stop hangs: the process
    says so in one line and ends at once with 128 + the signal's number. A thread watches
    the interpreter's wakeup fd for this, so a main thread stuck inside C code (where no
    Python handler runs) ends as well.

    Parameters
    ----------
    echo_s : float
        How long after the first signal another is taken for its copy (s, monotonic).

    """

    ECHO_S = 2.0

    def __init__(self, echo_s=None):
        super().__init__((signal.SIGINT, signal.SIGTERM), raising=False)
        self.echo_s = float(self.ECHO_S if echo_s is None else echo_s)
        self.first_at = None                # monotonic s of the first signal

    def __call__(self, signum, frame):
        """Note the stop (the main thread's Python handler; the timing is :meth:`late`'s)."""
        # a garbage collection that runs while rclpy tears its entities down can hang in a
        # finalizer (seen once: mavlink_bridge on the EventsExecutor, stuck in
        # "Garbage-collecting" inside an event handler's __exit__ after a double Ctrl-C);
        # the process ends in a moment and needs no cycle collector any more
        gc.disable()
        self.stopping = True

    def late(self, now):
        """
        Take one signal at ``now``: return whether it came later than the first's copies.

        Parameters
        ----------
        now : float
            When it came (s, monotonic).

        Returns
        -------
        bool
            True for a signal more than ``echo_s`` after the first.

        """
        if self.first_at is None:
            self.first_at = now
            return False
        return now - self.first_at > self.echo_s

    def install(self):
        """Make this the handler of SIGINT and SIGTERM, and start the wakeup fd's watch."""
        super().install()
        read, write = os.pipe()
        os.set_blocking(write, False)
        signal.set_wakeup_fd(write, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, args=(read,), name='delfly_avoid signals',
                         daemon=True).start()

    def _watch(self, fd):
        """Read the signals' numbers off the wakeup fd; end the process on a late one."""
        while True:
            data = os.read(fd, 64)
            if not data:
                return                            # the write end is gone: nothing to watch
            for signum in data:
                if signum not in self.signals:
                    continue                      # another Python handler's signal
                now = time.monotonic()
                if self.late(now):
                    os.write(2, f'[delfly_avoid] signal {signum} came '
                                f'{now - self.first_at:.1f} s after the first, while '
                                f'the node was stopping: ending now\n'.encode())
                    os._exit(128 + signum)

    def ignore(self):
        """Ignore its signals from here on, and run no automatic GC (the end of ``run``)."""
        gc.disable()
        super().ignore()


EXECUTORS = ('single', 'events')
EXECUTOR_ENV = 'DELFLY_AVOID_EXECUTOR'
# rclpy's EventsExecutor came to Jazzy with rclpy 7.1.4 (ros2/rclpy#1435); on an older
# Jazzy install the default is the SingleThreadedExecutor
EVENTS_SINCE = 'rclpy 7.1.4'


def events_available():
    """Return True when this rclpy has ``rclpy.experimental.EventsExecutor``."""
    try:
        from rclpy.experimental import EventsExecutor  # noqa: F401
    except ImportError:
        return False
    return True


def default_executor():
    """Return the executor a node runs on unless told: ``events`` where rclpy has it."""
    return 'events' if events_available() else 'single'


def program_args(argv=None):
    """Return the program's own arguments: those before ``--ros-args`` (default sys.argv)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    return argv[:argv.index('--ros-args')] if '--ros-args' in argv else argv


def executor_name(argv=None):
    """
    Return the executor a node runs on: ``events`` (the default) or ``single``.

    ``--executor NAME`` on the command line (before ``--ros-args``) wins over the
    environment variable ``DELFLY_AVOID_EXECUTOR``, which reaches every node of a
    ``ros2 launch`` at once; without either, :func:`default_executor`.
    """
    argv = program_args(argv)
    name = os.environ.get(EXECUTOR_ENV, '') or None
    for k, word in enumerate(argv):
        if word == '--executor' and k + 1 < len(argv):
            name = argv[k + 1]
        elif word.startswith('--executor='):
            name = word.split('=', 1)[1]
    if name is None:
        return default_executor()
    if name not in EXECUTORS:
        raise StartupError(f'executor {name!r} is not one of {list(EXECUTORS)} '
                           f'(--executor or ${EXECUTOR_ENV})')
    return name


def make_executor(name):
    """Return a new executor of that name for the default context."""
    if name == 'events':
        if not events_available():
            raise StartupError(f'executor events needs rclpy.experimental.EventsExecutor '
                               f'({EVENTS_SINCE} or newer), which this rclpy does not have: '
                               f'use --executor single (or {EXECUTOR_ENV}=single)')
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


OPENCV_THREADS_ENV = 'OPENCV_FOR_THREADS_NUM'


def one_opencv_thread():
    """
    Run OpenCV on the calling thread only, unless ``OPENCV_FOR_THREADS_NUM`` says otherwise.

    OpenCV's worker threads keep spinning for a while after every parallel call; at 30
    frames a second that idle spinning cost optic_flow 4-10 % of a core on top of its
    13-16 %, for a fraction of a millisecond of latency (docs/performance.md, "Speed and
    CPU"). Every OpenCV call the nodes make gives the same result on any number of
    threads. A process that has not imported OpenCV is left alone (it would not use it);
    ``OPENCV_FOR_THREADS_NUM`` set in the environment is OpenCV's own setting and is kept.
    """
    cv2 = sys.modules.get('cv2')
    if cv2 is not None and not os.environ.get(OPENCV_THREADS_ENV):
        cv2.setNumThreads(1)


def spin(executor, interrupts):
    """
    Spin, one wait at a time, until the context shuts down or a stop signal has come.

    The node stops between two callbacks, never inside one. One wait at a time on both
    executors: rclpy 7.1.6's ``EventsExecutor.spin()`` never blocks (an empty node takes
    100 % of a core, against 1.5 % this way), and ``SingleThreadedExecutor.spin()`` is
    this loop. rclpy's signal handler wakes the wait (it registers the executor's wake on
    the context's shutdown); the timeout bounds it where nothing does.
    """
    while rclpy.ok() and not interrupts.stopping:
        executor.spin_once(timeout_sec=1.0)


def help_text(name, doc=''):
    """
    Return a node's ``--help``: what it does, its topics with each field's meaning, its parameters.

    The topics come from :data:`delfly_avoid.topics.NODE_TOPICS` (the cue topics' fields
    from ``topics.FIELDS``), the parameters from :data:`delfly_avoid.base.params.NODES`: the
    same tables docs/nodes.md shows.
    """
    from ..base import params as P
    from .. import topics as T
    lines = [f'usage: ros2 run delfly_avoid {name} [--executor single|events] '
             '[--ros-args -p NAME:=VALUE ...]', '', (doc or '').strip(), '', 'topics:']
    for direction, topic, kind, text in T.NODE_TOPICS.get(name, ()):
        lines.append(f'  {direction:<4} {topic} ({kind})')
        lines.append(f'         {text}')
        if direction == 'sub':        # a published cue's row says its fields already
            lines += [f'         {field} = {meaning}' for field, meaning in
                      T.FIELDS.get(topic, ())]
    if name in P.NODES:
        lines += ['', 'parameters (ros2 param set; config/delfly_avoid.yaml):']
        for s in P.NODES[name]:
            lines.append(f'  {s.name} = {s.default!r}' + (f' [{s.unit}]' if s.unit else ''))
            lines.append(f'         {s.description}')
    return '\n'.join(lines)


def _asks_for_help(args):
    argv = program_args(args)
    return '--help' in argv or '-h' in argv


def run(node_factory, args=None):
    """
    Run one node: the Jazzy idiom (spin, ExternalShutdownException, try_shutdown).

    A node may define ``on_shutdown()``, called before the node is destroyed, also after
    SIGINT / SIGTERM (for example to hand the rudder back to the pilot). However many
    signals arrive during shutdown, the node exits 0 without a traceback. A
    :class:`StartupError` from the factory is logged as one line and gives exit code 1.
    OpenCV runs on one thread (:func:`one_opencv_thread`). ``--help`` (before
    ``--ros-args``) prints :func:`help_text` and starts nothing.

    Returns
    -------
    int
        The process exit code, for ``sys.exit(main())`` of the console script.

    """
    if _asks_for_help(args):
        module = sys.modules.get(node_factory.__module__)
        print(help_text(node_factory.__module__.rsplit('.', 1)[-1],
                        getattr(module, '__doc__', '')))
        return 0
    # SIGUSR1 dumps every thread's Python stack to stderr: a node that will not stop can
    # say where it hangs (the demo sends it before it kills a process)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    interrupts = Interrupts()
    interrupts.install()
    rclpy.init(args=args)
    node, rc = None, 0
    try:
        executor = make_executor(executor_name(args))
        one_opencv_thread()
        node = node_factory()
        executor.add_node(node)
        spin(executor, interrupts)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as e:
        rclpy.logging.get_logger('delfly_avoid').error(str(e))
        rc = 1
    except RuntimeError:
        # SIGINT shuts the context down; a take or a publish in flight as it goes down can
        # surface as a RuntimeError from rclpy instead of ExternalShutdownException. That
        # is the shutdown, not a fault; with no signal and the context still up, it is a
        # real error.
        if rclpy.ok() and not interrupts.stopping:
            raise
    finally:
        if node is not None:
            hook = getattr(node, 'on_shutdown', None)
            if hook is not None:
                hook()
            node.destroy_node()
        rclpy.try_shutdown()
        interrupts.ignore()                 # from here on (finalization) no signal counts
    return rc
