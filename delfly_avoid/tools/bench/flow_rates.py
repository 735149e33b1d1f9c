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
tau_OF at the frame rates a real link gives: 30, 15, 10 and 5 frames a second, and drops.

    python -m delfly_avoid.tools.bench.flow_rates [--seeds 4] [--degradation 0.5]

Renders straight approaches at 0.6 m/s toward a textured wall (``sim.sequences.
wall_approach``, true time-to-impact from 4 s down to 0.5 s) at each rate, and at 30 fps
with a third of the frames dropped at random, runs the optic-flow core on the frames
with their capture stamps, and prints the median relative error |tau_OF - tau| / tau over
the frames with an estimate and a true tau above 0.7 s. The core compares each frame with
the previous one it received, on the stamps, so a lower or an irregular rate changes the
displacement per comparison, not the time base.
"""

import argparse
import sys

import numpy as np

from ...sim.sequences import wall_approach
from ...vision.optic_flow import FlowConfig, OpticFlow

RATES = (30.0, 15.0, 10.0, 5.0)
TAU_MIN = 0.7          # s: nearer than this the wall leaves too few corners in view


def tau_errors(fps, seeds=4, degradation=0.5, drop=0.0):
    """
    Return the relative errors of tau_OF on rendered approaches at ``fps``.

    Parameters
    ----------
    fps : float
        The rendered frame rate (Hz).
    seeds : int
        Approaches (seeds 0 .. seeds - 1: texture, noise).
    degradation : float
        The DelFly image degradation.
    drop : float
        The share of frames dropped at random (their stamps keep the true times).

    Returns
    -------
    ndarray
        |tau_OF - tau| / tau of every frame with an estimate and a true tau > TAU_MIN.

    """
    errors = []
    for seed in range(seeds):
        s = wall_approach(degradation=degradation, fps=fps, seed=seed, speed=0.6,
                          tau_start=4.0, tau_end=0.5)
        keep = np.random.default_rng(seed).random(len(s['t'])) >= drop
        keep[0] = True
        flow = OpticFlow(FlowConfig())
        for frame, t, tau, kept in zip(s['frames'], s['t'], s['tau'], keep):
            if not kept:
                continue
            est = flow.update(frame, t)
            if np.isfinite(est.tau) and tau > TAU_MIN:
                errors.append(abs(est.tau - tau) / tau)
    return np.asarray(errors)


def main(argv=None):
    """Command-line entry point: print the table."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--seeds', type=int, default=4)
    ap.add_argument('--degradation', type=float, default=0.5)
    args = ap.parse_args(argv)
    print('| frames a second | median relative error of tau_OF | estimates |')
    print('|---|---|---|')
    rows = [(f'{fps:g}', tau_errors(fps, args.seeds, args.degradation)) for fps in RATES]
    rows.append(('30, a third dropped at random',
                 tau_errors(30.0, args.seeds, args.degradation, drop=1 / 3)))
    for name, e in rows:
        print(f'| {name} | {np.median(e):.4f} | {len(e)} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
