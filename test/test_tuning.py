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
tune_controller: the objective, and seeded studies on a LocalCluster and a scheduler.

The studies are tiny (3 trials of 2 three-second flights); what they show is that the
study is repeatable for a seed, that it runs the same through an existing Dask scheduler
on 127.0.0.1, and that its files are written.
"""

import csv
import math
import os
import socket
import subprocess
import sys
import time

from delfly_avoid.tools import tuning
import pytest
import yaml

pytest.importorskip('optuna')
pytest.importorskip('distributed')


def flight(collisions=0, turning=0.0, coverage=0.5, seconds=60.0, turns=0, closest=0.5):
    return {'flight_time_s': seconds, 'collisions': collisions, 'turning_fraction': turning,
            'coverage': coverage, 'turns': turns, 'closest_approach_m': closest}


def test_the_rates_of_flights_are_counts_over_their_time_and_means():
    from delfly_avoid.sim.metrics import per_room, rates
    got = rates([flight(collisions=1, turns=3, turning=0.2, coverage=0.4, closest=0.3),
                 flight(collisions=2, turns=6, turning=0.4, coverage=0.2, seconds=120.0,
                        closest=0.1)])
    assert got == pytest.approx({'collisions_per_min': 1.0, 'turns_per_min': 3.0,
                                 'turning_fraction': 0.3, 'coverage': 0.3, 'closest_m': 0.1,
                                 'flights': 2})
    rooms = per_room([{**flight(collisions=1), 'room': 'b'}, {**flight(), 'room': 'a'}])
    assert list(rooms) == ['b', 'a'] and rooms['b']['collisions_per_min'] == 1.0
    assert math.isnan(rates([])['closest_m']) and rates([])['flights'] == 0


def test_the_objective_ranks_a_circling_flight_below_one_that_flies_straight():
    straight = flight(turning=0.0, coverage=0.3)          # collision-free, straight
    circling = flight(turning=1.0, coverage=0.05)         # collision-free, never stops
    paperlike = flight(collisions=1, turning=0.27, coverage=0.46)
    assert tuning.score([circling]) > tuning.score([straight])
    # a controller that turns all the time loses even to one that hits a wall a minute
    assert tuning.score([circling]) > tuning.score([paperlike])
    # collisions first: one a minute costs more than any turning difference of 0.25
    assert tuning.score([flight(collisions=1, turning=0.3)]) > \
        tuning.score([flight(turning=0.55)])
    # a minute is a minute: the rate is over the flights' time
    assert tuning.score([flight(collisions=1), flight()]) == pytest.approx(
        tuning.score([flight(collisions=1, seconds=120.0)]))


def test_the_searched_space_gives_valid_controller_parameters():
    from delfly_avoid.base import params as P
    optuna = pytest.importorskip('optuna')
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=3))
    for _ in range(20):
        trial = study.ask()
        params = tuning.suggest(trial)
        assert params['adaptive.turn_max_s'] >= params['adaptive.turn_min_s']
        for name, value in params.items():
            assert P.validate(P.spec('rudder_controller', name), value) is None, (name, value)
        study.tell(trial, 0.0)


def tune(tmp_path, name, *extra):
    from delfly_avoid.tools import tune_controller
    out = tmp_path / name
    assert tune_controller.main(['--trials', '3', '--seeds', '2', '--rooms', 'plain',
                                 '--duration', '3', '--seed', '5', '--heldout-seeds', '3-3',
                                 '--output', str(out), *extra]) == 0
    doc = yaml.safe_load(open(out / 'tuned_params.yaml'))
    rows = list(csv.DictReader(open(out / 'trials.csv')))
    return doc['/**/rudder_controller']['ros__parameters'], rows, out


def test_a_seeded_study_on_a_local_cluster_is_repeatable(tmp_path):
    best1, rows1, out = tune(tmp_path, 'a', '--workers', '2')
    best2, rows2, _ = tune(tmp_path, 'b', '--workers', '2')
    assert best1 == best2 and best1['controller'] == 'adaptive'
    assert [r['score'] for r in rows1] == [r['score'] for r in rows2] and len(rows1) == 3
    assert all(int(r['flights']) == 2 for r in rows1)
    assert min(float(r['score']) for r in rows1) == pytest.approx(
        min(float(r['score']) for r in rows2))
    for name in ('study.png', 'heldout.csv'):
        assert (out / name).stat().st_size > 0, name
    held = list(csv.DictReader(open(out / 'heldout.csv')))
    assert [(r['room'], r['controller'], r['seeds']) for r in held] == [
        ('plain', 'paper', '3,'), ('plain', 'tuned', '3,')]


def _free_port():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def _wait_for_port(port, proc, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if proc.poll() is not None:
            return False
        with socket.socket() as s:
            if s.connect_ex(('127.0.0.1', port)) == 0:
                return True
        time.sleep(0.2)
    return False


def test_the_same_study_through_a_dask_scheduler_on_127_0_0_1(tmp_path):
    """--scheduler: an existing cluster (here a scheduler and a worker on loopback)."""
    port = _free_port()
    dask = [sys.executable, '-m', 'distributed.cli.dask_scheduler']
    env = dict(os.environ)
    scheduler = subprocess.Popen(dask + ['--host', '127.0.0.1', '--port', str(port),
                                         '--no-dashboard', '--dashboard-address',
                                         '127.0.0.1:0'], env=env,
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        assert _wait_for_port(port, scheduler), 'the dask scheduler did not start'
        worker = subprocess.Popen(
            [sys.executable, '-m', 'distributed.cli.dask_worker', f'tcp://127.0.0.1:{port}',
             '--host', '127.0.0.1', '--nthreads', '1', '--nworkers', '2', '--no-dashboard',
             '--dashboard-address', '127.0.0.1:0'],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        best, rows, _ = tune(tmp_path, 'remote', '--scheduler', f'tcp://127.0.0.1:{port}')
        local, local_rows, _ = tune(tmp_path, 'local', '--workers', '2')
        assert best == local and [r['score'] for r in rows] == [r['score'] for r in local_rows]
    finally:
        for p in (worker, scheduler):
            if p is not None:
                p.terminate()
                try:
                    p.wait(20)
                except subprocess.TimeoutExpired:
                    p.kill()


def test_without_the_extra_the_tuner_names_the_pip_command(monkeypatch):
    from delfly_avoid.tools import tune_controller
    monkeypatch.setitem(sys.modules, 'optuna', None)          # import optuna fails
    with pytest.raises(SystemExit, match='pip install "optuna'):
        tune_controller.main(['--trials', '1'])


def test_held_out_seeds_must_be_unseen(tmp_path):
    from delfly_avoid.tools import tune_controller
    with pytest.raises(SystemExit, match='share'):
        tune_controller.main(['--seeds', '1-8', '--heldout-seeds', '8-9',
                              '--output', str(tmp_path)])


def test_the_floors_make_a_room_that_turns_more_than_the_reference_pay():
    ref = [{**flight(turning=0.3, coverage=0.4), 'room': 'a'},
           {**flight(turning=0.4, coverage=0.3), 'room': 'b'}]
    floors = tuning.reference_floors(ref)
    assert floors == {'a': (0.3, 0.4), 'b': (0.4, 0.3)}
    within = [{**flight(turning=0.34, coverage=0.37), 'room': 'a'},
              {**flight(turning=0.44, coverage=0.28), 'room': 'b'}]
    assert tuning.score(within, floors=floors) == pytest.approx(tuning.score(within))
    beyond = [{**flight(turning=0.40, coverage=0.40), 'room': 'a'},     # 0.05 over
              {**flight(turning=0.40, coverage=0.20), 'room': 'b'}]     # 0.07 under
    assert tuning.score(beyond, floors=floors) == pytest.approx(
        tuning.score(beyond) + tuning.FLOOR_WEIGHT * (0.05 + 0.07))


def test_a_study_over_generated_rooms_flies_a_fresh_sample_each_trial(tmp_path):
    from argparse import Namespace
    from delfly_avoid.tools import cli, tune_controller
    _, rows, out = tune(tmp_path, 'generated', '--workers', '2', '--rooms', 'generated:0-9',
                        '--sample-rooms', '2', '--heldout-rooms', 'generated:20000-20001',
                        '--seeds', '1', '--heldout-seeds', '1')   # other rooms: seed 1 again
    args = Namespace(room_map=cli.rooms(['generated:0-9']), sample_rooms=2, seed=5)
    samples = [tune_controller.rooms_of_trial(args, int(r['trial'])) for r in rows]
    assert len(rows) == 3 and len({tuple(s) for s in samples}) > 1, samples
    assert all(int(r['flights']) == 2 for r in rows)             # 2 rooms x 1 seed
    for r, sample in zip(rows, samples):                         # per family, its sample's
        families = {name.split('_')[0] for name in sample}
        filled = {k.split(':')[0] for k, v in r.items() if k.endswith(':coverage') and v}
        assert filled == families, (filled, sample)
    held = list(csv.DictReader(open(out / 'heldout.csv')))
    assert [(h['room'], h['controller']) for h in held] == [
        ('box_20000', 'paper'), ('corridor_20001', 'paper'),
        ('box_20000', 'tuned'), ('corridor_20001', 'tuned')]


def test_a_trial_is_held_to_the_floors_of_the_rooms_it_flew():
    floors = {'a': (0.3, 0.4), 'b': (0.4, 0.3)}
    only_a = [{**flight(turning=0.3, coverage=0.4), 'room': 'a'}]
    assert tuning.floor_misses(only_a, floors) == 0.0
    assert tuning.floor_misses([{**flight(turning=0.45, coverage=0.4), 'room': 'a'}],
                               floors) == pytest.approx(0.1)
