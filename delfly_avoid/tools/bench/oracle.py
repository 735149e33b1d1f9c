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
What perfect perception reaches: the package's vehicle flown on the simulator's truth.

    python3 -m delfly_avoid.tools.bench.oracle [--rooms generated:30-89] [--seeds 1]
        [--duration 60] [--seen-s 3 6 10 20]

Each oracle (:data:`delfly_avoid.sim.oracle.ORACLES`: when it detects, which side it
takes, how it turns, all on the truth) flies as every flight does, through the flight
library (:class:`delfly_avoid.runs.FlightJob` with an oracle as its pilot, the lock-step
loop of :mod:`delfly_avoid.sim.lockstep`): the same vehicle model, drafts, start poses and
collision rule.

It prints, per oracle, collisions a minute (mean over the flights, 90th-percentile and
worst room), turning fraction and coverage: a bound on what a controller of that form
can reach with cues that were never wrong. The camera sees +-30.65 deg (61.3 deg
horizontal field of view): ``look_deg`` 30 is the most a side judged from the image of
the moment can know, 60 needs what was seen before: the last two take it from what the
view saw (``seen_s``), held in the room (the most a map of the view can hold) or at its
heading. Nothing is asserted here; the figures are in docs/results.md.
"""

import argparse
from dataclasses import replace
import sys

import numpy as np

from ..cli import rooms as room_specs, scheduler_argument, seeds as seed_list
from ...runs import fly_oracle, fly_ordered, oracle_jobs
from ...runs.cluster import scheduler_client
from ...sim.oracle import ORACLES


def table(rooms, seeds, oracles=None, duration=60.0, jobs=2, client=None):
    """
    Return one row per oracle: collisions a minute (mean, p90 and worst room), etc.

    Parameters
    ----------
    rooms : list of str
        Room specs.
    seeds : list of int
        The seeds flown in every room.
    oracles : dict, optional
        {label: Oracle} (default: :data:`~delfly_avoid.sim.oracle.ORACLES`).
    duration : float
        Each flight's time (s).
    jobs : int
        Local processes.
    client : distributed.Client, optional
        Fly on a Dask cluster's workers instead.

    Returns
    -------
    list of dict
        A row per oracle.

    """
    oracles = oracles or ORACLES
    flown = fly_ordered(fly_oracle, oracle_jobs(rooms, seeds, duration, oracles),
                        client=client, workers=jobs)
    rows = []
    for label in oracles:
        per_room, turning, coverage = [], [], []
        for room in rooms:
            flights = [f for f, spec in zip(flown, _specs(rooms, seeds, oracles))
                       if f['label'] == label and spec == room]
            per_room.append(np.mean([f['collisions'] / (duration / 60.0) for f in flights]))
            turning += [f['turning_fraction'] for f in flights]
            coverage += [f['coverage'] for f in flights]
        rows.append({'oracle': label, 'collisions_per_min': float(np.mean(per_room)),
                     'p90_room': float(np.percentile(per_room, 90)),
                     'worst_room': float(np.max(per_room)),
                     'turning_fraction': float(np.mean(turning)),
                     'coverage': float(np.mean(coverage))})
    return rows


def _specs(rooms, seeds, oracles):
    """Return each job's room spec, in :func:`~delfly_avoid.runs.oracle_jobs`' order."""
    return [spec for spec in rooms for _seed in seeds for _label in oracles]


def markdown(rows, label, title=None):
    """Return the lines of a Markdown table of ``rows`` (:func:`table`'s), by ``label``."""
    lines = [f'| {title or label} | collisions / min | p90 room | worst room | turning | '
             'coverage |', '|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r[label]} | {r["collisions_per_min"]:.2f} | {r["p90_room"]:.2f} | '
                     f'{r["worst_room"]:.2f} | {r["turning_fraction"]:.3f} | '
                     f'{r["coverage"]:.3f} |')
    return lines


def parser():
    """Return the command line's options (the results' oracle study reads them too)."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+', default=['generated:30-89'])
    ap.add_argument('--seeds', type=seed_list, default=[1])
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--seen-s', type=float, nargs='+', default=None, metavar='S',
                    help='fly the oracles that take the side from what was seen with each '
                    'of these keeps (s) instead of their own')
    ap.add_argument('--jobs', type=int, default=2, help='flights flown at once (processes)')
    scheduler_argument(ap)
    return ap


def with_keeps(keeps, oracles=None):
    """Return the oracles, each one that keeps what was seen once per keep (s) of ``keeps``."""
    out = {}
    for label, oracle in (oracles or ORACLES).items():
        if oracle.seen_s > 0 and keeps:
            out.update({f'{label} [{s:g} s]': replace(oracle, seen_s=s) for s in keeps})
        else:
            out[label] = oracle
    return out


def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    rooms = list(room_specs(args.rooms).values())
    print(f'{len(rooms)} rooms x seeds {args.seeds}, {args.duration:.0f} s each\n')
    oracles = with_keeps(args.seen_s)
    with scheduler_client(args.scheduler) as client:
        rows = table(rooms, args.seeds, oracles, args.duration, args.jobs, client)
    for line in markdown(rows, 'oracle'):
        print(line, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
