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
The batch: any room file, seed ranges, either controller with either engine.

No flight is lost: summary.csv and events.csv grow as flights finish, whatever ends the
batch.
"""

import argparse
import csv
import json

from delfly_avoid.tools import batch, cli
import pytest


def rows(out, name='summary.csv'):
    return list(csv.DictReader(open(out / name)))


def room_file(tmp_path, name, source='plain', filename=None):
    from delfly_avoid.base.paths import config_path
    doc = json.load(open(config_path('rooms', f'{source}.json')))
    doc['name'] = name
    path = tmp_path / 'my' / (filename or f'{name}_file.json')
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(doc))
    return str(path)


def test_seeds_are_a_count_a_range_or_a_list():
    assert cli.seeds('3') == [1, 2, 3] and cli.seeds('9-16') == list(range(9, 17))
    assert cli.seeds('1,4,7') == [1, 4, 7]
    for bad in ('', 'x', '5-', '-3', '0'):
        with pytest.raises(argparse.ArgumentTypeError, match='count N'):
            cli.seeds(bad)
    assert cli.seed_range(range(9, 17)) == '9-16' and cli.seed_range([1, 4]) == '1,4'


@pytest.mark.parametrize('engine', ['nodes', 'inprocess'])
def test_batch_writes_a_summary_csv(tmp_path, engine):
    # through the nodes, a 2 s flight is over before a slow recorder matches unless the
    # simulator's start waits for the recorder (truth_subscribers): closest_m is NaN then
    out = tmp_path / 'batch'
    lab = room_file(tmp_path, 'lab')                  # a room file by path, not a name
    assert batch.main(['--rooms', lab, '--cues', 'both', 'none', '--seeds', '3-4',
                       '--duration', '2', '--jobs', '2', '--engine', engine,
                       '--set', 'controller=paper', '--output', str(out)]) == 0
    got = rows(out)
    assert list(got[0]) == list(batch.SUMMARY_COLUMNS)
    assert sorted((r['room'], r['label'], r['controller'], r['cues'], r['seed'])
                  for r in got) == [('lab', 'none', 'paper', 'none', '3'),
                                    ('lab', 'none', 'paper', 'none', '4'),
                                    ('lab', 'paper', 'paper', 'both', '3'),
                                    ('lab', 'paper', 'paper', 'both', '4')]
    assert all(float(r['duration_s']) == 2.0 and float(r['closest_m']) > 0 for r in got)
    assert all(0.0 <= float(r['turning_fraction']) <= 1.0 and 0.0 < float(r['coverage']) < 1.0
               for r in got)
    assert all(float(r['turning_fraction']) == 0.0 for r in got if r['cues'] == 'none')
    if engine == 'nodes':                             # flight folders by the room's name
        assert sorted(p.name for p in (out / 'flights').iterdir()) == [
            'lab_none_3', 'lab_none_4', 'lab_paper_3', 'lab_paper_4']


def test_two_rooms_with_one_name_are_refused(tmp_path):
    a = room_file(tmp_path, 'twin')
    b = room_file(tmp_path, 'twin', 'office', filename='other.json')
    with pytest.raises(SystemExit, match="both called 'twin'"):
        batch.main(['--rooms', a, b, '--engine', 'inprocess', '--output', str(tmp_path)])
    with pytest.raises(SystemExit, match='no room'):
        batch.main(['--rooms', str(tmp_path / 'missing.json'), '--engine', 'inprocess',
                    '--output', str(tmp_path)])


def test_every_controller_and_rule_are_rows_and_the_table_says_so(tmp_path, capsys):
    out = tmp_path / 'b'
    assert batch.main(['--rooms', 'plain', '--cues', 'both', 'optic_flow', 'none',
                       '--controllers', 'paper', 'adaptive', '--seeds', '1',
                       '--duration', '2', '--engine', 'inprocess', '--output',
                       str(out)]) == 0
    labels = sorted({r['label'] for r in rows(out)})
    assert labels == ['adaptive', 'adaptive, optic_flow', 'none', 'paper',
                      'paper, optic_flow']
    assert len(rows(out)) == 5                  # cues none once, whatever the controller
    table = capsys.readouterr().out
    for label in labels:
        assert f'| plain | {label} |' in table


def _fails_on_seed_2(w):
    if w.seed == 2:
        raise KeyboardInterrupt                 # Ctrl-C in the middle of the batch
    return ORIGINAL(w)


ORIGINAL = batch.fly_job


def test_an_interrupted_batch_keeps_every_flight_flown(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(batch, 'fly_job', _fails_on_seed_2)
    out = tmp_path / 'b'
    assert batch.main(['--rooms', 'plain', '--cues', 'both', '--seeds', '1,2,3',
                       '--duration', '2', '--jobs', '1', '--engine', 'inprocess',
                       '--output', str(out)]) == 130
    got = rows(out)
    assert [r['seed'] for r in got] == ['1']            # flown before the interruption
    assert 'interrupted' in capsys.readouterr().out
    assert json.load(open(out / 'batch.json'))['table'][0]['seeds'] == 1


def test_ctrl_c_stops_the_batch_at_once_and_keeps_every_finished_flight(tmp_path):
    """A terminal's Ctrl-C (SIGINT to the group): queued flights cancelled, running stopped."""
    import os
    import signal
    import subprocess
    import time
    import psutil
    from harness import exe_path, ros_env
    out = tmp_path / 'batch'
    cmd = [exe_path('batch'), '--rooms', 'plain', '--cues', 'both', '--seeds', '1-4',
           '--duration', '4', '--jobs', '1', '--engine', 'nodes', '--output', str(out)]
    log = open(tmp_path / 'batch.log', 'w+')
    # a terminal's foreground job: SIGINT at its default (a background shell ignores it)
    p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=ros_env(),
                         start_new_session=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        end = time.monotonic() + 240
        while time.monotonic() < end and p.poll() is None and not (
                (out / 'summary.csv').exists() and len(rows(out)) >= 1):
            time.sleep(0.1)
        assert p.poll() is None and len(rows(out)) == 1, open(tmp_path / 'batch.log').read()
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)                 # Ctrl-C: the whole group
        p.wait(90)
        took = time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    text = open(tmp_path / 'batch.log').read()
    assert p.returncode == 130, text
    assert took < 45, (took, text)
    assert f'interrupted: {len(rows(out))} of 4 flights finished and are written' in text, text
    assert 'Traceback' not in text, text
    finished = rows(out)
    assert 1 <= len(finished) < 4, finished                       # queued ones not flown
    assert len(json.load(open(out / 'batch.json'))['flights']) == len(finished)
    table = [line for line in text.splitlines() if line.startswith('| plain |')]
    assert len(table) == 1 and table[0].endswith(f'| {len(finished)} |'), text
    # no node process of the stopped flight is left running
    left = [q.info['cmdline'] for q in psutil.process_iter(['cmdline'])
            if any(str(out) in part for part in (q.info['cmdline'] or []))]
    assert not left, left


def _flight(room, family, collisions, label='adaptive', turning=0.2, coverage=0.3):
    return {'room': room, 'family': family, 'label': label, 'flight_time_s': 60.0,
            'collisions': collisions, 'collisions_per_min': float(collisions), 'turns': 10,
            'turning_fraction': turning, 'coverage': coverage, 'closest_approach_m': 0.2}


def test_generated_sets_get_a_row_per_family_with_the_distribution_over_rooms():
    flights = [_flight(f'box_{k}', 'box', c) for k, c in enumerate((0, 0, 1, 3, 0))]
    flights += [_flight('corridor_7', 'corridor', 2), _flight('corridor_9', 'corridor', 4)]
    lines, rows = batch.family_table(flights, ['adaptive'])
    by = {r['family']: r for r in rows}
    assert list(by) == ['box', 'corridor', 'all']
    # box rooms 0, 0, 1, 3, 0 a minute: mean 0.8, median 0, 90th percentile 2.2, worst 3
    assert by['box']['collisions_per_min'] == pytest.approx(0.8)
    assert (by['box']['room_median'], by['box']['room_p90'], by['box']['room_worst']) == \
        pytest.approx((0.0, 2.2, 3.0))
    assert by['all']['rooms'] == 7 and by['all']['collisions_per_min'] == pytest.approx(10 / 7)
    assert lines[2].startswith('| box | adaptive | 5 | 0.80 | 0.00 / 2.20 / 3.00 |')
    # one room per family (the shipped rooms): no family table
    assert batch.family_table([_flight('office', 'office', 1)], ['adaptive']) == ([], [])
    assert batch.family_of('office', 'office') == 'office'
    assert batch.family_of('hall_3', 'generated:3') == 'hall'
    assert batch.family_of('box_3', 'generated:box:3') == 'box'
