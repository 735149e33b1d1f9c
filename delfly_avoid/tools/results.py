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
docs/results.md, made from the flights: fly the studies, write the page.

    python3 -m delfly_avoid.tools.results fly [STUDY ...] [--jobs 2]
    python3 -m delfly_avoid.tools.results write [--check]

Each study (:data:`STUDIES`) is a batch of in-process flights (``batch --engine
inprocess``, its command printed above its table). ``fly`` flies the studies named (all
by default) and keeps every flight's summary in ``docs/results/STUDY.json``, with the
command, the commit and the date; ``write`` fills the tables of
``docs/results/template.md`` from those files into ``docs/results.md``, so the page says
what the recorded flights did and cannot drift from them (``--check``: exit 1 when the
page is not what the files give; a test runs it). The prose of the page lives in the
template and names no figure that a table does not hold.
"""

import argparse
from dataclasses import dataclass
import datetime
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile

import numpy as np

from .cli import scheduler_argument
from ..base.jsonfiles import write_text_atomic
from ..runs import fly_oracle, fly_ordered, oracle_jobs
from ..runs.cluster import scheduler_client
from ..sim import generator
from ..sim.metrics import per_room, rates
from ..sim.oracle import ORACLES

# the source tree this module is in (a developer's checkout), else the directory it runs in
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
if not os.path.isdir(os.path.join(ROOT, 'docs', 'results')):
    ROOT = os.getcwd()
FOLDER = os.path.join(ROOT, 'docs', 'results')
TEMPLATE = os.path.join(FOLDER, 'template.md')
PAGE = os.path.join(ROOT, 'docs', 'results.md')
# what a recorded flight keeps of its summary (batch's, with Flight.measures)
KEPT = ('room', 'label', 'controller', 'cues', 'seed', 'family', 'flight_time_s',
        'collisions', 'turns', 'turning_fraction', 'coverage', 'closest_approach_m',
        'distance_m', 'circling_fraction')


@dataclass(frozen=True)
class Study:
    """One table of the page: the batch that flies it and how its rows are grouped."""

    name: str
    args: tuple              # the flying tool's arguments (batch's: engine, output added)
    by: str                  # 'room' (a row per room and label), 'family', or 'oracle'
    tool: str = 'batch'      # 'batch', or 'oracle' (tools/bench/oracle.py)


# the test range: the short form's 60 rooms (12 a family), and 12 of each building family
TEST_RANGE = ('generated:20000-20059', *(f'generated:{f}:20000-20011' for f in
                                         ('island', 'aisles', 'doorway', 'plainroom')))
STUDIES = {s.name: s for s in (
    Study('heldout', ('--rooms', 'office', 'plain', 'bookshelf', '--seeds', '9-16',
                      '--cues', 'both', 'optic_flow', 'none',
                      '--controllers', 'paper', 'adaptive'), 'room'),
    Study('test_range', ('--rooms', *TEST_RANGE, '--seeds', '1',
                         '--cues', 'both', '--controllers', 'paper', 'adaptive'), 'family'),
    Study('oracles', ('--rooms', *TEST_RANGE, '--seeds', '1'), 'oracle', tool='oracle'),
    Study('wide_lens', ('--rooms', *TEST_RANGE, '--seeds', '1', '--cues', 'both',
                        '--controllers', 'paper', 'adaptive', '--lens', 'wide'), 'family'),
    Study('moving_map', ('--rooms', *TEST_RANGE, '--seeds', '1', '--cues', 'both',
                         '--controllers', 'paper', 'adaptive', '--set',
                         'adaptive.side_rule=map', 'adaptive.map.moving=true'), 'family'),
)}


def command(study):
    """Return the command that flies a study's flights, as a user types it."""
    if study.tool == 'oracle':
        return shlex.join(['python3', '-m', 'delfly_avoid.tools.bench.oracle', *study.args])
    return shlex.join(['ros2', 'run', 'delfly_avoid', 'batch', '--engine', 'inprocess',
                       *study.args])


def _commit():
    """Return HEAD's short hash, with ``-dirty`` when the tree has changes ('' outside git)."""
    def git(*args):
        return subprocess.run(['git', *args], cwd=ROOT, text=True, capture_output=True,
                              timeout=10).stdout.strip()
    try:
        head = git('rev-parse', '--short', 'HEAD')
        return head + ('-dirty' if head and git('status', '--porcelain') else '')
    except (OSError, subprocess.SubprocessError):
        return ''


def _fly_batch(study, jobs, scheduler=''):
    from . import batch
    with tempfile.TemporaryDirectory() as out:
        rc = batch.main([*study.args, '--engine', 'inprocess', '--jobs', str(jobs),
                         '--output', out] + (['--scheduler', scheduler] if scheduler else []))
        with open(os.path.join(out, 'batch.json')) as f:
            flown = json.load(f)['flights']
    if rc != 0:
        raise RuntimeError(f'batch ended with {rc}: {study.name} not recorded')
    return flown


def _fly_oracles(study, jobs, client=None):
    """Fly the oracles of a study (its --rooms, --seeds, --duration) through the flight library."""
    from tqdm import tqdm
    from .cli import rooms, seeds
    ap = argparse.ArgumentParser(prog='oracles')
    ap.add_argument('--rooms', nargs='+', required=True)
    ap.add_argument('--seeds', type=seeds, default=[1])
    ap.add_argument('--duration', type=float, default=60.0)
    args = ap.parse_args(study.args)
    work = oracle_jobs(list(rooms(args.rooms).values()), args.seeds, args.duration)
    with tqdm(total=len(work), desc='oracle flights', unit='flight') as bar:
        return fly_ordered(fly_oracle, work, client=client, workers=jobs, progress=bar)


def fly(study, jobs=2, folder=FOLDER, scheduler=''):
    """
    Fly a study and record its flights in ``folder/NAME.json``; return the record.

    Parameters
    ----------
    study : Study
        What to fly.
    jobs : int
        Local processes.
    folder : str
        Where the record goes.
    scheduler : str
        A Dask scheduler's address to fly on its workers instead ('' = local processes).

    Returns
    -------
    dict
        The record.

    """
    if study.tool == 'oracle':
        with scheduler_client(scheduler) as client:
            flown = _fly_oracles(study, jobs, client)
    else:
        flown = _fly_batch(study, jobs, scheduler)
    record = {'study': study.name, 'command': command(study), 'commit': _commit(),
              'date': datetime.date.today().isoformat(),
              'flights': sorted(({k: f[k] for k in KEPT if k in f} for f in flown),
                                key=_order)}
    write_text_atomic(os.path.join(folder, f'{study.name}.json'), dumps(record))
    return record


def _order(flight):
    """Return a flight's place in a record: by room, row and seed (not as they finished)."""
    return flight['room'], flight['label'], flight['seed']


def dumps(record):
    """
    Return a study's record as compact JSON: the columns once, one flight a line.

    ``columns`` names each flight's values in order and ``labels`` the rows' labels, which
    a flight gives by index; a diff still shows the flights that changed. :func:`load`
    reads it back as a dict a flight.
    """
    flights = record['flights']
    head = {k: v for k, v in record.items() if k != 'flights'}
    first = [k for k in ('room', 'label', 'seed') if any(k in f for f in flights)]
    columns = first + sorted({k for f in flights for k in f} - set(first))
    labels = list(dict.fromkeys(f['label'] for f in flights if 'label' in f))
    head.update(columns=columns, labels=labels)
    rows = [json.dumps([labels.index(f[k]) if k == 'label' and k in f else f.get(k)
                        for k in columns]) for f in flights]
    return (json.dumps(head, indent=1)[:-2] + ',\n "flights": [\n  ' +
            ',\n  '.join(rows) + '\n ]\n}\n')


def loads(text):
    """Return a record from :func:`dumps`' text: each flight a dict again (None = absent)."""
    record = json.loads(text)
    columns, labels = record.pop('columns', None), record.pop('labels', None)
    if columns is not None:
        record['flights'] = [
            {k: (labels[v] if k == 'label' else v) for k, v in zip(columns, row)
             if v is not None} for row in record['flights']]
    return record


def load(name, folder=FOLDER):
    """Return a study's recorded flights (``fly``'s file)."""
    with open(os.path.join(folder, f'{name}.json'), encoding='utf-8') as f:
        return loads(f.read())


def _fmt(value, digits=2):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return '-'
    if math.isinf(value):
        return 'none hit'
    return f'{value:.{digits}f}'


def _labels(flights):
    """Return the rows' labels: fig. 6's first, then the others, the pilot alone last."""
    labels = list(dict.fromkeys(f['label'] for f in flights))
    return sorted(labels, key=lambda x: (x == 'none', not x.startswith('paper'),
                                         labels.index(x)))


def _paper_label(label):
    """Return fig. 6's row for the same cues as ``label`` ('' for fig. 6 itself)."""
    head, _, cues = label.partition(', ')
    if head in ('paper', 'none'):
        return ''
    return 'paper' + (f', {cues}' if cues else '')


def _families(flights):
    """Return the families flown, in the generator's order (others after them)."""
    seen = list(dict.fromkeys(f['family'] for f in flights))
    known = generator.families()
    return sorted(seen, key=lambda f: known.index(f) if f in known else len(known))


def _groups(flights, key, groups):
    """
    Yield each group (and ``all``) and label with its flights, their rates and x fig. 6.

    ``key`` is the flight field the groups are of ('room', 'family'); x fig. 6 is the
    rate over fig. 6's on the same group and cues ('' for fig. 6 and the pilot alone).
    """
    for group in groups + ['all']:
        mine = [f for f in flights if group in ('all', f[key])]
        for label in _labels(flights):
            rs = [f for f in mine if f['label'] == label]
            if not rs:
                continue
            r, paper = rates(rs), [f for f in mine if f['label'] == _paper_label(label)]
            ratio = '-'
            if paper:
                p = rates(paper)['collisions_per_min']
                ratio = f'{r["collisions_per_min"] / p:.2f}x' if p > 0 else '-'
            yield group, label, rs, r, ratio


def _tail(r):
    """Return the columns every table ends with: m between collisions ... circling."""
    return (f'{_fmt(r.get("m_per_collision"), 0)} | {r["turning_fraction"]:.3f} | '
            f'{r["coverage"]:.3f} | {_fmt(r.get("circling_fraction"), 3)}')


def room_table(flights):
    """Return the Markdown lines of a study flown per room: a row per room and label."""
    lines = ['| room | controller | flights | collisions / min (range) | x fig. 6 | '
             'm between collisions | turning | coverage | circling | closest (m, median) |',
             '|---|---|---|---|---|---|---|---|---|---|']
    rooms = list(dict.fromkeys(f['room'] for f in flights))
    for room, label, rs, r, ratio in _groups(flights, 'room', rooms):
        c = [f['collisions'] * 60.0 / max(f['flight_time_s'], 1e-9) for f in rs]
        closest = np.median([f['closest_approach_m'] for f in rs])
        lines.append(f'| {room} | {label} | {len(rs)} | {_fmt(r["collisions_per_min"])} '
                     f'({min(c):.0f}-{max(c):.0f}) | {ratio} | {_tail(r)} | {closest:.2f} |')
    return lines


def family_table(flights):
    """Return the Markdown lines of a study flown per room family, with its rooms' spread."""
    lines = ['| family | controller | rooms | collisions / min | x fig. 6 | room median / '
             'p90 / worst | m between collisions | turning | coverage | circling |',
             '|---|---|---|---|---|---|---|---|---|---|']
    for family, label, rs, r, ratio in _groups(flights, 'family', _families(flights)):
        rooms = [v['collisions_per_min'] for v in per_room(rs).values()]
        lines.append(f'| {family} | {label} | {len(rooms)} | '
                     f'{_fmt(r["collisions_per_min"])} | {ratio} | {np.median(rooms):.2f} / '
                     f'{np.percentile(rooms, 90):.2f} / {max(rooms):.2f} | {_tail(r)} |')
    return lines


def oracle_table(flights):
    """Return the Markdown lines of an oracle study: a row per oracle, a column per family."""
    families = _families(flights)
    lines = ['| oracle | collisions / min | ' + ' | '.join(families) + ' | room p90 / worst | '
             'm between collisions | turning | coverage | circling |',
             '|---|---|' + '---|' * len(families) + '---|---|---|---|---|']
    known = list(ORACLES)
    labels = sorted(dict.fromkeys(f['label'] for f in flights),
                    key=lambda x: known.index(x) if x in known else len(known))
    for label in labels:
        rs = [f for f in flights if f['label'] == label]
        r = rates(rs)
        fam = [rates([f for f in rs if f['family'] == fm])['collisions_per_min']
               for fm in families]
        rooms = [v['collisions_per_min'] for v in per_room(rs).values()]
        lines.append(f'| {label} | {_fmt(r["collisions_per_min"])} | ' +
                     ' | '.join(_fmt(v) for v in fam) +
                     f' | {np.percentile(rooms, 90):.2f} / {max(rooms):.2f} | {_tail(r)} |')
    return lines


def table(name, folder=FOLDER):
    """Return the block a study's marker becomes: its command, its table, its provenance."""
    record = load(name, folder)
    study = STUDIES[name]
    lines = {'room': room_table, 'family': family_table,
             'oracle': oracle_table}[study.by](record['flights'])
    minutes = sum(f['flight_time_s'] for f in record['flights']) / 60.0
    return '\n'.join(['```', record['command'],
                      f'python3 -m delfly_avoid.tools.results fly {name}   # and record them',
                      '```', '', *lines, '',
                      f'({len(record["flights"])} flights, {minutes:.0f} min flown; '
                      f'recorded {record["date"]}: `docs/results/{name}.json`, which '
                      'names the commit.)'])


def render(template=TEMPLATE, folder=FOLDER):
    """Return docs/results.md: the template with every ``<!-- results:NAME -->`` filled."""
    with open(template, encoding='utf-8') as f:
        text = f.read()
    out = []
    for line in text.splitlines():
        marker = line.strip()
        if marker.startswith('<!-- results:') and marker.endswith('-->'):
            out.append(table(marker[len('<!-- results:'):-3].strip(), folder))
        else:
            out.append(line)
    head = ('<!-- generated by python3 -m delfly_avoid.tools.results write from '
            'docs/results/template.md and the recorded flights: edit those -->')
    return head + '\n' + '\n'.join(out) + '\n'


def parser():
    """Return the argument parser."""
    ap = argparse.ArgumentParser(prog='python3 -m delfly_avoid.tools.results',
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest='action', required=True)
    f = sub.add_parser('fly', help='fly studies and record their flights')
    f.add_argument('studies', nargs='*', default=[], metavar='STUDY',
                   help=f'default: all ({", ".join(STUDIES)})')
    f.add_argument('--jobs', type=int, default=2)
    scheduler_argument(f)
    w = sub.add_parser('write', help='write docs/results.md from the recorded flights')
    w.add_argument('--check', action='store_true',
                   help='write nothing; exit 1 when docs/results.md is not what they give')
    return ap


def main(argv=None):
    """Command-line entry point."""
    ap = parser()
    args = ap.parse_args(argv)
    unknown = [n for n in getattr(args, 'studies', []) if n not in STUDIES]
    if unknown:
        ap.error(f'no study {unknown[0]!r}; the studies: {", ".join(STUDIES)}')
    if args.action == 'fly':
        for name in args.studies or list(STUDIES):
            fly(STUDIES[name], args.jobs, scheduler=args.scheduler)
            print(f'recorded docs/results/{name}.json')
        args = argparse.Namespace(check=False)
    page = render()
    if args.check:
        with open(PAGE, encoding='utf-8') as f:
            same = f.read() == page
        print('docs/results.md is what the recorded flights give' if same else
              'docs/results.md differs: python3 -m delfly_avoid.tools.results write')
        return 0 if same else 1
    write_text_atomic(PAGE, page)
    print(f'wrote {PAGE}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
