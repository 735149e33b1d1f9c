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
default policy as shipped, then with one ingredient at a time changed (the variants its
module declares to the registry), and every other policy (fig. 6) as shipped, on the
same seeds in every room. The adaptive policy's variants:

* ``side``: the fixed side, always ``right`` as the paper, when the shipped
  side_rule chooses a side (``away`` from the nearer half when it is ``right``);
* ``length``: turn_max_s = turn_min_s (a fixed turn) instead of lasting while detected;
* ``clear``: clear_entropy_threshold = 0 (the turn goes on by the detection's own
  thresholds), when the shipped one is set;
* ``gate``: the other side of the gate waiver: chain_window_s = 0 (the yaw gate always
  holds) when the shipped window is open, a window of turn_min_s when it is closed;
* ``half``: half.tau_max = 0 (no detection by the nearer half's optic flow);
* ``half appearance``: half_appearance.entropy_threshold = 0 (no detection by a plain image half);
* ``flow lost``: flow_lost.after_s = 0 (no detection when the optic flow has no estimate);
* ``thresholds``: fig. 6's thresholds (tau_max, tau_sigma_max, entropy, yaw gate)
  instead of the tuned ones.

Prints one Markdown table (collisions a minute, turning fraction, coverage; mean over
the seeds) and writes ``ablation.csv`` (a row per flight) as flights finish; Ctrl-C stops
it at once and the table holds the flights that finished.
"""

import csv
import os
import sys

from . import cli
from .cli import rooms as room_arg, seed_range, seeds as seeds_arg
from ..control import registry
from ..runs import FlightJob, fly_job, fly_many, rates
from ..sim.world import SHIPPED_ROOMS


def variants():
    """
    Return [(label, rudder_controller parameters)] to fly, side by side.

    The default policy as shipped, with each of its ingredients changed (its Plugin's
    variants), then every other policy as shipped.
    """
    default = registry.DEFAULT
    plugin = registry.plugin(default)
    out = [(f'{default}, as shipped', {'controller': default})]
    for label, changed in (plugin.variants(plugin.make_config()) if plugin.variants else ()):
        out.append((f'{default}: {label}', {
            'controller': default, **{f'{default}.{k}': v for k, v in changed.items()}}))
    return out + [(f'{name}, as shipped', {'controller': name})
                  for name in registry.POLICIES if name != default]


@cli.entry_point('ablation')
def main(argv=None):
    """Command-line entry point."""
    ap = cli.ArgumentParser('ablation', description=__doc__)
    ap.add_argument('--seeds', type=seeds_arg, default=seeds_arg('9-16'))
    ap.add_argument('--rooms', nargs='+', default=list(SHIPPED_ROOMS))
    cli.flight_arguments(ap)
    ap.add_argument('--jobs', type=cli.positive_int, default=2)
    ap.add_argument('--output', default='ablation_output')
    args = ap.parse_args(argv)
    room_map = room_arg(args.rooms)
    os.makedirs(args.output, exist_ok=True)
    rows = variants()
    work = [FlightJob(source, seed, args.duration, control, args.degradation, name=room,
                      label=label)
            for label, control in rows
            for room, source in room_map.items() for seed in args.seeds]
    flights = []
    with open(os.path.join(args.output, 'ablation.csv'), 'w', newline='') as f:
        w = csv.writer(f)
        w.writerow(['variant', 'room', 'seed', 'collisions', 'collisions_per_min',
                    'turning_fraction', 'coverage', 'closest_m'])

        def record(k, s):
            job = work[k]
            label, room = job.label, job.name
            flights.append((label, room, s))
            w.writerow([label, room, job.seed, s['collisions'], s['collisions_per_min'],
                        s['turning_fraction'], s['coverage'], s['closest_approach_m']])
            f.flush()
        interrupted = fly_many(fly_job, work, record, workers=args.jobs,
                               desc='ablation flights')
    names = list(room_map)
    print(f'\nin-process, seeds {seed_range(args.seeds)}, {args.duration:g} s flights: '
          'collisions a minute / turning fraction / coverage\n')
    print('| variant | ' + ' | '.join(names) + ' |')
    print('|---|' + '---|' * len(names))
    for label, _control in rows:
        cells = []
        for room in names:
            flown = [s for lab, r, s in flights if lab == label and r == room]
            if not flown:                       # (stopped before any finished)
                cells.append('-')
                continue
            r = rates(flown)
            cells.append(f'{r["collisions_per_min"]:.2f} / {r["turning_fraction"]:.3f} / '
                         f'{r["coverage"]:.3f}')
        print(f'| {label} | ' + ' | '.join(cells) + ' |')
    return 130 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
