# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Batch mode: many seeded lock-step flights, faster than real time -> a table.

    python -m delfly_avoid.tools.batch [--rooms office plain bookshelf]
        [--rules paper optic_flow appearance none] [--seeds 5] [--duration 60]
        [--degradation 0.5] [--jobs 2] [--engine nodes|inprocess] [--output batch_output]

By default (``--engine nodes``) every flight runs through the real node processes, the
code users run: ``demo --lockstep``, with delfly_sim publishing /clock and waiting for the
pipeline's answer to every frame, so a seed gives the same flight every time. Each
flight's bag, logs, figure and summary stay under ``OUTPUT/flights/``. ``--engine
inprocess`` flies the same cores without ROS (sim/lockstep.py), several times faster; a
test shows that it gives the same turns as the nodes for the same seed.

Prints a Markdown table of collisions per minute and turns per minute (mean and range
over the seeds) for each room and rule, and writes batch.json, summary.csv (one row per
flight: room, rule, seed, duration_s, collisions, collisions_per_min, turns_per_min,
closest_m), events.csv (one row per started turn: room, rule, seed, t in sim time, the
cues that fired and their values) and one figure per room (the paper rule, seed 1).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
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
from tqdm import tqdm

from .plot import flight_series, plot_flight
from .. import params as P
from ..sim.lockstep import FlightConfig, fly, RULES

EVENT_COLUMNS = ('room', 'rule', 'seed', 't', 'cues', 'tau', 'tau_sigma', 'yaw_rate',
                 'entropy')


def _per_minute(summary):
    minutes = max(summary['flight_time_s'], 1e-9) / 60.0
    summary['collisions_per_min'] = round(summary['collisions'] / minutes, 3)
    summary['turns_per_min'] = round(summary['turns'] / minutes, 3)
    return summary


def _one_inprocess(args):
    room, rule, seed, duration, degradation, control, _out = args
    f = fly(FlightConfig(room=room, rule=rule, seed=seed, duration=duration,
                         degradation=degradation, control=control))
    s = f.summary()
    s['events'] = [{**e, 't': e['stamp']} for e in f.turns]   # sim time from 0
    return s


def _worker_domain(counter, base):
    """Give this worker its own ROS_DOMAIN_ID (1-101): concurrent flights never meet."""
    with counter.get_lock():
        index = counter.value
        counter.value += 1
    os.environ['ROS_DOMAIN_ID'] = str((base - 1 + index) % 101 + 1)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def _one_nodes(args):
    """Fly through the node processes in lock-step (demo --lockstep); return the summary."""
    from . import demo
    from ..nodes.delfly_sim import LOCKSTEP_EPOCH
    room, rule, seed, duration, degradation, control, out = args
    folder = os.path.join(out, 'flights', f'{room}_{rule}_{seed}')
    opts = demo.parser().parse_args([
        '--room', room, '--rule', rule, '--seed', str(seed), '--duration', str(duration),
        '--degradation', str(degradation), '--output', folder, '--lockstep'])
    errors = []
    for attempt in (1, 2):          # a flight that fails (a process died) is flown again
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        try:
            with open(os.path.join(folder, 'run.txt'), 'w') as log, \
                    contextlib.redirect_stdout(log):
                s = demo.run(opts)
        except RuntimeError as e:
            errors.append(f'attempt {attempt}: {e}')
            continue
        s['events'] = [{**e, 't': round(e['stamp'] - LOCKSTEP_EPOCH, 6)} for e in s['events']]
        s['failed_attempts'] = errors
        return _per_minute(s)
    return {'room': room, 'rule': rule, 'seed': seed, 'error': errors}


def write_events(path, results):
    """Write events.csv: one row per started turn (EVENT_COLUMNS), in sim time."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(EVENT_COLUMNS)
        for r in results:
            for e in r['events']:
                w.writerow([r['room'], r['rule'], r['seed'], f'{e["t"]:.6f}',
                            '+'.join(e['cues'])] +
                           ['' if e.get(k) is None else e[k]
                            for k in ('tau', 'tau_sigma', 'yaw_rate', 'entropy')])
    return path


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
    ap.add_argument('--engine', default='nodes', choices=('nodes', 'inprocess'),
                    help='nodes: through the node processes in lock-step (default); '
                         'inprocess: the same cores without ROS, faster')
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
    if control and args.engine == 'nodes':
        raise SystemExit('--set needs --engine inprocess (the node flights take the '
                         "installed package's parameters)")
    out = os.path.abspath(args.output)
    work = [(room, rule, seed, args.duration, args.degradation, control, out)
            for room in args.rooms for rule in args.rules for seed in range(1, args.seeds + 1)]
    th = {k: v for k, v in {**P.defaults('rudder_controller'), **control}.items()
          if k in ('tau_max', 'tau_sigma_max', 'entropy_threshold')}
    print(f'thresholds: {th}', flush=True)
    t0 = time.perf_counter()
    if args.engine == 'nodes':
        base = int(os.environ.get('ROS_DOMAIN_ID') or random.randint(1, 101))
        pool = ProcessPoolExecutor(max_workers=args.jobs, initializer=_worker_domain,
                                   initargs=(multiprocessing.Value('i', 0), base))
        one = _one_nodes
    else:
        pool = ProcessPoolExecutor(max_workers=args.jobs)
        one = _one_inprocess
    with pool:
        results = list(tqdm(pool.map(one, work), total=len(work), unit='flight',
                            desc=f'{args.engine} flights'))
    wall = time.perf_counter() - t0
    failed = [r for r in results if 'error' in r]
    results = [r for r in results if 'error' not in r]
    for r in failed:
        print(f'FAILED: {r["room"]} {r["rule"]} seed {r["seed"]}: {r["error"]}')
    inexact = [r for r in results if r.get('frames_without_answer')]
    for r in inexact:
        print(f'NOT EXACT: {r["room"]} {r["rule"]} seed {r["seed"]}: '
              f'{r["frames_without_answer"]} frames flew on without an answer')
    retried = sum(len(r.get('failed_attempts', [])) for r in results)
    if retried:
        print(f'{retried} flight(s) flown again after a failed attempt (see batch.json)')
    flown = len(work) * args.duration
    print(f'{len(work)} flights of {args.duration:.0f} s ({flown / 60:.0f} min flown, '
          f'engine {args.engine}) in {wall:.0f} s wall time with {args.jobs} processes '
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
        json.dump({'args': vars(args), 'wall_time_s': round(wall, 1), 'flights': results,
                   'table': table}, f, indent=1, default=float)
    write_summary(os.path.join(args.output, 'summary.csv'), results, args.duration)
    write_events(os.path.join(args.output, 'events.csv'), results)
    for room in args.rooms:                      # one figure per room: the paper rule, seed 1
        path = os.path.join(args.output, f'lockstep_{room}.png')
        if args.engine == 'nodes':
            flown_fig = os.path.join(out, 'flights', f'{room}_paper_1', 'flight.png')
            if not os.path.exists(flown_fig):
                continue
            shutil.copyfile(flown_fig, path)
        else:
            f = fly(FlightConfig(room=room, rule='paper', seed=1, duration=args.duration,
                                 degradation=args.degradation, control=control))
            s = f.summary()
            plot_flight(f.room, flight_series(f), f.turns, f.collisions, path,
                        title=f'lock-step, {room} room, paper rule, seed 1: {s["turns"]} '
                              f'turns, {s["collisions"]} collisions')
        print(f'figure: {path}')
    return 1 if failed or inexact else 0


if __name__ == '__main__':
    sys.exit(main())
