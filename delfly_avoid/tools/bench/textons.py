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
Benchmark the texton cue: per-frame time for s = 100 and for all positions.

    python -m delfly_avoid.tools.bench.textons [--frames 2000]

Prints the median and the 90th percentile over many 160 x 120 frames, for the entropy
alone (frame already 160 x 120 gray) and including the resize from 320 x 240.
"""

import argparse
import sys
import time

import numpy as np

from ...sim import textures
from ...sim.approach import zoom_approach
from ...vision.textons import default_dictionary_path, TextonDictionary, TextonEntropy


def measure(fn, frames, repeat):
    """Return per-call times (s) of fn over the frames, after a warm-up."""
    for f in frames[:5]:
        fn(f)
    times = []
    for k in range(repeat):
        f = frames[k % len(frames)]
        t0 = time.perf_counter()
        fn(f)
        times.append(time.perf_counter() - t0)
    return np.array(times)


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--frames', type=int, default=2000)
    args = ap.parse_args(argv)
    d = TextonDictionary.load(default_dictionary_path())
    frames = zoom_approach(textures.collage(seed=100), frames=90)
    big = zoom_approach(textures.collage(seed=100), frames=90, width=320, height=240)
    print(f'texton cue, n={d.n} {d.w}x{d.h}, 160x120 frames, {args.frames} calls each')
    print(f'{"case":<34}{"median ms":>11}{"p90 ms":>9}')
    rows = []
    for s in (100, 0):
        te = TextonEntropy(d, samples=s, seed=0)
        label = 's = 100' if s else f's = all ({te.positions})'
        for name, src in ((label, frames), (label + ', from 320x240', big)):
            t = measure(te.entropy, src, args.frames) * 1e3
            rows.append((name, np.median(t), np.percentile(t, 90)))
            print(f'{name:<34}{rows[-1][1]:>11.4f}{rows[-1][2]:>9.4f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
