# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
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


def run(node_factory, args=None):
    """
    Run one node: the Jazzy idiom (spin, ExternalShutdownException, try_shutdown).

    A node may define ``on_shutdown()``, called before the node is destroyed, also after
    SIGINT / SIGTERM (for example to hand the rudder back to the pilot).
    """
    # SIGUSR1 dumps every thread's Python stack to stderr: a node that will not stop can
    # say where it hangs (the demo sends it before it kills a process)
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # SIGINT shuts the context down; a take that it interrupts can surface as a
        # RuntimeError from rclpy instead of ExternalShutdownException. That is the
        # shutdown, not a fault; while the context is still up, it is a real error.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            hook = getattr(node, 'on_shutdown', None)
            if hook is not None:
                hook()
            node.destroy_node()
        rclpy.try_shutdown()
