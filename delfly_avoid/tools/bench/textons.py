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
    python -m delfly_avoid.tools.bench.textons --columns

Prints the median and the 90th percentile over many 160 x 120 frames, for the entropy
alone (frame already 160 x 120 gray) and including the resize from 320 x 240. With
``--columns``: the appearance per column (five columns) on 150 frames of a flight through
the office (seed 3, flown straight into its walls), against the column TMG from every
position, for each number of column samples, with the time of the whole appearance call.
"""

import argparse
import sys
import time

import numpy as np

from ...sim import textures
from ...sim.approach import zoom_approach
from ...vision.texton_columns import column_entropies
from ...vision.textons import default_dictionary_path, TextonDictionary, TextonEntropy

COLUMN_SAMPLES = (0, 200, 500, 1000, 2000, 5000)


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


def office_frames(n=150, step=3):
    """Return ``n`` frames of a flight through the office (seed 3, straight into its walls)."""
    from ...sim.world import load_room, World
    world = World(load_room('office'), seed=3)
    frames = [world.frame]
    for _ in range(n * step - 1):
        world.step(0.0)
        frames.append(world.frame)
    return frames[::step]


def columns(d):
    """Print and return the column TMG's error and cost for each number of column samples."""
    frames = office_frames()
    full = TextonEntropy(d, samples=0, column_samples=0)
    truth = [column_entropies(full.output(f).column_counts) for f in frames]
    print(f'appearance per column, 5 columns, {len(frames)} office frames; |column TMG - '
          "every position's| (bit)")
    print(f'{"column samples":<16}{"a column":>9}{"median":>9}{"p90":>8}{"ms a frame":>12}')
    rows = []
    for k in COLUMN_SAMPLES:            # 0: the TMG's own s = 100
        te = TextonEntropy(d, samples=100, seed=1, column_samples=k)
        err, ms = [], []
        for f, want in zip(frames, truth):
            t0 = time.perf_counter()
            out = te.output(f, 100)
            ms.append(1e3 * (time.perf_counter() - t0))
            err.append(np.abs(column_entropies(out.column_counts) - want))
        err = np.concatenate(err)
        rows.append((k, np.nanmedian(err), np.nanpercentile(err, 90), np.median(ms)))
        label = f'{k}' if k else "0 (the TMG's)"
        print(f'{label:<16}{(k or 100) / 5:>9.0f}{rows[-1][1]:>9.3f}{rows[-1][2]:>8.3f}'
              f'{rows[-1][3]:>12.2f}')
    return rows


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--frames', type=int, default=2000)
    ap.add_argument('--columns', action='store_true',
                    help='the appearance per column: its error and cost by samples')
    args = ap.parse_args(argv)
    d = TextonDictionary.load(default_dictionary_path())
    if args.columns:
        columns(d)
        return 0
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
