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

from ..cli import rooms as room_specs, seeds as seed_list
from ...runs import FlightJob, fly_job
from ...sim.oracle import OracleFlight, ORACLES


def fly(room, seed, oracle, duration=60.0, **kw):
    """
    Fly one seeded flight under an oracle; return its summary and measures.

    Parameters
    ----------
    room : str
        The room's name, file or generated spec.
    seed : int
        The vehicle's seed (start pose, drafts), as in every flight of that seed.
    oracle : Oracle
        The pilot.
    duration : float
        Flight time (s).
    **kw
        More :class:`~delfly_avoid.runs.FlightJob` fields.

    Returns
    -------
    dict
        ``fly_job``'s summary (collisions, turns, turning fraction, coverage, ...) and
        measures (metres flown, circling share).

    """
    return fly_job(FlightJob(room, seed, duration, pilot=OracleFlight(oracle), **kw))


def table(rooms, seeds, oracles=None, duration=60.0):
    """Return one row per oracle: collisions a minute (mean, p90 and worst room), etc."""
    rows = []
    for label, oracle in (oracles or ORACLES).items():
        per_room, turning, coverage = [], [], []
        for room in rooms:
            flights = [fly(room, s, oracle, duration) for s in seeds]
            per_room.append(np.mean([f['collisions'] / (duration / 60.0) for f in flights]))
            turning += [f['turning_fraction'] for f in flights]
            coverage += [f['coverage'] for f in flights]
        rows.append({'oracle': label, 'collisions_per_min': float(np.mean(per_room)),
                     'p90_room': float(np.percentile(per_room, 90)),
                     'worst_room': float(np.max(per_room)),
                     'turning_fraction': float(np.mean(turning)),
                     'coverage': float(np.mean(coverage))})
    return rows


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
    for line in markdown(table(rooms, args.seeds, oracles, args.duration), 'oracle'):
        print(line, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
