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

"""The room generator: valid rooms of every family, seeded, with a free start."""

import json
import math

from delfly_avoid.sim import generator as G
from delfly_avoid.sim.metrics import FreeFloor
from delfly_avoid.sim.vehicle import HALF_SPAN, Vehicle
from delfly_avoid.sim.world import check_room, load_room, Room, RoomError
from delfly_avoid.tools import cli, generate_rooms
import numpy as np
import pytest

SEEDS = range(20, 35)           # three rooms of each family


@pytest.fixture(scope='module')
def docs():
    return {seed: G.generate(seed) for seed in SEEDS}


def crossings(room, x, y, direction=0.123):
    """Walls crossed by a ray from (x, y) to far away: odd inside the outline, off boxes."""
    a = room.segments[:, :2]
    e = room.segments[:, 2:] - a
    d = np.array([math.cos(direction), math.sin(direction)])
    den = d[0] * e[:, 1] - d[1] * e[:, 0]
    r = a - [x, y]
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]) / den
        u = (r[:, 0] * d[1] - r[:, 1] * d[0]) / den
    return int(np.sum((np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u < 1)))


def test_every_family_gives_valid_rooms_of_its_kind(docs):
    assert {G.family_of(s) for s in SEEDS} == set(G.SHORT_FORM)
    for seed, doc in docs.items():
        check_room(json.loads(json.dumps(doc)))          # a room file, as JSON
        family = doc['generated']['family']
        assert family == G.SHORT_FORM[seed % 5] and doc['name'] == f'{family}_{seed}'
        w, d = sorted(doc['size'])
        if family == 'box':
            assert 3.0 <= w and d <= 12.0 + 1.2
        elif family == 'corridor':
            assert 2.4 <= w <= 4.0 + 0.8 and 6.0 <= d <= 20.0
        elif family == 'hall':
            assert 8.0 <= w and d <= 12.0 and len(doc['boxes']) >= 2       # pillars
        elif family == 'cluttered':
            assert 4.0 <= w and d <= 7.0 and doc['boxes']
        else:                                            # an L or a T: 6 or 8 corners
            assert len({tuple(x['from']) for x in doc['walls']}) >= 6
        room = Room(doc)
        assert 1 <= len(room.surfaces) <= 32 and doc['lighting']['lamps']
        textures = {x['texture'] for x in doc['walls']}
        assert textures and all(isinstance(x['seed'], int) for x in doc['walls'])


def test_walls_form_one_closed_outline(docs):
    for doc in docs.values():
        ends = {}
        for x in doc['walls']:
            for p in (tuple(x['from']), tuple(x['to'])):
                ends[p] = ends.get(p, 0) + 1
        assert all(n == 2 for n in ends.values()), doc['name']   # every corner joins two


def test_the_start_is_free_floor_inside_the_room_and_off_every_box(docs):
    for doc in docs.values():
        room = Room(doc)
        x, y, _ = room.start_pose
        assert room.clearance(x, y) >= G.START_CLEARANCE - 1e-3, doc['name']
        assert crossings(room, x, y) % 2 == 1 and crossings(room, x, y, 2.0) % 2 == 1
        floor = FreeFloor(room)
        assert floor.free[floor.index(x, y)] and floor.cells >= 20
        v = Vehicle(room, seed=3)                          # launches within the spread
        for _ in range(20):
            s = v.launch()
            assert room.clearance(s.x, s.y) > 3 * HALF_SPAN and crossings(room, s.x, s.y) % 2


def test_a_seed_is_one_room_and_another_seed_another(docs):
    assert G.generate(23) == docs[23]
    assert G.generate(23)['walls'] != G.generate(28)['walls']        # both halls
    assert G.generate(23, 'corridor')['generated'] == {'family': 'corridor', 'seed': 23}
    assert G.split_of(0) == 'train' and G.split_of(10000) == 'validation'
    assert G.split_of(29999) == 'test'
    assert G.split_of(30000) is None and G.split_of(-1) is None


def test_a_generated_room_loads_by_its_spec_and_a_bad_spec_is_refused(docs):
    room = load_room('generated:24')
    assert room.name == 'cluttered_24' and room.doc == docs[24]
    assert load_room('generated:corridor:24').name == 'corridor_24'
    for bad in ('generated:lab:1', 'generated:x', 'generated:1:2:3', 'generated:-4'):
        with pytest.raises(RoomError, match='generated:SEED or generated:FAMILY:SEED'):
            load_room(bad)


def test_rooms_takes_a_generated_range_beside_files():
    rooms = cli.rooms(['plain', 'generated:20-22', 'generated:hall:7,9'])
    assert rooms == {'plain': 'plain', 'box_20': 'generated:20', 'corridor_21': 'generated:21',
                     'junction_22': 'generated:22', 'hall_7': 'generated:hall:7',
                     'hall_9': 'generated:hall:9'}
    with pytest.raises(SystemExit, match='SEEDS a range'):
        cli.rooms(['generated:9-3'])


def test_generate_rooms_writes_room_files_that_fly(tmp_path, capsys):
    assert generate_rooms.main(['--family', 'corridor', '--seeds', '3-4',
                                '--out', str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['corridor_3.json', 'corridor_4.json']
    assert '2 rooms' in capsys.readouterr().out
    room = load_room(str(tmp_path / 'corridor_3.json'))
    assert room.doc == G.generate(3, 'corridor')


def test_hundreds_of_seeds_in_every_split_give_valid_rooms():
    for lo in (0, 10000, 20000):
        for seed in range(lo, lo + 100):
            doc = G.generate(seed, G.FAMILIES[seed // 20 % 5] if seed % 2 else None)
            check_room(doc)
            assert G.split_of(seed) in doc['description']


BUILDINGS = ('island', 'aisles', 'doorway', 'plainroom')    # named in full only


def test_the_building_families_give_rooms_of_their_kind():
    for family in BUILDINGS:
        for seed in (0, 1, 2, 20000, 20011):
            doc = G.generate(seed, family)
            check_room(json.loads(json.dumps(doc)))
            room = Room(doc)
            x, y = doc['start']['pose'][:2]
            assert room.clearance(x, y) >= G.START_CLEARANCE - 1e-6
            w, d = sorted(doc['size'])
            boxes, textures = doc['boxes'], {x['texture'] for x in doc['walls']}
            if family == 'island':
                assert 4.5 <= w and d <= 9.0 and 1 <= len(boxes) <= 2
            elif family == 'aisles':
                assert len(boxes) >= 1 and all(min(b['size']) <= 0.8 for b in boxes)
            elif family == 'doorway':                  # two rooms and the door: 12 corners
                assert len({tuple(x['from']) for x in doc['walls']}) >= 12 and not boxes
            else:
                assert 4.0 <= w and d <= 5.5 and len(boxes) == 1 and textures == {'plain'}
    assert G.families()[:5] == G.SHORT_FORM and set(BUILDINGS) <= set(G.families())


# The content of the generated rooms behind docs/results.md: sha256 over the rooms' JSON
# (sorted keys), in seed order. A change here changes every table that flew them.
PINNED = {
    'test range generated:20000-20059': (
        [f'generated:{s}' for s in range(20000, 20060)],
        'e3baa04f0b7f544a8cfd825c0f6bf5b8f53db5451f5a295ff52717308b1db614'),
    'training generated:0-89 (tuning, the oracles, the fused detector, the choices)': (
        [f'generated:{s}' for s in range(0, 90)],
        '2ac8707f84e8901895151fed13db0de1cffb5d16a5cbb48fc320d1218699dac0'),
    'validation generated:10000-10039': (
        [f'generated:{s}' for s in range(10000, 10040)],
        '58f39c6556e828fa6e658bb1bd1557fff58d96151666c1e6488d78f1a2d48647'),
    'the test range of the building families generated:FAMILY:20000-20011': (
        [f'generated:{f}:{s}' for f in BUILDINGS for s in range(20000, 20012)],
        '2a1ce09092c1fc44d164dd69323d175e7ed5bbe00cdbe2f0c1cca82a626d9d7c'),
    'the long form generated:FAMILY:7': (
        [f'generated:{f}:7' for f in G.SHORT_FORM],
        'b1760a981e40f06ecec2cc9804896d1b362026af23367acb166093b293702f82'),
}


def digest(specs):
    import hashlib
    h = hashlib.sha256()
    for spec in specs:
        seed, family = G.parse_spec(spec)
        h.update(json.dumps(G.generate(seed, family), sort_keys=True).encode())
    return h.hexdigest()


def toy_layout(rng):
    """Lay out a toy family's room: one square of 4-6 m, no obstacles."""
    a = float(rng.uniform(4.0, 6.0))
    outline = [(0.0, 0.0), (a, 0.0), (a, a), (0.0, a)]
    return [(a / 2, a / 2, a, a)], outline, []


@pytest.fixture
def toy_family():
    G.register_family(G.Family('toy', toy_layout, salt=1001))
    yield 'toy'
    G.unregister_family('toy')


@pytest.mark.parametrize('what', list(PINNED))
def test_the_rooms_behind_the_results_are_pinned(what):
    specs, want = PINNED[what]
    assert digest(specs) == want, f'the rooms of {what} changed'


def test_a_new_family_changes_no_room_and_no_short_form(toy_family):
    before = [G.family_of(s) for s in range(100)]
    for what, (specs, want) in PINNED.items():
        assert digest(specs) == want, what
    assert [G.family_of(s) for s in range(100)] == before     # the short form's five
    assert G.families() == G.FAMILIES + ('toy',)
    doc = load_room('generated:toy:17').doc
    assert doc['generated'] == {'family': 'toy', 'seed': 17} and doc['name'] == 'toy_17'
    check_room(doc)
    assert G.of_spec('generated:toy:17') == (17, 'toy')


def test_a_family_needs_a_new_name_and_salt(toy_family):
    with pytest.raises(ValueError, match='registered already'):
        G.register_family(G.Family('toy', toy_layout, salt=1002))
    with pytest.raises(ValueError, match='salt 3 is taken'):
        G.register_family(G.Family('toy2', toy_layout, salt=3))
    with pytest.raises(ValueError, match='shipped'):
        G.unregister_family('hall')
