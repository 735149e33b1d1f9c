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
import signal

import rclpy
from rclpy.executors import ExternalShutdownException


class StartupError(Exception):
    """A node that cannot start as configured; its message is the one line the user sees."""


class Interrupts:
    """
    SIGINT and SIGTERM: the first one stops the node, every later one is ignored.

    A terminal's Ctrl-C signals the whole process group and ``ros2 launch`` forwards
    SIGINT again, so a node gets two; the second must not land inside ``destroy_node()``
    as a KeyboardInterrupt. Installed before ``rclpy.init``: rclpy's own handlers (which
    wake the executor and shut the context down) chain to this one, and it is what stays
    when rclpy uninstalls them at shutdown.
    """

    def __init__(self):
        self.stopping = False

    def install(self):
        """Make this the Python handler of SIGINT and SIGTERM."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self)

    def __call__(self, signum, frame):
        """Raise KeyboardInterrupt once; ignore the signal once shutdown has begun."""
        if self.stopping:
            return
        self.stopping = True
        raise KeyboardInterrupt

    def ignore(self):
        """
        From here on SIGINT and SIGTERM change nothing, to the end of the process.

        SIG_IGN, not a Python handler: the interpreter's finalization resets every signal
        with a Python handler to SIG_DFL (``_PySignal_Fini``) while DDS still tears down,
        and a second Ctrl-C then killed the node (exit code -2); an ignored one stays
        ignored.
        """
        self.stopping = True
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)


def run(node_factory, args=None):
    """
    Run one node: the Jazzy idiom (spin, ExternalShutdownException, try_shutdown).

    A node may define ``on_shutdown()``, called before the node is destroyed, also after
    SIGINT / SIGTERM (for example to hand the rudder back to the pilot). However many
    signals arrive during shutdown, the node exits 0 without a traceback. A
    :class:`StartupError` from the factory is logged as one line and gives exit code 1.

    Returns
    -------
    int
        The process exit code, for ``sys.exit(main())`` of the console script.

    """
    # SIGUSR1 dumps every thread's Python stack to stderr: a node that will not stop can
    # say where it hangs (the demo sends it before it kills a process)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    interrupts = Interrupts()
    interrupts.install()
    rclpy.init(args=args)
    node, rc = None, 0
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except StartupError as e:
        rclpy.logging.get_logger('delfly_avoid').error(str(e))
        rc = 1
    except RuntimeError:
        # SIGINT shuts the context down; a take that it interrupts can surface as a
        # RuntimeError from rclpy instead of ExternalShutdownException. That is the
        # shutdown, not a fault; while the context is still up, it is a real error.
        if rclpy.ok():
            raise
    finally:
        interrupts.ignore()                 # from here on a signal changes nothing
        if node is not None:
            hook = getattr(node, 'on_shutdown', None)
            if hook is not None:
                hook()
            node.destroy_node()
        rclpy.try_shutdown()
        interrupts.ignore()                 # rclpy may have put its old handler back
    return rc
