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
Benchmark the optic-flow core: per-frame time on rendered 160 x 120 approach frames.

    python -m delfly_avoid.tools.bench.optic_flow [--repeat 5]
"""

import argparse
import sys
import time

import cv2
import numpy as np

from ...sim.sequences import wall_approach
from ...vision.optic_flow import FlowConfig, OpticFlow


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--repeat', type=int, default=5)
    args = ap.parse_args(argv)
    print(f'OpenCV {cv2.__version__}, {cv2.getNumThreads()} threads')
    print(f'{"frames":<14}{"model":<15}{"median ms":>10}{"p90 ms":>9}{"detect+track ms":>17}')
    for deg in (0.0, 1.0):
        s = wall_approach(degradation=deg)
        frames = s['frames']
        for model in ('row_corrected', 'raw'):
            times, cv_times = [], []
            for _ in range(args.repeat):
                of = OpticFlow(FlowConfig(flow_model=model))
                for f, t in zip(frames, s['t']):
                    t0 = time.perf_counter()
                    of.update(f, t)
                    times.append(time.perf_counter() - t0)
            prev = frames[0]
            for f in frames[1:]:              # OpenCV alone: detect + forward LK
                t0 = time.perf_counter()
                p = cv2.goodFeaturesToTrack(prev, 100, 0.01, 5.0, blockSize=5)
                cv2.calcOpticalFlowPyrLK(prev, f, p, None, winSize=(21, 21), maxLevel=3)
                cv_times.append(time.perf_counter() - t0)
                prev = f
            t = np.array(times[1:]) * 1e3
            name = 'DelFly' if deg else 'clean'
            print(f'{name:<14}{model:<15}{np.median(t):>10.3f}{np.percentile(t, 90):>9.3f}'
                  f'{np.median(cv_times) * 1e3:>17.3f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
