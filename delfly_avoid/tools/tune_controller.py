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
Tune the rudder controller in closed loop: an Optuna study over simulated flights.

    tune_controller [--trials 60] [--seeds 8] [--rooms office plain bookshelf]
        [--sample-rooms K] [--duration 60] [--workers 2 | --scheduler tcp://HOST:8786]
        [--seed 0] [--heldout-seeds 9-16] [--heldout-rooms ROOM ...]
        [--output tune_output]

Every trial draws the default policy's parameters (``tuning.space()``) with a seeded
TPE sampler and flies them on the training seeds in every room, in-process
(``sim/lockstep.py``). Over a distribution of rooms, ``--rooms generated:0-199
--sample-rooms 12`` flies each trial on a fresh sample of 12 of those generated rooms
(drawn from the trial's number and ``--seed``), so that no trial is tuned to a few
rooms; generated rooms of the test range (``sim.generator.SPLITS``) are refused here,
they are for reports. ``--heldout-rooms`` (default: ``--rooms``) are the rooms of the
final table, flown on ``--heldout-seeds``. The flights are mapped over a Dask
``distributed.Client``: a ``LocalCluster`` of ``--workers`` processes on this machine
(on 127.0.0.1), or the cluster whose scheduler ``--scheduler`` names. The objective
(``tuning.score``): collisions a minute first, then twice the turning fraction, then
twice the room left unvisited; with ``--against paper``, fig. 6's controller is flown
on the training flights first (of a room sampled, when a trial first flies it), and
every room that turns more than it plus 5 points, or covers less than 0.9 of its
floor, pays ten times the amount missed. ``--trials-at-once K`` asks
K trials before telling any, so a large cluster flies K trials' flights together.

Written as they come, into ``--output``: ``trials.csv`` (one row per finished trial: its
number, score, collisions a minute, turning fraction, coverage and parameters, rewritten
as each trial ends; with ``--storage sqlite:///study.db`` the study itself is kept, and a
second run with the same storage goes on with it); then, also after Ctrl-C,
``tuned_params.yaml`` (a ``/**/rudder_controller`` section for ``--params-file``),
``study.png`` (score per trial and the best so far) and, flown on the held-out seeds
with the best parameters and with the paper's controller side by side,
``heldout.csv`` and the table it prints. Needs the optional extra:
``python3 -m pip install "optuna>=4" "dask[distributed]>=2024.1"``.
"""

import csv
import json
import os
import sys
import time

from . import cli
from .cli import rooms as room_arg, seed_range, seeds as seeds_arg
from ..runs import FlightJob, fly_job, fly_ordered, per_room, rates
from ..runs.cluster import local_client, PIP
from ..sim import generator
from ..sim.world import SHIPPED_ROOMS

# the figures of a set of flights (sim.metrics.rates) a trial keeps, also per room
FIGURES = ('collisions_per_min', 'turning_fraction', 'coverage')
TRIAL_COLUMNS = ('trial', 'score', 'collisions_per_min', 'turning_fraction', 'coverage',
                 'flights', 'seconds')


def need_extra():
    """Import optuna and distributed, or exit with the one command that brings them."""
    try:
        import distributed  # noqa: F401
        import optuna  # noqa: F401
    except ImportError as e:
        raise SystemExit(f'tune_controller needs Optuna and Dask distributed ({e}).\n'
                         f'Install them with:  {PIP}') from None


def client_for(args):
    """Return a distributed.Client: the given scheduler's, or a LocalCluster's on 127.0.0.1."""
    from distributed import Client
    if args.scheduler:
        return Client(args.scheduler, timeout='30s')
    return local_client(args.workers)


def params_yaml(params, comment):
    """Return a params file with one /**/rudder_controller section."""
    lines = [f'# {line}' for line in comment.splitlines()]
    lines += ['/**/rudder_controller:', '  ros__parameters:']
    for k, v in sorted(params.items()):
        lines.append(f'    {k}: {json.dumps(v)}')
    return '\n'.join(lines) + '\n'


def plot_study(rows, path):
    """Draw each trial's score and the best so far; return the path."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    x = [r['trial'] for r in rows]
    y = [r['score'] for r in rows]
    best = [min(y[:k + 1]) for k in range(len(y))]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(x, y, 'o', ms=4, color='0.6', label='trial')
    ax.plot(x, best, '-', color='C0', label='best so far')
    ax.set_xlabel('trial')
    ax.set_ylabel('score (collisions/min + 2 turning + 2 (1 - coverage))')
    ax.legend(loc='upper right')
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def make_study(args):
    """
    Create the seeded TPE study (or load it from --storage, to go on with it).

    A new study's first trial is the package's default controller (tuning.start_values),
    so that the tuned one is never worse than it on the training flights.
    """
    import warnings
    import optuna
    from . import tuning
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    with warnings.catch_warnings():        # multivariate TPE is marked experimental
        warnings.simplefilter('ignore', optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.TPESampler(seed=args.seed, multivariate=True)
    study = optuna.create_study(direction='minimize', sampler=sampler,
                                study_name=args.study_name, storage=args.storage,
                                load_if_exists=bool(args.storage))
    if not study.trials and not args.no_start:
        study.enqueue_trial(tuning.start_values())
    return study


def trial_rows(study):
    """Return one dict per finished trial, from the study (its user attributes)."""
    import optuna
    rows = []
    for t in study.get_trials(states=(optuna.trial.TrialState.COMPLETE,)):
        rows.append({'trial': t.number, 'score': t.value, **t.user_attrs,
                     'params': t.params})
    return rows


def write_trials(study, path):
    """Write trials.csv: every finished trial, its figures (also per room), its parameters."""
    from . import tuning
    names = list(tuning.space())
    rows = trial_rows(study)
    rooms = sorted({k for r in rows for k in r if ':' in k})
    columns = TRIAL_COLUMNS + tuple(rooms)
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(columns + tuple(names))
        for r in rows:
            w.writerow([f'{r.get(c):.6g}' if isinstance(r.get(c), float) else r.get(c, '')
                        for c in columns] + [r['params'].get(n, '') for n in names])
    return rows


def fly_jobs(client, jobs, bar=None):
    """
    Fly the jobs on the client; return their summaries in job order, whatever order they end.

    Ctrl-C (KeyboardInterrupt) stops the flights and goes on up to the study.
    """
    return fly_ordered(fly_job, jobs, client=client, progress=bar)


def reference(args, client, study, rooms=None):
    """
    Return the floors of the score: fig. 6's turning and coverage on the training flights.

    Flown once per room (``rooms``: names of args.room_map, default all), when a trial
    first flies it, and kept with the study (a study that goes on from its storage
    reuses them); None with ``--against none``.
    """
    from . import tuning
    if args.against == 'none':
        return None
    kept = dict(study.user_attrs.get('floors', {}))
    todo = [r for r in (rooms or list(args.room_map)) if r not in kept]
    if todo:
        jobs = [FlightJob(args.room_map[room], seed, args.duration, {'controller': 'paper'},
                          args.degradation) for room in todo for seed in args.seeds]
        floors = tuning.reference_floors(fly_jobs(client, jobs))
        kept.update({r: list(v) for r, v in floors.items()})
        study.set_user_attr('floors', kept)
        print('against fig. 6 on the training flights: ' + ', '.join(
            f'{r} turning {t:.3f}, coverage {c:.3f}' for r, (t, c) in floors.items()),
            flush=True)
    return {r: tuple(v) for r, v in kept.items()}


def rooms_of_trial(args, number):
    """Return the names of the rooms trial ``number`` flies: all, or its seeded sample."""
    names = list(args.room_map)
    if not args.sample_rooms or args.sample_rooms >= len(names):
        return names
    import random
    return sorted(random.Random(f'{args.seed}:{number}').sample(names, args.sample_rooms),
                  key=names.index)


def group_of(args, room):
    """Return the column group of a room in trials.csv: its family when sampling, else it."""
    generated = generator.of_spec(args.room_map[room]) if args.sample_rooms else None
    return generated[1] if generated else room


def run_study(args, client, study, flights_bar=None):
    """Run args.trials more trials; trials.csv is rewritten as each one ends."""
    from . import tuning
    path = os.path.join(args.output, 'trials.csv')
    done = 0
    while done < args.trials:
        batch = [study.ask() for _ in range(min(args.trials_at_once, args.trials - done))]
        params = [tuning.suggest(trial) for trial in batch]
        flown = [rooms_of_trial(args, trial.number) for trial in batch]
        floors = reference(args, client, study, sorted({r for f in flown for r in f}))
        jobs, owner = [], []
        for k, p in enumerate(params):
            for room in flown[k]:
                for seed in args.seeds:
                    jobs.append(FlightJob(args.room_map[room], seed, args.duration, p,
                                          args.degradation))
                    owner.append(k)
        t0 = time.perf_counter()
        done_flights = fly_jobs(client, jobs, flights_bar)
        # in flight order, whatever order they finished in: the same sums every run
        results = [[s for s, o in zip(done_flights, owner) if o == k]
                   for k in range(len(batch))]
        for trial, res in zip(batch, results):
            groups = dict.fromkeys(group_of(args, s['room']) for s in res)
            for group in [None, *groups]:      # all flights, then per room (or family)
                r = rates([s for s in res if group is None or
                           group_of(args, s['room']) == group])
                for key in FIGURES:
                    trial.set_user_attr(key if group is None else f'{group}:{key}', r[key])
            trial.set_user_attr('flights', len(res))
            trial.set_user_attr('seconds', time.perf_counter() - t0)
            study.tell(trial, tuning.score(res, args.turning_weight, args.coverage_weight,
                                           floors))
            done += 1
            write_trials(study, path)
            if flights_bar is not None:
                flights_bar.set_postfix_str(
                    f'trial {done}/{args.trials}, best {study.best_value:.3f}')


def heldout(args, client, params):
    """Fly ``params`` and the paper's controller on the held-out seeds; return the rows."""
    rows = []
    for label, control in (('paper', {'controller': 'paper'}), ('tuned', params)):
        jobs = [FlightJob(room, seed, args.duration, control, args.degradation)
                for room in args.heldout_map.values() for seed in args.heldout_seeds]
        for name, r in per_room(fly_jobs(client, jobs)).items():
            rows.append({'room': name, 'controller': label,
                         **{k: r[k] for k in ('collisions_per_min', 'turns_per_min',
                                              'turning_fraction', 'coverage', 'closest_m')},
                         'seeds': seed_range(args.heldout_seeds)})
    return rows


def print_heldout(table):
    """Print the held-out rows as a Markdown table."""
    print('| room | controller | collisions / min | turns / min | turning fraction '
          '| coverage | closest (m) |')
    print('|---|---|---|---|---|---|---|')
    for r in table:
        print(f'| {r["room"]} | {r["controller"]} | {r["collisions_per_min"]:.2f} | '
              f'{r["turns_per_min"]:.1f} | {r["turning_fraction"]:.3f} | '
              f'{r["coverage"]:.3f} | {r["closest_m"]:.2f} |')


def parser():
    """Return the argument parser."""
    ap = cli.ArgumentParser('tune_controller', description=__doc__)
    ap.add_argument('--trials', type=cli.positive_int, default=60)
    ap.add_argument('--trials-at-once', type=cli.positive_int, default=1,
                    help='trials asked before any is told (their flights run together)')
    ap.add_argument('--seeds', type=seeds_arg, default=seeds_arg('8'),
                    help='training seeds: a count N (1..N) or a range such as 1-8')
    ap.add_argument('--heldout-seeds', type=seeds_arg, default=seeds_arg('9-16'),
                    help='seeds the tuning never sees, for the final table')
    ap.add_argument('--no-heldout', action='store_true', help='skip the held-out table')
    ap.add_argument('--rooms', nargs='+', default=list(SHIPPED_ROOMS),
                    help='built-in rooms, room JSON files or generated rooms '
                         '(generated:0-199; never of the test range)')
    ap.add_argument('--sample-rooms', type=cli.non_negative_int, default=0, metavar='K',
                    help='each trial flies a fresh seeded sample of K of the rooms '
                         '(default 0: every room)')
    ap.add_argument('--heldout-rooms', nargs='+', default=None,
                    help='the rooms of the held-out table (default: --rooms)')
    cli.flight_arguments(ap)
    ap.add_argument('--workers', type=cli.positive_int, default=2,
                    help='LocalCluster worker processes')
    ap.add_argument('--scheduler', default='', help='an existing Dask scheduler, e.g. '
                    'tcp://HOST:8786 (default: a LocalCluster on 127.0.0.1)')
    ap.add_argument('--seed', type=cli.non_negative_int, default=0,
                    help='seed of the TPE sampler')
    ap.add_argument('--against', default='none', choices=('paper', 'none'),
                    help="paper: fly fig. 6's controller on the training flights first, and "
                         'penalise every room that turns more than it plus 5 points or covers '
                         'less than 0.9 of it (default none: collisions first, then turning '
                         'and coverage)')
    ap.add_argument('--turning-weight', type=cli.non_negative_float, default=2.0)
    ap.add_argument('--coverage-weight', type=cli.non_negative_float, default=2.0)
    ap.add_argument('--storage', default=None,
                    help='an Optuna storage URL (e.g. sqlite:///study.db) to keep the study')
    ap.add_argument('--study-name', default='delfly_avoid')
    ap.add_argument('--no-start', action='store_true',
                    help="do not make the package's defaults the first trial")
    ap.add_argument('--output', default='tune_output')
    return ap


def room_sets(args):
    """Set args.room_map and args.heldout_map; refuse rooms of the test range to tune on."""
    args.room_map = room_arg(args.rooms)
    args.heldout_map = room_arg(args.heldout_rooms) if args.heldout_rooms else args.room_map
    tested = [r for r, spec in args.room_map.items() if generator.in_test_range(spec)]
    if tested:
        raise SystemExit(f'--rooms: {", ".join(tested[:3])} are of the generated test range '
                         f'{generator.SPLITS["test"]}, which no choice is made on: tune on '
                         'the training range, report on the test range (--heldout-rooms)')


@cli.entry_point('tune_controller')
def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    need_extra()
    from tqdm import tqdm
    from . import tuning
    room_sets(args)
    overlap = sorted(set(args.seeds) & set(args.heldout_seeds))
    shared = set(args.room_map.values()) & set(args.heldout_map.values())
    if overlap and shared and not args.no_heldout:
        raise SystemExit(f'--seeds and --heldout-seeds share {overlap} in the rooms both '
                         'fly: held-out flights must be flights the tuning never saw (other '
                         'seeds, or other --heldout-rooms)')
    os.makedirs(args.output, exist_ok=True)
    per_trial = len(rooms_of_trial(args, 0))
    n = args.trials * per_trial * len(args.seeds)
    print(f'{args.trials} trials x {per_trial} rooms x {len(args.seeds)} seeds '
          f'({seed_range(args.seeds)}) x {args.duration:g} s = {n} flights', flush=True)
    study = make_study(args)
    interrupted = False
    with client_for(args) as client:
        print(f'Dask: {client.scheduler_info()["address"]}, '
              f'{len(client.scheduler_info()["workers"])} workers', flush=True)
        try:
            with tqdm(total=n, unit='flight', desc='study') as bar:
                run_study(args, client, study, bar)
        except KeyboardInterrupt:
            interrupted = True
            print('\ninterrupted: the results are those of the trials that finished')
        rows = write_trials(study, os.path.join(args.output, 'trials.csv'))
        if not rows:
            raise SystemExit('no trial finished')
        best = min(rows, key=lambda r: r['score'])
        params = tuning.controller_params(study.best_params)
        comment = (f'tune_controller: best of {len(rows)} trials (trial {best["trial"]}, '
                   f'score {best["score"]:.4f})\non seeds {seed_range(args.seeds)} in '
                   f'{" ".join(args.rooms)}'
                   f'{f" (samples of {args.sample_rooms})" if args.sample_rooms else ""}, '
                   f'{args.duration:g} s flights')
        with open(os.path.join(args.output, 'tuned_params.yaml'), 'w') as f:
            f.write(params_yaml(params, comment))
        plot_study(rows, os.path.join(args.output, 'study.png'))
        print(f'best trial {best["trial"]}: score {best["score"]:.4f}, '
              f'{best["collisions_per_min"]:.2f} collisions/min, turning '
              f'{best["turning_fraction"]:.3f}, coverage {best["coverage"]:.3f}')
        print(json.dumps(params, indent=1))
        if not (args.no_heldout or interrupted):
            table = heldout(args, client, params)
            path = os.path.join(args.output, 'heldout.csv')
            with open(path, 'w', newline='', encoding='utf-8') as f:
                w = csv.DictWriter(f, fieldnames=list(table[0]))
                w.writeheader()
                w.writerows(table)
            print(f'\nheld-out seeds {seed_range(args.heldout_seeds)}:\n')
            print_heldout(table)
    print(f'output: {args.output}/ trials.csv, tuned_params.yaml, study.png'
          + ('' if args.no_heldout or interrupted else ', heldout.csv'))
    return 130 if interrupted else 0


if __name__ == '__main__':
    sys.exit(main())
