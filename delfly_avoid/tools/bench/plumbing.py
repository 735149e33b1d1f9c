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
What the ROS plumbing of the pipeline costs alone: latency and CPU with no algorithm.

    python3 -m delfly_avoid.tools.bench.plumbing [--duration 30] [--busy-ms 0] [--one-process]
        [--executor single|events]

The same graph as the pipeline, with the same message types, QoS and rates, but nodes
that compute nothing: a 30 Hz camera (160 x 120 mono8, stamped when published), an
appearance node that converts every frame and answers one in 13 Hz (appearance/cues and
appearance/halves), a flow node that converts every frame and answers each
(optic_flow/cues and optic_flow/halves), a controller that subscribes to all four and
answers every flow message with a command (keep-alive timer restarted by each, as
rudder_controller does), and a
bridge that encodes each command as MAVLink RC_CHANNELS_OVERRIDE and writes it to
127.0.0.1, timing image stamp -> packet (the monotonic clock is the same in every
process). A probe subscribes rudder/command, as in ``bench.pipeline``. Each node is a
process of its own on the executor the nodes use (``--executor``: rclpy's
SingleThreadedExecutor or EventsExecutor, as ``nodes/common.run`` picks), or with
``--one-process`` the four share one process and one executor (the camera stays apart,
as the simulator does).

It prints image -> packet median and p99 and the CPU of the four nodes (psutil, % of one
core). This is a lower bound for the real pipeline (``bench.pipeline``): the real nodes
add their algorithms, diagnostics and parameter services. ``--busy-ms X`` makes the flow
node spin for X ms per frame, standing in for the optic-flow core (about 2.1 ms here).
"""

import argparse
import multiprocessing as mp
import os
import socket
import time

import numpy as np

from .pipeline import cpu_seconds
from .. import demo
from ... import topics as T
from ...vision.textons import TextonConfig

ROLES = ('appearance', 'flow', 'controller', 'bridge')
WARM_UP = 5.0


def _make(role, node, opts, latencies):
    """Give ``node`` the topics and callbacks of one plumbing role."""
    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import Image
    from std_msgs.msg import Header

    from ...vision.images import fill_image_msg, to_gray
    from ...nodes.messages import cue_message, sensor_qos, stamp_seconds
    from ...base.timing import RateGate

    if role == 'camera':
        pub = node.create_publisher(Image, T.CAMERA, sensor_qos(5))
        gray = np.random.default_rng(1).integers(0, 256, (120, 160), dtype=np.uint8)

        def tick():
            pub.publish(fill_image_msg(Image(), gray, 'mono8',
                                       node.get_clock().now().to_msg(), 'camera'))
        node.create_timer(1.0 / 30.0, tick)
    elif role in ('appearance', 'flow'):
        topic = T.APPEARANCE if role == 'appearance' else T.FLOW
        pub = node.create_publisher(Vector3Stamped, topic, 10)
        sides = node.create_publisher(
            Vector3Stamped, T.APPEARANCE_HALVES if role == 'appearance' else T.FLOW_HALVES, 10)
        gate = RateGate(TextonConfig.rate_hz) if role == 'appearance' else None
        busy = opts['busy_ms'] * 1e-3 if role == 'flow' else 0.0

        def on_image(msg):
            if gate is not None and not gate.due(stamp_seconds(msg.header.stamp)):
                return
            to_gray(msg)
            if busy:
                t_end = time.perf_counter() + busy
                while time.perf_counter() < t_end:
                    pass
            header = Header(stamp=msg.header.stamp, frame_id=msg.header.frame_id)
            pub.publish(cue_message(header, 1.0, 1.0, 0.0))
            sides.publish(cue_message(header, 1.0, 1.0, 0.0))
        node.create_subscription(Image, T.CAMERA, on_image, sensor_qos())
    elif role == 'controller':
        pub = node.create_publisher(Vector3Stamped, T.RUDDER, 10)
        timer = node.create_timer(0.1, lambda: None)

        def on_flow(msg):
            pub.publish(cue_message(Header(stamp=msg.header.stamp), 0.0, 0.0, 0.0))
            timer.reset()
        node.create_subscription(Vector3Stamped, T.FLOW, on_flow, 10)
        for topic in (T.APPEARANCE, T.APPEARANCE_HALVES, T.FLOW_HALVES):
            node.create_subscription(Vector3Stamped, topic, lambda msg: None, 10)
    elif role == 'bridge':
        os.environ['MAVLINK20'] = '1'
        from ...link.mavlink import LinkConfig, loopback, MavLink
        link = MavLink(LinkConfig(connection=loopback('udpout', opts['port'])))
        timer = node.create_timer(0.1, lambda: None)

        def on_command(msg):
            link.send_command(msg.vector.x)
            latencies.append((time.monotonic(),
                              1e3 * (time.time() - stamp_seconds(msg.header.stamp))))
            timer.reset()
        node.create_subscription(Vector3Stamped, T.RUDDER, on_command, 10)


def _process(roles, ready, out, opts):
    """
    Run the plumbing nodes of ``roles`` in this process, on one executor, until SIGTERM.

    The bridge puts its (monotonic time, image -> packet ms) pairs on ``out``.
    """
    import signal

    import rclpy
    from rclpy.executors import ExternalShutdownException

    from ...base.interrupts import FirstSignal
    from ...nodes.common import make_executor

    rclpy.init()
    executor = make_executor(opts['executor'])
    nodes, latencies = [], []
    for role in roles:
        nodes.append(rclpy.create_node(f'plumbing_{role}'))
        _make(role, nodes[-1], opts, latencies)
        executor.add_node(nodes[-1])
    stop = FirstSignal((signal.SIGTERM,), raising=False)    # the loop ends at SIGTERM
    stop.install()
    ready.set()
    try:
        while not stop.stopping:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if 'bridge' in roles:
            out.put(latencies)
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


def report(lat, rate, cpu):
    """Print and return the figures: latencies (ms), the packet rate, CPU by node."""
    if len(lat):
        print(f'\nimage -> MAVLink packet: n {len(lat)}, median {np.median(lat):.2f} ms, '
              f'p99 {np.percentile(lat, 99):.2f} ms; packets at the vehicle end {rate:.1f} Hz')
    else:
        print('\nno packet in the measured window')
    print('CPU, % of one core:')
    for r in cpu:
        print(f'  {r:<12}{cpu[r]:6.1f}')
    print(f'  {"together":<12}{sum(cpu.values()):6.1f}')
    return {'n': len(lat), 'median_ms': float(np.median(lat)) if len(lat) else np.nan,
            'p99_ms': float(np.percentile(lat, 99)) if len(lat) else np.nan,
            'packets_hz': rate, 'cpu': cpu}


def parser():
    """Return the command line's parser."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--duration', type=float, default=30.0, help='seconds measured')
    ap.add_argument('--warm-up', type=float, default=WARM_UP, help='seconds not measured')
    ap.add_argument('--one-process', action='store_true',
                    help='the four nodes in one process, on one executor')
    ap.add_argument('--busy-ms', type=float, default=0.0,
                    help='CPU time the flow node spends per frame (the optic-flow core)')
    ap.add_argument('--executor', choices=('single', 'events'),
                    help="the nodes' executor (nodes/common.run; default: theirs)")
    return ap


def start_processes(one_process, conf):
    """Start the node processes (and the camera's); return them by name and the queue."""
    ctx = mp.get_context('spawn')
    out = ctx.Queue()
    groups = ([('four nodes', ROLES)] if one_process else [(r, (r,)) for r in ROLES]) \
        + [('camera', ('camera',))]
    procs = {}
    for name, roles in groups:
        ready = ctx.Event()
        procs[name] = ctx.Process(target=_process, args=(roles, ready, out, conf), daemon=True)
        procs[name].start()
        ready.wait(60)
    return procs, out


def join_or_kill(procs, grace=10.0):
    """
    Wait for the stopped node processes; SIGKILL one still there after ``grace`` s.

    A process can hang in its own teardown: Fast DDS 2.14 has been seen spinning in
    ``DomainParticipant::set_listener`` inside ``destroy_node`` for good, and a child
    left alive would then hold up the interpreter's exit (multiprocessing joins it).
    """
    for p in procs:
        p.join(grace)
        if p.is_alive():
            print(f'{p.name} did not exit {grace:g} s after SIGTERM: killed', flush=True)
            p.kill()
            p.join(5.0)


def main(argv=None):
    """Command-line entry point."""
    opts = parser().parse_args(argv)
    if opts.executor is None:               # what the nodes would pick: $DELFLY_AVOID_EXECUTOR
        from ...nodes.common import executor_name
        opts.executor = executor_name([])
    env = demo.run_env()
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE',
                                           'MAVLINK20')})
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)    # the vehicle end: 127.0.0.1
    sink.bind(('127.0.0.1', 0))
    sink.setblocking(False)
    conf = {'busy_ms': opts.busy_ms, 'port': sink.getsockname()[1],
            'executor': opts.executor}
    procs, out = start_processes(opts.one_process, conf)
    import rclpy
    from geometry_msgs.msg import Vector3Stamped
    rclpy.init()
    probe = rclpy.create_node('plumbing_probe')
    probe.create_subscription(Vector3Stamped, T.RUDDER, lambda msg: None, 10)
    print(f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}: camera 30 Hz and {", ".join(ROLES)} '
          f'(no algorithm; flow node busy {opts.busy_ms:.1f} ms per frame; '
          f'{"one process" if opts.one_process else "a process each"}, {opts.executor} '
          'executor); '
          f'{opts.warm_up:.0f} s start-up, then {opts.duration:.0f} s measured', flush=True)
    packets = 0

    def spin(seconds):
        nonlocal packets
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            rclpy.spin_once(probe, timeout_sec=0.02)
            try:
                while sink.recv(512):
                    packets += 1
            except BlockingIOError:
                pass
    try:
        spin(opts.warm_up)
        pids = {name: p.pid for name, p in procs.items() if name != 'camera'}
        cpu0 = {r: cpu_seconds(p) for r, p in pids.items()}
        t0, n0 = time.monotonic(), packets
        spin(opts.duration)
        wall = time.monotonic() - t0
        cpu = {r: 100.0 * (cpu_seconds(p) - cpu0[r]) / wall for r, p in pids.items()}
        rate = (packets - n0) / wall
    finally:
        for p in procs.values():
            p.terminate()
        lat = out.get(timeout=30)
        join_or_kill(procs.values())
        probe.destroy_node()
        rclpy.try_shutdown()
    # the answers to the frames stamped in the window (the camera's clock): at most one a
    # frame, so at most duration x 30 + 1, however late a loaded machine delivers them
    return report(np.asarray([ms for t, ms in lat if t0 <= t - ms / 1e3 < t0 + wall], float),
                  rate, cpu)


if __name__ == '__main__':
    main()
