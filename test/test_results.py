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
docs/results.md is made from the recorded flights (tools/results.py), so it cannot drift.

* The page is what ``results write`` makes of ``docs/results/*.json`` and the template.
* The tables' figures are the flights': known flights give known rows.
* Each study's recorded command is the one its flights are flown with, and every
  recorded flight carries what the tables read.
"""

import json

from delfly_avoid.tools import results as R
import pytest


def test_the_page_is_what_the_recorded_flights_give():
    with open(R.PAGE, encoding='utf-8') as f:
        assert f.read() == R.render(), \
            'docs/results.md differs: python3 -m delfly_avoid.tools.results write'
    assert R.main(['write', '--check']) == 0


@pytest.mark.parametrize('name', list(R.STUDIES))
def test_each_record_is_its_studys_flights(name):
    record = R.load(name)
    assert record['command'] == R.command(R.STUDIES[name])
    assert record['flights'] and all(set(R.KEPT) <= set(f) for f in record['flights'])
    rooms = {f['room'] for f in record['flights']}
    labels = {f['label'] for f in record['flights']}
    # every room of the study under every row, once a seed
    keys = {(f['room'], f['label'], f['seed']) for f in record['flights']}
    assert len(keys) == len(record['flights'])
    seeds = {f['seed'] for f in record['flights']}
    assert len(keys) == len(rooms) * len(labels) * len(seeds)


def flight(room, label, collisions, distance, family='box', seed=1, **kw):
    return {'room': room, 'label': label, 'controller': label.split(',')[0], 'cues': 'both',
            'seed': seed, 'family': family, 'flight_time_s': 60.0, 'collisions': collisions,
            'turns': 10, 'turning_fraction': kw.get('turning', 0.25),
            'coverage': kw.get('coverage', 0.4), 'closest_approach_m': kw.get('closest', 0.5),
            'distance_m': distance, 'circling_fraction': kw.get('circling', 0.0)}


def test_known_flights_give_known_rows():
    flights = [flight('a', 'paper', 2, 60.0, seed=1), flight('a', 'paper', 0, 60.0, seed=2),
               flight('a', 'adaptive', 1, 60.0, seed=1, circling=0.5),
               flight('a', 'adaptive', 0, 60.0, seed=2, circling=0.1),
               flight('a', 'none', 10, 30.0, seed=1), flight('a', 'none', 10, 30.0, seed=2)]
    lines = R.room_table(flights)
    # fig. 6 first, the pilot alone last; 2 collisions in 2 min = 1.00 a minute
    assert lines[2] == '| a | paper | 2 | 1.00 (0-2) | - | 60 | 0.250 | 0.400 | 0.000 | 0.50 |'
    assert lines[3] == '| a | adaptive | 2 | 0.50 (0-1) | 0.50x | 120 | 0.250 | 0.400 | ' \
                       '0.300 | 0.50 |'
    assert lines[4].startswith('| a | none | 2 | 10.00 (10-10) | - | 3 |')
    assert lines[5].startswith('| all | paper | 2 | 1.00 (0-2) |')
    no_hit = R.room_table([flight('b', 'paper', 0, 50.0)])
    assert '| none hit |' in no_hit[2]


def test_families_give_the_spread_of_their_rooms():
    flights = [flight(f'r{k}', label, c, 40.0, family=fam)
               for k, (fam, label, c) in enumerate([
                   ('box', 'paper', 1), ('box', 'paper', 3), ('hall', 'paper', 5),
                   ('box', 'adaptive', 0), ('box', 'adaptive', 1), ('hall', 'adaptive', 2)])]
    lines = R.family_table(flights)
    box_paper = lines[2]
    # rooms 1 and 3 a minute: median 2, p90 2.8, worst 3; 4 collisions over 80 m
    assert box_paper == '| box | paper | 2 | 2.00 | - | 2.00 / 2.80 / 3.00 | 20 | 0.250 | ' \
                        '0.400 | 0.000 |'
    assert lines[3].startswith('| box | adaptive | 2 | 0.50 | 0.25x |')
    assert lines[-1].startswith('| all | adaptive | 3 | 1.00 | 0.33x | 1.00 /')


def test_an_oracle_row_holds_every_family(tmp_path):
    flights = [flight(f'r{k}', 'o', c, 30.0, family=fam)
               for k, (fam, c) in enumerate([('box', 0), ('corridor', 2)])]
    lines = R.oracle_table(flights)
    assert lines[0].startswith('| oracle | collisions / min | box | corridor |')
    assert lines[2] == '| o | 1.00 | 0.00 | 2.00 | 1.80 / 2.00 | 30 | 0.250 | 0.400 | 0.000 |'
    # a recorded study renders with its commands and its size
    record = {'study': 'oracles', 'command': R.command(R.STUDIES['oracles']), 'commit': '',
              'date': '2026-01-01', 'flights': flights}
    (tmp_path / 'oracles.json').write_text(R.dumps(record))
    assert R.load('oracles', str(tmp_path))['flights'] == flights      # compact, read back
    assert len(json.loads((tmp_path / 'oracles.json').read_text())['labels']) == 1
    block = R.table('oracles', str(tmp_path))
    assert block.startswith('```\npython3 -m delfly_avoid.tools.bench.oracle --rooms')
    assert '(2 flights, 2 min flown; recorded 2026-01-01' in block


@pytest.mark.parametrize('name', ['moving_map', 'wide_lens'])
def test_a_recorded_flight_flies_again_under_its_studys_command(name):
    """One adaptive flight of a study with settings of its own (--set, --lens), flown again."""
    from delfly_avoid.runs import FlightJob, fly_job
    from delfly_avoid.tools.cli import controller_settings
    study, record = R.STUDIES[name], R.load(name)
    args = list(study.args)
    settings = args[args.index('--set') + 1:] if '--set' in args else []
    lens = args[args.index('--lens') + 1] if '--lens' in args else 'delfly'
    want = next(f for f in record['flights']
                if f['room'] == 'aisles_20003' and f['controller'] == 'adaptive')
    control = {'controller': 'adaptive', **controller_settings(settings)}
    got = fly_job(FlightJob('generated:aisles:20003', want['seed'], 60.0, control,
                            cues=want['cues'], lens=lens))
    for key in ('collisions', 'turns', 'turning_fraction', 'coverage', 'closest_approach_m',
                'distance_m', 'circling_fraction', 'flight_time_s'):
        assert got[key] == want[key], key


def test_a_small_study_flown_on_a_local_dask_cluster_records_what_processes_record(tmp_path):
    """The same record from `results fly --scheduler` on a LocalCluster (127.0.0.1)."""
    pytest.importorskip('distributed')
    from delfly_avoid.runs.cluster import local_client
    study = R.Study('tiny', ('--rooms', 'office', 'plain', '--seeds', '1', '--duration', '4',
                             '--cues', 'both', '--controllers', 'paper', 'adaptive'), 'room')
    (tmp_path / 'p').mkdir()
    (tmp_path / 'd').mkdir()
    on_processes = R.fly(study, jobs=2, folder=str(tmp_path / 'p'))
    client = local_client(2)
    try:
        on_dask = R.fly(study, folder=str(tmp_path / 'd'), scheduler=client.scheduler.address)
    finally:
        client.close()
        client.cluster.close()
    assert len(on_dask['flights']) == 4
    assert on_dask['flights'] == on_processes['flights']
    assert R.load('tiny', str(tmp_path / 'd'))['flights'] == on_processes['flights']
