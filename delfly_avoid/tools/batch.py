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
Batch mode: many seeded lock-step flights, faster than real time -> a table.

    ros2 run delfly_avoid batch [--rooms office plain bookshelf | my/lab.json ...]
        [--cues both optic_flow appearance none] [--controllers paper adaptive]
        [--seeds 8 | --seeds 9-16] [--duration 60] [--degradation 0.5] [--jobs 2]
        [--engine nodes|inprocess] [--set NAME=VALUE ...] [--output batch_output]

By default it flies every room under the package's controller (``--controllers``) with
each of the four cue selections (``--cues``: ``both``, ``optic_flow``, ``appearance``,
``none`` the pilot alone), seeds 1-5, 60 s each.

By default (``--engine nodes``) every flight runs through the real node processes, the
code users run: ``demo --lockstep``, with delfly_sim publishing /clock and waiting for the
pipeline's answer to every frame, so a seed gives the same flight every time. Each
flight's bag, logs, figure and summary stay under ``OUTPUT/flights/``. ``--engine
inprocess`` flies the same cores without ROS (sim/lockstep.py), several times faster; a
test shows that it gives the same turns as the nodes for the same seed.

``--rooms`` takes built-in names, room files and generated rooms alike
(``generated:20000-20059``: 60 rooms of the test range, every family; see
``sim.generator``); rows and folders carry the room's name, and a set with several
rooms of a family adds a table per family with the median, 90th-percentile and worst
room (families.md). ``--seeds`` is a count N (seeds 1..N) or a range such as 9-16.
``--controllers`` flies each cue selection under each controller (default: the
package's); ``--set`` sets rudder_controller parameters for every flight (``--set
controller=paper`` flies the paper's controller), with either engine.

Results are written as flights finish: summary.csv (one row per flight: room, label,
controller, cues, seed, duration_s, collisions, collisions_per_min, turns_per_min,
turning_fraction, coverage, closest_m, family) and events.csv (one row per started turn: room,
label, seed, t in sim time, direction, the cues that fired and their values) grow row by
row, so an error keeps every flight flown; the table (mean and range over the seeds),
batch.json and one figure per room are made from what is there. Ctrl-C cancels the
queued flights, stops the running ones (and the node processes they started), and
writes the table of every flight that finished (exit code 130).
"""

import contextlib
import csv
import json
import multiprocessing
import os
import random
import shutil
import sys
import time

import numpy as np

from . import cli
from .cli import controller_settings, rooms as room_arg, seed_range, seeds as seeds_arg
from .plot import flight_series, plot_flight
from ..base import params as P
from ..control.config import CUES
from ..runs import FlightJob, fly_job, fly_many, install_worker, rates, WORKER
from ..runs.cluster import scheduler_client
from ..sim import generator, metrics
from ..sim.lockstep import fly
from ..sim.world import SHIPPED_ROOMS

EVENT_COLUMNS = ('room', 'label', 'seed', 't', 'direction', 'cues', 'tau', 'tau_sigma',
                 'yaw_rate', 'entropy', 'tau_left', 'tau_right')
SUMMARY_COLUMNS = ('room', 'label', 'controller', 'cues', 'seed', 'duration_s', 'collisions',
                   'collisions_per_min', 'turns_per_min', 'turning_fraction', 'coverage',
                   'closest_m', 'family')


def _per_minute(summary):
    minutes = max(summary['flight_time_s'], 1e-9) / 60.0
    summary['collisions_per_min'] = round(summary['collisions'] / minutes, 3)
    summary['turns_per_min'] = round(summary['turns'] / minutes, 3)
    return summary


def label(controller, cues):
    """Return a row's name: the controller, and the cues when they are not both."""
    if CUES[cues] is None:
        return 'none'
    return controller if cues == 'both' else f'{controller}, {cues}'


def job_of(room, source, controller, cues, seed, args, control, out):
    """Return one flight of the batch: room (its name, what to load), controller, cues, seed."""
    row = label(controller, cues)
    return FlightJob(room=source, seed=seed, duration=args.duration,
                     control={**control, 'controller': controller},
                     degradation=args.degradation, cues=cues, lens=args.lens, name=room,
                     label=row,
                     folder=os.path.join(out, 'flights',
                                         f'{room}_{row.replace(", ", "_")}_{seed}'),
                     events=True)


def family_of(room, source):
    """Return a room's family: a generated room's (sim.generator), else the room itself."""
    generated = generator.of_spec(source)
    return generated[1] if generated else room


def _worker_domain(counter, base):
    """Give this worker its own ROS_DOMAIN_ID (1-101): concurrent flights never meet."""
    install_worker()
    with counter.get_lock():
        index = counter.value
        counter.value += 1
    os.environ['ROS_DOMAIN_ID'] = str((base - 1 + index) % 101 + 1)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def _one_nodes(w):
    """Fly through the node processes in lock-step (demo --lockstep); return the summary."""
    from . import demo
    from ..sim.system import LOCKSTEP_EPOCH
    opts = demo.options(room=w.room, cues=w.cues, seed=w.seed, duration=w.duration,
                        degradation=w.degradation, lens=w.lens, output=w.folder,
                        lockstep=True,
                        control=w.control, no_video=True)
    errors = []
    for attempt in (1, 2):          # a flight that fails (a process died) is flown again
        shutil.rmtree(w.folder, ignore_errors=True)
        os.makedirs(w.folder)
        try:
            with open(os.path.join(w.folder, 'run.txt'), 'w') as log, \
                    contextlib.redirect_stdout(log):
                s = demo.run(opts)
        except RuntimeError as e:
            if WORKER.interrupted:   # its nodes got the Ctrl-C too: no retry
                raise KeyboardInterrupt from None
            errors.append(f'attempt {attempt}: {e}')
            continue
        s['events'] = [{**e, 't': round(e['stamp'] - LOCKSTEP_EPOCH, 6)} for e in s['events']]
        s['failed_attempts'] = errors
        return _per_minute(s)
    return {'error': errors}


class Results:
    """summary.csv and events.csv, a row at a time as flights finish; the list of them."""

    def __init__(self, out):
        self.flights = []
        self._summary = open(os.path.join(out, 'summary.csv'), 'w', newline='',
                             encoding='utf-8')
        self._events = open(os.path.join(out, 'events.csv'), 'w', newline='',
                            encoding='utf-8')
        self._sw, self._ew = csv.writer(self._summary), csv.writer(self._events)
        self._sw.writerow(SUMMARY_COLUMNS)
        self._ew.writerow(EVENT_COLUMNS)
        self.flush()

    def flush(self):
        """Flush both files to disk."""
        self._summary.flush()
        self._events.flush()

    def add(self, w, s):
        """Record one finished flight (its FlightJob ``w`` and summary ``s``)."""
        controller, family = w.control['controller'], family_of(w.name, w.room)
        s.update(room=w.name, label=w.label, controller=controller, cues=w.cues,
                 seed=w.seed, family=family)
        self.flights.append(s)
        self._sw.writerow([w.name, w.label, controller, w.cues, w.seed, f'{w.duration:g}',
                           s['collisions'], s['collisions_per_min'], s['turns_per_min'],
                           s['turning_fraction'], s['coverage'], s['closest_approach_m'],
                           family])
        for e in s['events']:
            self._ew.writerow([w.name, w.label, w.seed, f'{e["t"]:.6f}',
                               e.get('direction', ''), '+'.join(e['cues'])] +
                              ['' if e.get(k) is None else e[k] for k in EVENT_COLUMNS[6:]])
        self.flush()

    def close(self):
        """Close both files."""
        self._summary.close()
        self._events.close()


def table(flights, rooms, labels):
    """Return the Markdown table rows (the set's rates, the range over seeds), and numbers."""
    lines = ['| room | controller | collisions / min | turns / min | turning fraction | '
             'coverage | closest approach (m, median) | seeds |',
             '|---|---|---|---|---|---|---|---|']
    rows = []
    for room in rooms:
        for name in labels:
            rs = [r for r in flights if r['room'] == room and r['label'] == name]
            if not rs:                  # nothing flown (yet) for this row
                continue
            # the figures of the set (sim.metrics.rates), and the range over the seeds
            r = rates(rs)
            c, t, a = (np.array([f[k] for f in rs], float) for k in (
                'collisions_per_min', 'turns_per_min', 'closest_approach_m'))
            rows.append({'room': room, 'label': name, 'seeds': len(rs), **{
                k: r[k] for k in ('collisions_per_min', 'turns_per_min', 'turning_fraction',
                                  'coverage')}})
            lines.append(f'| {room} | {name} | {r["collisions_per_min"]:.2f} '
                         f'({c.min():.1f}-{c.max():.1f}) | {r["turns_per_min"]:.1f} '
                         f'({t.min():.1f}-{t.max():.1f}) | {r["turning_fraction"]:.3f} | '
                         f'{r["coverage"]:.3f} | {np.median(a):.2f} | {len(rs)} |')
    return lines, rows


def family_table(flights, labels):
    """
    Return the Markdown rows per room family, with the distribution over its rooms.

    For each family (and ``all`` of them, when there are several) and label: the set's
    figures (sim.metrics.rates) and, over the family's rooms, the median, 90th
    percentile and worst room's collisions a minute. Empty when no family has two rooms.
    """
    seen = list(dict.fromkeys(r['family'] for r in flights))
    known = generator.families()
    families = sorted(seen, key=lambda f: (known.index(f) if f in known else len(known),
                                           seen.index(f)))
    many = [f for f in families if len({r['room'] for r in flights if r['family'] == f}) > 1]
    if not many:
        return [], []
    lines = ['| family | controller | rooms | collisions / min | room median / p90 / worst '
             '| turning fraction | coverage | closest (m) |',
             '|---|---|---|---|---|---|---|---|']
    rows = []
    for family in many + (['all'] if len(families) > 1 else []):
        for name in labels:
            rs = [r for r in flights if r['label'] == name and family in ('all', r['family'])]
            if not rs:
                continue
            r = rates(rs)
            per_room = [v['collisions_per_min'] for v in metrics.per_room(rs).values()]
            med, p90, worst = np.median(per_room), np.percentile(per_room, 90), max(per_room)
            rows.append({'family': family, 'label': name, 'rooms': len(per_room),
                         'room_median': med, 'room_p90': p90, 'room_worst': worst,
                         **{k: r[k] for k in ('collisions_per_min', 'turning_fraction',
                                              'coverage', 'closest_m')}})
            lines.append(f'| {family} | {name} | {len(per_room)} | '
                         f'{r["collisions_per_min"]:.2f} | {med:.2f} / {p90:.2f} / '
                         f'{worst:.2f} | {r["turning_fraction"]:.3f} | {r["coverage"]:.3f} | '
                         f'{r["closest_m"]:.2f} |')
    return lines, rows


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('batch', description=__doc__)
    ap.add_argument('--rooms', nargs='+', default=list(SHIPPED_ROOMS),
                    help='built-in rooms or room JSON files (default: the three built-in)')
    cli.cues_argument(ap, many=True)
    ap.add_argument('--controllers', nargs='+', default=None,
                    choices=P.spec('rudder_controller', 'controller').choices,
                    help="each cue selection under each of these controllers (default: --set's or "
                         "the package's)")
    ap.add_argument('--seeds', type=seeds_arg, default=seeds_arg('5'),
                    help='a count N (seeds 1..N) or a range such as 9-16 (default: 1-5)')
    cli.flight_arguments(ap, lens=True)
    ap.add_argument('--jobs', type=cli.positive_int, default=2,
                    help='flights flown at once (processes)')
    cli.scheduler_argument(ap)
    ap.add_argument('--output', default='batch_output')
    ap.add_argument('--engine', default='nodes', choices=('nodes', 'inprocess'),
                    help='nodes: through the node processes in lock-step (default); '
                         'inprocess: the same cores without ROS, faster')
    ap.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                    help='rudder_controller parameters for every flight, e.g. '
                         'controller=paper or paper.entropy_threshold=1.5 (default: the package '
                         'defaults)')
    return ap


def plan_work(args, room_map, controllers, control, out):
    """Return the flights of the batch, one per room, controller, cue selection and seed."""
    work, seen = [], set()
    for room, source in room_map.items():
        for controller in controllers:
            for cues in args.cues:
                for seed in args.seeds:       # cues none: one row, whatever the controller
                    w = job_of(room, source, controller, cues, seed, args, control, out)
                    if (room, w.label, seed) not in seen:
                        seen.add((room, w.label, seed))
                        work.append(w)
    return work


@cli.entry_point('batch')
def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    control = controller_settings(args.set)
    room_map = room_arg(args.rooms)
    controllers = args.controllers or [
        control.get('controller', P.defaults('rudder_controller')['controller'])]
    os.makedirs(args.output, exist_ok=True)
    work = plan_work(args, room_map, controllers, control, os.path.abspath(args.output))
    labels = list(dict.fromkeys(w.label for w in work))
    seeds = seed_range(args.seeds).rstrip(',')
    print(f'{len(work)} flights: rooms {", ".join(room_map)}; seeds {seeds}; rows '
          f'{" / ".join(labels)}; --set {control or "nothing"}', flush=True)
    t0 = time.perf_counter()
    results = Results(args.output)
    try:
        failed, interrupted = fly_work(args, work, results)
    finally:
        results.close()
    return report(args, results.flights, failed, work, labels, room_map, control,
                  time.perf_counter() - t0, interrupted)


def fly_work(args, work, results):
    """
    Fly every flight on a process pool (or a Dask scheduler's workers), recording each.

    Returns
    -------
    failed : list of (FlightJob, list of str)
        The flights that failed, with why.
    interrupted : bool
        True when Ctrl-C stopped the batch (:func:`.flights.fly_many`).

    """
    failed = []

    def record(k, s):
        if 'error' in s:
            failed.append((work[k], s['error']))
        else:
            results.add(work[k], s)

    if args.engine == 'nodes':
        if args.scheduler:
            raise SystemExit('--scheduler flies the inprocess engine: the nodes engine '
                             "runs ROS processes on this machine's loopback")
        base = int(os.environ.get('ROS_DOMAIN_ID') or random.randint(1, 101))
        interrupted = fly_many(_one_nodes, work, record, workers=args.jobs,
                               initializer=_worker_domain,
                               initargs=(multiprocessing.Value('i', 0), base),
                               desc='nodes flights')
    else:
        with scheduler_client(args.scheduler) as client:
            interrupted = fly_many(fly_job, work, record, client=client, workers=args.jobs,
                                   desc='inprocess flights')
    return failed, interrupted


def report(args, flights, failed, work, labels, room_map, control, wall, interrupted):
    """Print the outcome and the table, write batch.json and the figures; return the rc."""
    for w, error in failed:
        print(f'FAILED: {w.name} {w.label} seed {w.seed}: {error}')
    inexact = [r for r in flights if r.get('frames_without_answer')]
    for r in inexact:
        print(f'NOT EXACT: {r["room"]} {r["label"]} seed {r["seed"]}: '
              f'{r["frames_without_answer"]} frames flew on without an answer')
    retried = sum(len(r.get('failed_attempts', [])) for r in flights)
    if retried:
        print(f'{retried} flight(s) flown again after a failed attempt (see batch.json)')
    flown = len(flights) * args.duration
    print(f'{len(flights)} of {len(work)} flights of {args.duration:.0f} s '
          f'({flown / 60:.0f} min flown, engine {args.engine}) in {wall:.0f} s wall time '
          f'with {args.jobs} processes ({flown / max(wall, 1e-9):.1f}x real time)\n')
    lines, rows = table(flights, list(room_map), labels)
    print('\n'.join(lines))
    family_lines, family_rows = family_table(flights, labels)
    if family_lines:
        print('\nper room family (collisions a minute of the median, 90th-percentile and '
              'worst room):\n')
        print('\n'.join(family_lines))
        with open(os.path.join(args.output, 'families.md'), 'w') as f:
            f.write('\n'.join(family_lines) + '\n')
    with open(os.path.join(args.output, 'batch.json'), 'w') as f:
        json.dump({'args': dict(vars(args)), 'set': control,
                   'wall_time_s': round(wall, 1), 'flights': flights, 'table': rows,
                   'families': family_rows},
                  f, indent=1, default=float)
    if not interrupted:
        figures(args, flights, room_map, labels, control)
    if interrupted:
        return 130
    return 1 if failed or inexact else 0


def figures(args, flights, room_map, labels, control):
    """
    One figure per room (of a generated set: its first room of each family).

    The first label (the first controller), the first seed.
    """
    name, seed = labels[0], args.seeds[0]
    drawn = set()
    for room, source in room_map.items():
        family = family_of(room, source)
        if family in drawn:
            continue
        drawn.add(family)
        path = os.path.join(args.output, f'lockstep_{room}.png')
        flown = [r for r in flights if r['room'] == room and r['label'] == name and
                 r['seed'] == seed]
        if not flown:
            continue
        if args.engine == 'nodes':
            w = job_of(room, source, flown[0]['controller'], flown[0]['cues'], seed, args,
                       control, os.path.abspath(args.output))
            figure = os.path.join(w.folder, 'flight.png')
            if os.path.exists(figure):
                shutil.copyfile(figure, path)
        else:
            r = flown[0]
            job = job_of(room, source, r['controller'], r['cues'], seed, args, control,
                         os.path.abspath(args.output))
            flown_with = job.control
            f = fly(job.config)
            s = f.summary()
            plot_flight(f.room, flight_series(f), f.turns, f.collisions, path,
                        title=f'lock-step, {room} room, {name}, seed {seed}: {s["turns"]} '
                              f'turns, {s["collisions"]} collisions', thresholds=flown_with)
        print(f'figure: {path}')


if __name__ == '__main__':
    sys.exit(main())
