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
Benchmark the in-process engine: flights of 60 s a minute, and where a flight's time goes.

    python3 -m delfly_avoid.tools.bench.sim [--processes 2] [--rooms generated:30-37]
        [--seeds 1] [--duration 60] [--controllers paper adaptive] [--against REV]
        [--rounds 3]

For each controller it flies the rooms x seeds on ``--processes`` processes and prints
the flights of 60 s flown per minute of wall time (the same number as the real-time
factor of all the processes together). With
``--against REV`` it measures a checkout of that commit the same way, alternating with
this tree round by round (``--rounds``), so that both sides see the same machine: the
flights are timed by one driver (:data:`DRIVER`, which uses only ``FlightConfig`` and
``fly``), run on each side's own package source and config files. It then flies one
flight per controller in this process with every stage timed (render, degradation,
appearance, optic flow, control, vehicle; the rest is the loop and the rows) and prints
each stage's share. The figures are measured here, never asserted by the tests.
"""

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from ..cli import rooms as room_specs, seeds as seed_list

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__)))))

# the timing driver, the same for every side of a comparison: it imports the package of
# the folder it runs in (cwd first on sys.path), flies the items on a process pool
DRIVER = r"""
import json, sys, time
from concurrent.futures import ProcessPoolExecutor
from delfly_avoid.sim.lockstep import FlightConfig, fly

def one(item):
    room, seed, duration, controller = item
    fly(FlightConfig(room=room, seed=seed, duration=duration,
                     control={'controller': controller}))
    return duration

items, processes = json.loads(sys.argv[1]), int(sys.argv[2])
t0 = time.perf_counter()
with ProcessPoolExecutor(processes) as pool:
    flown = sum(pool.map(one, items))
print(json.dumps({'wall_s': time.perf_counter() - t0, 'flown_s': flown}))
"""

# stage -> (module, class, method): what the stage shares time
STAGES = {
    'render': ('delfly_avoid.sim.camera', 'Camera', 'render'),
    'degradation': ('delfly_avoid.sim.camera', 'Degradation', 'apply'),
    'appearance': ('delfly_avoid.vision.textons', 'TextonEntropy', 'appearance'),
    'optic flow': ('delfly_avoid.vision.optic_flow', 'OpticFlow', 'update'),
    'control': ('delfly_avoid.control.controller', 'RudderController', 'step'),
    'vehicle': ('delfly_avoid.sim.vehicle', 'Vehicle', 'step'),
}


def measure(root, items, processes):
    """Return (wall s, flown s) of the driver flying ``items`` with the package at ``root``."""
    env = dict(os.environ)
    # each side's own config files: no installed share directory in the way
    env['AMENT_PREFIX_PATH'] = sys.prefix
    env['PYTHONPATH'] = root
    env['OPENCV_FOR_THREADS_NUM'] = env.get('OPENCV_FOR_THREADS_NUM', '1')
    done = subprocess.run([sys.executable, '-c', DRIVER, json.dumps(items), str(processes)],
                          cwd=root, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f'the driver failed in {root}:\n{done.stderr[-2000:]}')
    out = json.loads(done.stdout.strip().splitlines()[-1])
    return out['wall_s'], out['flown_s']


@contextlib.contextmanager
def checkout(rev):
    """Yield a folder with commit ``rev`` of this repository checked out (removed after)."""
    folder = tempfile.mkdtemp(prefix='delfly_bench_sim_')
    subprocess.run(['git', '-C', ROOT, 'worktree', 'add', '--detach', folder, rev],
                   check=True, capture_output=True)
    try:
        yield folder
    finally:
        subprocess.run(['git', '-C', ROOT, 'worktree', 'remove', '--force', folder],
                       check=False, capture_output=True)


@contextlib.contextmanager
def timed_stages():
    """Time every stage's method in this process; yield {stage: seconds}."""
    import importlib
    spent = dict.fromkeys(STAGES, 0.0)
    saved = []
    for name, (module, cls, method) in STAGES.items():
        owner = getattr(importlib.import_module(module), cls)
        original = getattr(owner, method)

        def timed(*args, _original=original, _name=name, **kwargs):
            t0 = time.perf_counter()
            try:
                return _original(*args, **kwargs)
            finally:
                spent[_name] += time.perf_counter() - t0
        saved.append((owner, method, original))
        setattr(owner, method, timed)
    try:
        yield spent
    finally:
        for owner, method, original in saved:
            setattr(owner, method, original)


def stage_shares(room, seed, duration, controller):
    """Return ({stage: share of the flight's wall time}, wall s) of one in-process flight."""
    from ...sim.lockstep import FlightConfig, fly
    fly(FlightConfig(room=room, seed=seed, duration=1.0))       # the room's textures, built
    with timed_stages() as spent:
        t0 = time.perf_counter()
        fly(FlightConfig(room=room, seed=seed, duration=duration,
                         control={'controller': controller}))
        wall = time.perf_counter() - t0
    shares = {name: s / wall for name, s in spent.items()}
    shares['rest'] = max(0.0, 1.0 - sum(shares.values()))
    return shares, wall


def parser():
    """Return the argument parser."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--processes', type=int, default=2)
    ap.add_argument('--rooms', nargs='+', default=['generated:30-37'],
                    help='rooms, as every tool takes them (default: 8 generated training '
                         'rooms)')
    ap.add_argument('--seeds', type=seed_list, default=seed_list('1'))
    ap.add_argument('--duration', type=float, default=60.0, help='s of each flight')
    ap.add_argument('--controllers', nargs='+', default=['paper', 'adaptive'])
    ap.add_argument('--against', metavar='REV', help='a commit to measure beside this tree')
    ap.add_argument('--rounds', type=int, default=3, help='alternating rounds (--against)')
    return ap


def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    rooms = list(room_specs(args.rooms).values())
    print(f'{len(rooms) * len(args.seeds)} flights of {args.duration:g} s per controller '
          f'on {args.processes} processes ({", ".join(args.rooms)}, seeds '
          f'{",".join(map(str, args.seeds))})', flush=True)
    with contextlib.ExitStack() as stack:
        sides = {'this tree': ROOT}
        if args.against:
            sides = {args.against: stack.enter_context(checkout(args.against)), **sides}
        rates = {(side, c): [] for side in sides for c in args.controllers}
        for r in range(args.rounds if args.against else 1):
            for c in args.controllers:
                items = [(room, seed, args.duration, c) for room in rooms
                         for seed in args.seeds]
                for side, root in sides.items():
                    wall, flown = measure(root, items, args.processes)
                    rates[side, c].append((flown / 60.0) / (wall / 60.0))
                    print(f'  round {r + 1}: {side:<12} {c:<9} {rates[side, c][-1]:6.2f} '
                          'flights of 60 s a minute', flush=True)
    print('\n| side | controller | flights of 60 s a minute (median, min-max) |')
    print('|---|---|---|')
    for (side, c), got in rates.items():
        g = np.array(got)
        print(f'| {side} | {c} | {np.median(g):.2f} ({g.min():.2f}-{g.max():.2f}) |')
    if args.against:
        for c in args.controllers:
            ratio = np.median(rates['this tree', c]) / np.median(rates[args.against, c])
            print(f'{c}: this tree flies {ratio:.2f}x the flights a minute of {args.against}')
    print('\nwhere the time of one flight goes (this tree, one process):')
    names = list(STAGES) + ['rest']
    print('| controller | ' + ' | '.join(names) + ' | wall s |')
    print('|---|' + '---|' * (len(names) + 1))
    for c in args.controllers:
        shares, wall = stage_shares(rooms[0], args.seeds[0], min(args.duration, 20.0), c)
        print(f'| {c} | ' + ' | '.join(f'{100 * shares[n]:.0f} %' for n in names) +
              f' | {wall:.2f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
