# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Batch mode: many seeded lock-step flights (no ROS, faster than real time) -> a table.

    python -m delfly_avoid.tools.batch [--rooms office plain bookshelf]
        [--rules paper optic_flow appearance none] [--seeds 5] [--duration 60]
        [--degradation 0.5] [--jobs 2] [--output batch_output]

Prints a Markdown table of collisions per minute and turns per minute (mean and range
over the seeds) for each room and rule, and writes batch.json, summary.csv (one row per
flight: room, rule, seed, duration_s, collisions, collisions_per_min, turns_per_min,
closest_m) and one figure per room.
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
import csv
import json
import os
import sys
import time

import numpy as np

from .plot import flight_series, plot_flight
from .. import params as P
from ..sim.lockstep import FlightConfig, fly, RULES


def _one(args):
    room, rule, seed, duration, degradation, control = args
    f = fly(FlightConfig(room=room, rule=rule, seed=seed, duration=duration,
                         degradation=degradation, control=control))
    return f.summary()


SUMMARY_COLUMNS = ('room', 'rule', 'seed', 'duration_s', 'collisions', 'collisions_per_min',
                   'turns_per_min', 'closest_m')


def write_summary(path, results, duration):
    """Write summary.csv: one row per flight (SUMMARY_COLUMNS), for scripts."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(SUMMARY_COLUMNS)
        for r in results:
            w.writerow([r['room'], r['rule'], r['seed'], f'{duration:g}', r['collisions'],
                        r['collisions_per_min'], r['turns_per_min'], r['closest_approach_m']])
    return path


def main(argv=None):
    """Command-line entry point."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+', default=['office', 'plain', 'bookshelf'])
    ap.add_argument('--rules', nargs='+', default=['paper', 'optic_flow', 'appearance', 'none'],
                    choices=sorted(RULES))
    ap.add_argument('--seeds', type=int, default=5)
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--degradation', type=float, default=0.5)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--output', default='batch_output')
    ap.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                    help='rudder_controller parameters for every flight, e.g. '
                         'entropy_threshold=1.5 (default: the package defaults)')
    args = ap.parse_args(argv)
    os.makedirs(args.output, exist_ok=True)
    control = {}
    for item in args.set:
        name, _, value = item.partition('=')
        spec = P.spec('rudder_controller', name)
        control[name] = spec.kind(value) if spec.kind is not list else json.loads(value)
        reason = P.validate(spec, control[name])
        if reason:
            raise SystemExit(f'--set: {reason}')
    work = [(room, rule, seed, args.duration, args.degradation, control)
            for room in args.rooms for rule in args.rules for seed in range(1, args.seeds + 1)]
    th = {k: v for k, v in {**P.defaults('rudder_controller'), **control}.items()
          if k in ('tau_max', 'tau_sigma_max', 'entropy_threshold')}
    print(f'thresholds: {th}', flush=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(_one, work))
    wall = time.perf_counter() - t0
    flown = len(work) * args.duration
    print(f'{len(work)} flights of {args.duration:.0f} s ({flown / 60:.0f} min flown) in '
          f'{wall:.0f} s wall time with {args.jobs} processes '
          f'({flown / wall:.1f}x real time)\n')
    print('| room | rule | collisions / min | turns / min | closest approach (m) |')
    print('|---|---|---|---|---|')
    table = []
    for room in args.rooms:
        for rule in args.rules:
            rs = [r for r in results if r['room'] == room and r['rule'] == rule]
            c = np.array([r['collisions_per_min'] for r in rs])
            t = np.array([r['turns_per_min'] for r in rs])
            a = np.array([r['closest_approach_m'] for r in rs])
            table.append({'room': room, 'rule': rule, 'collisions_per_min': c.mean(),
                          'turns_per_min': t.mean(), 'seeds': len(rs)})
            print(f'| {room} | {rule} | {c.mean():.2f} ({c.min():.1f}-{c.max():.1f}) | '
                  f'{t.mean():.1f} ({t.min():.1f}-{t.max():.1f}) | {np.median(a):.2f} |')
    with open(os.path.join(args.output, 'batch.json'), 'w') as f:
        json.dump({'args': vars(args), 'flights': results, 'table': table}, f, indent=1)
    write_summary(os.path.join(args.output, 'summary.csv'), results, args.duration)
    for room in args.rooms:                      # one figure per room: the paper rule, seed 1
        f = fly(FlightConfig(room=room, rule='paper', seed=1, duration=args.duration,
                             degradation=args.degradation, control=control))
        s = f.summary()
        path = os.path.join(args.output, f'lockstep_{room}.png')
        plot_flight(f.room, flight_series(f), f.turns, f.collisions, path,
                    title=f'lock-step, {room} room, paper rule, seed 1: {s["turns"]} turns, '
                          f'{s["collisions"]} collisions')
        print(f'figure: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
