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
Benchmark the simulator: ray-cast render, degradation, and a whole lock-step frame.

    python -m delfly_avoid.tools.bench.sim
"""

import math
import sys
import time

import numpy as np

from ...sim.camera import Camera, Degradation
from ...sim.lockstep import FlightConfig, fly
from ...sim.world import builtin_rooms, load_room


def main(argv=None):
    """Command-line entry point."""
    print(f'{"room":<12}{"render ms (median)":>20}{"p90":>8}{"degrade ms":>12}')
    for name in builtin_rooms():
        room = load_room(name)
        cam = Camera(room)
        deg = Degradation(1.0)
        x, y, _ = room.start_pose
        times, dtimes = [], []
        for k in range(300):
            t0 = time.perf_counter()
            img = cam.render(x, y, 1.2, 2 * math.pi * k / 300)
            t1 = time.perf_counter()
            deg.apply(img, k / 30)
            times.append(t1 - t0)
            dtimes.append(time.perf_counter() - t1)
        t = np.array(times) * 1e3
        print(f'{name:<12}{np.median(t):>20.2f}{np.percentile(t, 90):>8.2f}'
              f'{np.median(dtimes) * 1e3:>12.2f}')
    t0 = time.perf_counter()
    fly(FlightConfig(duration=20.0))
    wall = time.perf_counter() - t0
    print(f'lock-step closed loop (render + degrade + flow + textons + control + vehicle): '
          f'{wall / 600 * 1e3:.1f} ms a frame, {20.0 / wall:.1f}x real time')
    return 0


if __name__ == '__main__':
    sys.exit(main())
