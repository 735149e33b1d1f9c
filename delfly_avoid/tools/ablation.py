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
Ablation of the adaptive controller: each of its ingredients off in turn, side by side.

    ros2 run delfly_avoid ablation [--seeds 9-16] [--rooms office plain bookshelf]
        [--duration 60] [--jobs 2] [--output ablation_output]

Flies, in-process (``sim/lockstep.py``, the batch's ``--engine inprocess``), the package's
adaptive controller as shipped, then with one ingredient at a time switched back to what
fig. 6 does (or, for the side and the gate, to the other setting), and fig. 6 itself, on
the same seeds in every room:

* ``side``: the other turn_direction than the shipped one (``away`` from the nearer half
  when the default is ``right``, always ``right`` when it is ``away``);
* ``length``: turn_max_s = turn_min_s (a fixed turn) instead of lasting while detected;
* ``gate``: the other side of the gate waiver: chain_window_s = 0 (the yaw gate always
  holds) when the shipped window is open, a window of turn_min_s when it is closed;
* ``half``: half_tau_max = 0 (no detection by the nearer half's optic flow);
* ``half appearance``: half_entropy_threshold = 0 (no detection by a plain image half);
* ``flow lost``: flow_lost_s = 0 (no detection when the optic flow has no estimate);
* ``thresholds``: fig. 6's thresholds (tau_max, tau_sigma_max, entropy, yaw gate)
  instead of the tuned ones.

Prints one Markdown table (collisions a minute, turning fraction, coverage; mean over
the seeds) and writes ``ablation.csv`` (a row per flight) as flights finish; Ctrl-C stops
it at once and the table holds the flights that finished.
"""

from concurrent.futures import ProcessPoolExecutor
import csv
import os
import sys

import numpy as np

from . import cli
from .cli import rooms as room_arg, seed_range, seeds as seeds_arg
from .pool import fly_on_pool, WorkerInterrupt
from .. import params as P
from ..control.config import DIRECTIONS
from ..sim.lockstep import FlightConfig, fly

THRESHOLDS = ('tau_max', 'tau_sigma_max', 'entropy_threshold', 'yaw_rate_gate_deg_s')


def variants():
    """Return [(label, rudder_controller parameters)]: shipped, each ingredient changed, fig. 6."""
    d = P.defaults('rudder_controller')
    other_side = next(x for x in DIRECTIONS if x != d['adaptive.turn_direction'])
    if d['adaptive.chain_window_s'] > 0:
        gate = ('adaptive without gate waiver (chain_window_s 0)',
                {'adaptive.chain_window_s': 0.0})
    else:
        gate = (f'adaptive, gate waived for {d["adaptive.turn_min_s"]:g} s after a turn',
                {'adaptive.chain_window_s': d['adaptive.turn_min_s']})
    changed = [
        (f'adaptive, turn_direction {other_side}', {'adaptive.turn_direction': other_side}),
        ('adaptive without length (a fixed turn)',
         {'adaptive.turn_max_s': d['adaptive.turn_min_s']}),
        gate,
        ('adaptive without half (half_tau_max 0)', {'adaptive.half_tau_max': 0.0}),
        ('adaptive without half appearance (half_entropy_threshold 0)',
         {'adaptive.half_entropy_threshold': 0.0}),
        ('adaptive without flow lost (flow_lost_s 0)', {'adaptive.flow_lost_s': 0.0}),
        ("adaptive with fig. 6's thresholds",
         {f'adaptive.{k}': d[k] for k in THRESHOLDS}),
    ]
    out = [('adaptive, as shipped', {'controller': 'adaptive'})]
    out += [(label, {'controller': 'adaptive', **v}) for label, v in changed]
    return out + [('paper (fig. 6)', {'controller': 'paper'})]


def _fly(work):
    label, room, source, seed, duration, control = work
    s = fly(FlightConfig(room=source, seed=seed, duration=duration, control=control)).summary()
    return label, room, seed, s


@cli.entry_point('ablation')
def main(argv=None):
    """Command-line entry point."""
    ap = cli.ArgumentParser('ablation', description=__doc__)
    ap.add_argument('--seeds', type=seeds_arg, default=seeds_arg('9-16'))
    ap.add_argument('--rooms', nargs='+', default=['office', 'plain', 'bookshelf'])
    ap.add_argument('--duration', type=cli.positive_float, default=60.0)
    ap.add_argument('--jobs', type=cli.positive_int, default=2)
    ap.add_argument('--output', default='ablation_output')
    args = ap.parse_args(argv)
    room_map = room_arg(args.rooms)
    os.makedirs(args.output, exist_ok=True)
    rows = variants()
    work = [(label, room, source, seed, args.duration, control) for label, control in rows
            for room, source in room_map.items() for seed in args.seeds]
    flights = []
    with open(os.path.join(args.output, 'ablation.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['variant', 'room', 'seed', 'collisions', 'collisions_per_min',
                    'turning_fraction', 'coverage', 'closest_m'])

        def record(_item, result):
            label, room, seed, s = result
            flights.append((label, room, s))
            w.writerow([label, room, seed, s['collisions'], s['collisions_per_min'],
                        s['turning_fraction'], s['coverage'], s['closest_approach_m']])
            f.flush()
        pool = ProcessPoolExecutor(args.jobs, initializer=WorkerInterrupt.install)
        interrupted = fly_on_pool(pool, _fly, work, record, 'ablation flights')
    names = list(room_map)
    print(f'\nin-process, seeds {seed_range(args.seeds)}, {args.duration:g} s flights: '
          'collisions a minute / turning fraction / coverage\n')
    print('| variant | ' + ' | '.join(names) + ' |')
    print('|---|' + '---|' * len(names))
    for label, _control in rows:
        cells = []
        for room in names:
            ss = [s for lab, r, s in flights if lab == label and r == room]
            minutes = sum(s['flight_time_s'] for s in ss) / 60.0
            cells.append(f'{sum(s["collisions"] for s in ss) / max(minutes, 1e-9):.2f} / '
                         f'{np.mean([s["turning_fraction"] for s in ss]):.3f} / '
                         f'{np.mean([s["coverage"] for s in ss]):.3f}')
        print(f'| {label} | ' + ' | '.join(cells) + ' |')
    return 130 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
