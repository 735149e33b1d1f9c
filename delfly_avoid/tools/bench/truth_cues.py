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
What each cue's errors cost: the package's controller with optic-flow cues made true.

    python3 -m delfly_avoid.tools.bench.truth_cues [--rooms generated:30-59] [--seeds 1]
        [--truth none tau halves,yaw tau,halves,yaw] [--set NAME=VALUE ...] [--jobs 2]

Every flight is the in-process lock-step flight of ``batch --engine inprocess`` (the
same camera, texton entropy, controller and vehicle), except that the named optic-flow
cues are replaced, image by image, by the simulator's truth
(:func:`delfly_avoid.sim.truth.true_cues`; the flight's pilot is
:class:`~delfly_avoid.sim.truth.TruthCues`'):
``tau`` (tau_OF on the body's path, sigma_OF 0), ``halves`` (each image half's
time-to-impact, which the side and the heading memory use), ``yaw`` (the yaw rate, which
the gate and the memory's headings use); ``none`` flies the cues as they are. The TMG
entropy is always the camera's.
A probe, never a flight mode: it says which cue a better estimate would pay off on.
It prints one row per truth set: collisions a minute (mean over rooms, 90th-percentile
and worst room), turning fraction and coverage. The figures are in docs/results.md.
"""

import argparse
import sys

import numpy as np

from .oracle import markdown
from ..cli import controller_settings, rooms as room_specs, scheduler_argument
from ..cli import seeds as seed_list
from ...runs import FlightJob, fly_job, fly_ordered, per_room, rates
from ...runs.cluster import scheduler_client
from ...sim.truth import TRUTH_CUES, TruthCues


def truth_set(text):
    """Return the tuple of cues named in ``text`` ('none' or a comma list of TRUTH_CUES)."""
    names = () if text == 'none' else tuple(sorted(filter(None, text.split(','))))
    bad = [n for n in names if n not in TRUTH_CUES]
    if bad:
        raise argparse.ArgumentTypeError(
            f'{text!r}: not one of none, {", ".join(TRUTH_CUES)} (comma separated)')
    return names


def table(rooms, seeds, truths, control=None, duration=60.0, jobs=2, client=None):
    """Return one row per truth set: collisions a minute (mean, p90, worst room), etc."""
    work = [FlightJob(spec, seed, duration, dict(control or {}),
                      pilot=TruthCues(truth))
            for truth in truths for spec in rooms for seed in seeds]
    results = fly_ordered(fly_job, work, client=client, workers=jobs)
    rows, per = [], len(rooms) * len(seeds)
    for i, truth in enumerate(truths):
        mine = results[i * per:(i + 1) * per]
        room = np.array([r['collisions_per_min'] for r in per_room(mine).values()])
        every = rates(mine)
        rows.append({'truth': ','.join(truth) or 'none',
                     'collisions_per_min': float(room.mean()),
                     'p90_room': float(np.percentile(room, 90)),
                     'worst_room': float(room.max()),
                     'turning_fraction': every['turning_fraction'],
                     'coverage': every['coverage']})
    return rows


def flight_arguments(description):
    """Return a parser with the flights' options: rooms, seeds, --set, duration, jobs."""
    ap = argparse.ArgumentParser(description=description,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+', default=['generated:30-59'])
    ap.add_argument('--seeds', type=seed_list, default=[1])
    ap.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                    help='rudder_controller parameters for every flight')
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--jobs', type=int, default=2)
    scheduler_argument(ap)
    return ap


def flights_of(args):
    """Return the rooms and the controller settings of parsed flight options; print them."""
    rooms = list(room_specs(args.rooms).values())
    control = controller_settings(args.set)
    print(f'{len(rooms)} rooms x seeds {args.seeds}, {args.duration:.0f} s each'
          + (f', {control}' if control else '') + '\n')
    return rooms, control


def main(argv=None):
    """Command-line entry point."""
    ap = flight_arguments(__doc__)
    ap.add_argument('--truth', nargs='+', type=truth_set,
                    default=[(), ('tau',), ('halves', 'yaw'), ('halves', 'tau', 'yaw')],
                    help='truth sets: none, or comma lists of tau, halves, yaw')
    args = ap.parse_args(argv)
    rooms, control = flights_of(args)
    with scheduler_client(args.scheduler) as client:
        rows = table(rooms, args.seeds, args.truth, control, args.duration, args.jobs, client)
    for line in markdown(rows, 'truth', 'cues made true'):
        print(line, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
