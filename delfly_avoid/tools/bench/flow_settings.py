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
The optic-flow core's cost against its accuracy, setting by setting (a probe).

    python3 -m delfly_avoid.tools.bench.flow_settings [--seeds 4] [--repeat 3]
        [--settings 21/3/100 21/2/100 15/2/100 11/2/100 ...]

A setting is WINDOW/LEVELS/CORNERS (the Lucas-Kanade window in px, its pyramid levels,
the Shi-Tomasi corners detected; everything else as shipped). For each it prints, beside
the shipped setting (the first row):

* the core's median time per frame (ms, one OpenCV thread) on the same DelFly frames;
* the median relative error of tau_OF on the rendered approaches of ``bench.flow_rates``
  at 30, 15, 10 and 5 frames a second (the flights' camera, degradation 0.5), and on the
  brick-wall-like approach of ``test_optic_flow`` (DelFly frames at full strength);
* each error against the shipped setting's (the issue's bar: within 10 %).

The figures are measured here, never asserted by the tests.
"""

import argparse
import sys
import time

import cv2
import numpy as np

from .flow_rates import RATES, TAU_MIN
from ...sim.sequences import wall_approach
from ...vision.optic_flow import FlowConfig, OpticFlow

SHIPPED = f'{FlowConfig.window_size}/{FlowConfig.pyramid_levels}/{FlowConfig.max_features}'


def config_of(setting):
    """Return the FlowConfig of WINDOW/LEVELS/CORNERS (argparse type)."""
    parts = setting.split('/')
    extra = {}
    if parts[0] in ('dis', 'dis1'):       # dense inverse search; dis1: no backward check
        extra = {'tracker': 'dis', 'fb_threshold': 1e3 if parts[0] == 'dis1' else 1.0}
        parts[0] = str(FlowConfig.window_size)
    try:
        window, levels, corners = (int(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f'{setting!r}: WINDOW/LEVELS/CORNERS, e.g. 15/2/100')
    return FlowConfig(window_size=window, pyramid_levels=levels, max_features=corners,
                      min_features=min(FlowConfig.min_features, corners), **extra)


def approach_errors(cfg, fps, seeds, degradation=0.5):
    """Return |tau_OF - tau| / tau over ``bench.flow_rates``' approaches at ``fps``."""
    errors = []
    for seed in range(seeds):
        s = wall_approach(degradation=degradation, fps=fps, seed=seed, speed=0.6,
                          tau_start=4.0, tau_end=0.5)
        flow = OpticFlow(cfg)
        for frame, t, tau in zip(s['frames'], s['t'], s['tau']):
            est = flow.update(frame, t)
            if np.isfinite(est.tau) and tau > TAU_MIN:
                errors.append(abs(est.tau - tau) / tau)
    return np.asarray(errors)


def brick_errors(cfg, seeds):
    """Return the relative tau errors on full-strength DelFly frames, tau in [0.5, 3] s."""
    errors = []
    for seed in range(seeds):
        s = wall_approach(tau_start=3.0, tau_end=0.4, degradation=1.0, seed=seed)
        flow = OpticFlow(cfg)
        for frame, t, tau in zip(s['frames'], s['t'], s['tau']):
            est = flow.update(frame, t)
            if np.isfinite(est.tau) and 0.5 <= tau <= 3.0:
                errors.append(abs(est.tau - tau) / tau)
    return np.asarray(errors)


def cost_ms(cfg, frames, times, repeat):
    """Return the core's median time per frame (ms) over ``repeat`` passes of the frames."""
    spent = []
    for _ in range(repeat):
        flow = OpticFlow(cfg)
        for frame, t in zip(frames, times):
            t0 = time.perf_counter()
            flow.update(frame, t)
            spent.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(spent[1:]))


def main(argv=None):
    """Command-line entry point: print the table."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--seeds', type=int, default=4)
    ap.add_argument('--repeat', type=int, default=3)
    ap.add_argument('--settings', nargs='+', default=[SHIPPED, '21/2/100', '15/2/100',
                                                      '11/2/100', '15/2/60', '11/2/60'])
    args = ap.parse_args(argv)
    cv2.setNumThreads(1)
    s = wall_approach(degradation=1.0)
    columns = [f'{fps:g} fps' for fps in RATES] + ['DelFly 1.0']
    print('| window/levels/corners | ms a frame | x shipped | ' +
          ' | '.join(f'tau error {c}' for c in columns) + ' |')
    print('|---|---|---|' + '---|' * len(columns))
    base = None
    for setting in args.settings:
        cfg = config_of(setting)
        ms = cost_ms(cfg, s['frames'], s['t'], args.repeat)
        errs = [float(np.median(approach_errors(cfg, fps, args.seeds))) for fps in RATES]
        errs.append(float(np.median(brick_errors(cfg, args.seeds))))
        if base is None:
            base = (ms, errs)
        cells = [f'{e:.4f} ({e / b:.2f}x)' for e, b in zip(errs, base[1])]
        print(f'| {setting} | {ms:.2f} | {ms / base[0]:.2f} | ' + ' | '.join(cells) + ' |',
              flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
