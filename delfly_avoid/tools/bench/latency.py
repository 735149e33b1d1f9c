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
Timing of the rudder path: cue -> controller -> bridge -> MAVLink packet, and the release.

    python -m delfly_avoid.tools.bench.latency [--cycles 60]

Starts the installed rudder_controller and mavlink_bridge (loopback discovery, a domain
of its own, MAVLink on 127.0.0.1) and tools/bench/latency_probe.py; prints median and p99 of
the latencies, of the release after the last command and of the heartbeat interval, and
the command rate. These figures are measured here, not asserted by the test suite.
"""

import argparse
import json
import subprocess
import sys

import numpy as np

from ..demo import executable, free_udp_port, run_env
from ...link.mavlink import loopback


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--cycles', type=int, default=60)
    args = ap.parse_args(argv)
    port = free_udp_port()
    env = run_env()
    procs = [
        subprocess.Popen([executable('rudder_controller'), '--ros-args', '-p',
                          'paper.turn_sequence:=[-0.8, 0.05]'], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
        subprocess.Popen([executable('mavlink_bridge'), '--ros-args', '-p',
                          f'connection:={loopback("udpout", port)}'], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL),
    ]
    try:
        out = subprocess.run([sys.executable, '-m', 'delfly_avoid.tools.bench.latency_probe',
                              '--port', str(port), '--cycles', str(args.cycles)],
                             env=env, capture_output=True, text=True, timeout=600)
    finally:
        for p in procs:
            p.terminate()
            p.wait(10)
    lines = [x for x in out.stdout.splitlines() if x.startswith('{')]
    if not lines:
        print(out.stdout, out.stderr, file=sys.stderr)
        return 1
    res = json.loads(lines[-1])
    print(f'{"path":<42}{"n":>4}{"median ms":>11}{"p99 ms":>9}{"max ms":>9}')
    for key, label in (('cue_to_packet', 'cue message -> MAVLink packet (2 nodes)'),
                       ('command_to_packet', 'rudder/command -> MAVLink packet'),
                       ('release_ms', 'last command -> release (timeout 500 ms)'),
                       ('heartbeat_gap_ms', 'GCS HEARTBEAT interval (1 Hz)')):
        v = np.array(res[key])
        if len(v):
            print(f'{label:<42}{len(v):>4}{np.median(v):>11.2f}{np.percentile(v, 99):>9.2f}'
                  f'{v.max():>9.2f}')
    print(f'rudder/command rate while 30 Hz cues are fresh: {res["command_rate_hz"]:.1f} Hz '
          "(one per cue; the keep-alive's rate_hz is only a least rate)")
    return 0


if __name__ == '__main__':
    sys.exit(main())
