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
The pipeline in real time: image -> rudder command -> MAVLink packet latency, and CPU.

    python3 -m delfly_avoid.tools.bench.pipeline [--duration 60] [--window 30] [--room office]
        [--executor single|events]

Flies the simulator (30 Hz camera) through the four pipeline nodes and MAVLink on
127.0.0.1, as ``make demo`` does but without the recorder, and prints:

* image -> rudder/command: the receive time of the first command that answers an image
  minus that image's capture stamp (the command's header stamp), median and p99; the
  controller's keep-alive repeats of a decision (same stamp) are not new answers;
* image -> MAVLink packet: the same to the moment the bridge wrote the command's first
  packet to the link, from the bridge's own count (``image_to_packet_ms_*`` on
  /diagnostics, all commands since it started);
* the CPU of texton_entropy, optic_flow, rudder_controller and mavlink_bridge, as % of
  one core (psutil: user + system time over the wall time);
* the wall time texton_entropy and optic_flow spend on one image in their callback (the
  core's work and the publishes; ``processing_ms_mean`` of their /diagnostics), to set
  beside the plumbing floor's ``--busy-ms`` (``bench.plumbing``).

With ``--window S`` it also prints the figures of every S-second window, with the resident
memory (RSS) of the four nodes, and at the end the RSS growth from the first window to the
last and the drift of the median latency: a soak (``make faults SOAK=600``). The figures
are measured here, never asserted by the test suite. No figure counts the first 5 s
(start-up).
"""

import argparse
import os
import sys
import time

import numpy as np
import psutil

from .. import demo
from ... import topics as T

PIPELINE = ('texton_entropy', 'optic_flow', 'rudder_controller', 'mavlink_bridge')
IMAGE_NODES = ('texton_entropy', 'optic_flow')
WARM_UP = 5.0


def cpu_seconds(pid):
    """Return the user + system CPU time (s) of a process (psutil)."""
    t = psutil.Process(pid).cpu_times()
    return t.user + t.system


def rss_mb(pid):
    """Return the resident memory (MB) of a process (psutil)."""
    return psutil.Process(pid).memory_info().rss / 2 ** 20


def figures(lat, cpu_start, cpu_end, wall):
    """Return a dict of the latency quantiles and the CPU % of one core per node."""
    lat = np.asarray(lat, float)
    out = {'n': len(lat), 'median_ms': float(np.median(lat)) if len(lat) else np.nan,
           'p99_ms': float(np.percentile(lat, 99)) if len(lat) else np.nan}
    out['cpu'] = {k: 100.0 * (cpu_end[k] - cpu_start[k]) / wall for k in cpu_start}
    out['cpu_total'] = sum(out['cpu'].values())
    return out


def probe_node():
    """Return a node that records (when, ms) of every decision and the bridge's figures."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from ...nodes.messages import stamp_seconds
    node = rclpy.create_node('bench_pipeline')
    commands, bridge, answered = [], {}, set()
    callback_ms = {name: [] for name in IMAGE_NODES}     # (when, processing_ms_mean)

    def on_command(msg):
        now = time.time()
        stamp = stamp_seconds(msg.header.stamp)
        if stamp in answered:                  # a keep-alive repeat of a decision
            return
        answered.add(stamp)
        commands.append((time.monotonic(), 1e3 * (now - stamp)))

    def on_diagnostics(msg):
        for st in msg.status:
            name = st.name.rsplit('/', 1)[-1]
            values = {kv.key: kv.value for kv in st.values}
            if name == 'mavlink_bridge':
                bridge.update(values)
            elif name in callback_ms and 'processing_ms_mean' in values:
                ms = float(values['processing_ms_mean'])
                if np.isfinite(ms):                 # NaN: a window without an image
                    callback_ms[name].append((time.monotonic(), ms))
    node.create_subscription(Vector3Stamped, T.RUDDER, on_command, 100)
    node.create_subscription(DiagnosticArray, T.DIAGNOSTICS, on_diagnostics, 10)
    return node, commands, bridge, callback_ms


def report(f, bridge, soak, callback_ms=None):
    """Print the figures of the run, the bridge's own, the image callbacks' and the soak's."""
    print(f'\n{"path":<44}{"n":>6}{"median ms":>11}{"p99 ms":>9}')
    print(f'{"image -> rudder/command":<44}{f["n"]:>6}{f["median_ms"]:>11.2f}'
          f'{f["p99_ms"]:>9.2f}')
    if bridge:
        print(f'{"image -> MAVLink packet (bridge, whole run)":<44}'
              f'{bridge.get("image_to_packet_samples", "?"):>6}'
              f'{float(bridge.get("image_to_packet_ms_median", "nan")):>11.2f}'
              f'{float(bridge.get("image_to_packet_ms_p99", "nan")):>9.2f}')
    print('\nCPU, % of one core:')
    for k in PIPELINE:
        print(f'  {k:<20}{f["cpu"][k]:6.1f}')
    print(f'  {"together":<20}{f["cpu_total"]:6.1f}')
    if callback_ms:
        print('\nwall time of one image in the node callback (processing_ms_mean of its '
              '/diagnostics, median of the 1 s windows), ms:')
        for k, ms in callback_ms.items():
            print(f'  {k:<20}{np.median(ms) if ms else np.nan:6.2f}')
    if len(soak) >= 2:
        (rss0, med0), (rss1, med1) = soak[0], soak[-1]
        print(f'\nsoak over {len(soak)} windows: RSS {rss0:.1f} -> {rss1:.1f} MB '
              f'({100 * (rss1 - rss0) / rss0:+.1f} %, floor +5 %); median image -> command '
              f'{med0:.2f} -> {med1:.2f} ms, windows {min(m for _, m in soak):.2f}-'
              f'{max(m for _, m in soak):.2f} ms')


def parser():
    """Return the command line's parser."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--duration', type=float, default=60.0, help='seconds measured')
    ap.add_argument('--window', type=float, default=0.0, help='report every S seconds')
    ap.add_argument('--room', default='office')
    ap.add_argument('--seed', type=int, default=1)
    ap.add_argument('--output', default='/tmp/delfly_bench_pipeline',
                    help='node logs (in DIR/logs)')
    ap.add_argument('--overlay', type=float, default=0.0, metavar='HZ',
                    help="optic_flow's overlay_rate_hz (default 0: off, as on a ground "
                         'station; the simulation draws it at 10 Hz)')
    ap.add_argument('--executor', choices=('single', 'events'),
                    help="the nodes' executor (nodes/common.run; default: theirs)")
    return ap


def main(argv=None):
    """Command-line entry point."""
    opts = parser().parse_args(argv)
    if opts.executor is None:               # what the nodes would pick: $DELFLY_AVOID_EXECUTOR
        from ...nodes.common import executor_name
        opts.executor = executor_name([])
    os.environ['DELFLY_AVOID_EXECUTOR'] = opts.executor      # the nodes' (nodes/common.run)
    env = demo.run_env()
    os.environ.update({k: env[k] for k in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')})
    import rclpy
    rclpy.init()
    node, commands, bridge, callback_ms = probe_node()
    # the flight outlasts the measurement (the simulator stops after its --duration)
    flight = demo.parser().parse_args(['--room', opts.room, '--seed', str(opts.seed),
                                       '--cues', 'both', '--degradation', '0.5',
                                       '--duration', str(opts.duration + WARM_UP + 10.0)])
    flight.node_params = {'optic_flow': {'overlay_rate_hz': float(opts.overlay)}}
    procs = demo.start_nodes(flight, opts.output, env, skip=('bag_recorder',))
    pids = {name: p.pid for name, p in procs if name in PIPELINE}
    print(f'ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}: the simulator ({opts.room}, 30 Hz) and '
          f'{", ".join(PIPELINE)}; {WARM_UP:.0f} s start-up, then {opts.duration:.0f} s '
          'measured', flush=True)
    try:
        t_end = time.monotonic() + WARM_UP
        while time.monotonic() < t_end:
            rclpy.spin_once(node, timeout_sec=0.05)
        t0 = time.monotonic()
        cpu0 = {k: cpu_seconds(pid) for k, pid in pids.items()}
        win_t, win_cpu = t0, dict(cpu0)
        soak = []                                   # (rss MB, median ms) per window
        while time.monotonic() < t0 + opts.duration:
            rclpy.spin_once(node, timeout_sec=0.05)
            died = [n for n, p in procs if p.poll() is not None]
            if died:
                raise RuntimeError(f'{died} exited early; logs in {opts.output}/logs')
            now = time.monotonic()
            if opts.window and now - win_t >= opts.window:
                cpu = {k: cpu_seconds(pid) for k, pid in pids.items()}
                f = figures([v for t, v in commands if win_t <= t < now], win_cpu, cpu,
                            now - win_t)
                rss = sum(rss_mb(pid) for pid in pids.values())
                soak.append((rss, f['median_ms']))
                print(f'  window {win_t - t0:5.0f}-{now - t0:4.0f} s: image -> command median '
                      f'{f["median_ms"]:.2f} ms, p99 {f["p99_ms"]:.2f} ms (n {f["n"]}); CPU '
                      f'{f["cpu_total"]:.1f} % of one core; RSS {rss:.1f} MB', flush=True)
                win_t, win_cpu = now, cpu
        wall = time.monotonic() - t0
        cpu1 = {k: cpu_seconds(pid) for k, pid in pids.items()}
    finally:
        demo.stop_nodes(procs)
        node.destroy_node()
        rclpy.try_shutdown()
    report(figures([v for t, v in commands if t >= t0], cpu0, cpu1, wall), bridge, soak,
           {k: [ms for t, ms in v if t >= t0] for k, v in callback_ms.items()})
    return 0


if __name__ == '__main__':
    sys.exit(main())
