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
Indoor rooms that a DelFly meets, generated from a seed (plain functions, no rclpy).

:func:`generate` returns a room document (a valid room file, :func:`.world.check_room`)
of one of the :data:`FAMILIES`:

* ``box``: a room of 3 x 3 to 12 x 12 m, sometimes with a recess in one wall;
* ``corridor``: 2.4-4 m wide and 6-20 m long, door recesses in the side walls;
* ``junction``: an L- or T-shaped meeting of two corridors;
* ``hall``: 8 x 8 to 12 x 12 m with pillars;
* ``cluttered``: 4-7 m with cupboards against the walls and boxes on the floor;
* ``island``: 4.5-9 m with one or two furniture islands (tables, desks) in the middle;
* ``aisles``: a store room of 6-12 x 5-9 m with rows of shelving, aisles of 1.2-2 m;
* ``doorway``: two rooms of 3.5-7 m joined by a door of 0.9-1.4 m;
* ``plainroom``: a small room of 4-5.5 m with a table off its middle, plain painted walls.

The last four are named in full only (``generated:island:SEED``): the short form stays
the first five.

Walls are split into pieces of 1.5-4 m with textures drawn from a palette of the
simulator's generators and bundled wall photographs (painted walls, the most common, come
with sockets, switches, scuffs and doors; see :mod:`.textures`); ceiling lamps hang over
every part of the floor plan; the baseboard, the ambient light and the ceiling height vary.
The start pose lies on free floor at least :data:`START_CLEARANCE` m from every wall.

Seeds are split three ways (:data:`SPLITS`): choices are made on the training and
validation ranges, results reported on the test range. A room is its family and its seed,
named by a spec that :func:`.world.load_room` reads like a file name:
``generated:FAMILY:SEED``. The short form ``generated:SEED`` is one of the five
:data:`SHORT_FORM` families, ``SHORT_FORM[SEED % 5]`` (any 5 consecutive seeds hold each
of them), and stays so: a new family is only ever named in full. Each family draws its
rooms from a random generator seeded with (seed, the family's ``salt``), a number fixed
for good when the family is registered (:func:`register_family`), so adding a family
changes no other family's rooms (a test pins the content of the rooms behind the results).
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np

# the floor plan made a room; START_CLEARANCE and the palettes are named here too
from .floorplan import (lamps, OBSTACLE_TEXTURES, pieces, r3,  # noqa: F401
                        START_CLEARANCE, start_position, Surfaces, turn, WALL_TEXTURES)
from ..base.plugins import Registry

# the families of the short form generated:SEED, SHORT_FORM[SEED % 5]: fixed for good
SHORT_FORM = ('box', 'corridor', 'junction', 'hall', 'cluttered')
# [first, last] seed of each range: training (choices), validation, test (reports only)
SPLITS = {'train': (0, 9999), 'validation': (10000, 19999), 'test': (20000, 29999)}
PREFIX = 'generated:'
START_SPREAD = 0.3         # m: the start position varies by this much in x and y
PASSAGE = 0.9              # m: the least gap between two obstacles, or an obstacle and a wall
CLEARING = 1.2             # m: a cluttered room keeps a clearing this wide around a point


def split_of(seed):
    """Return the split (``train``, ``validation``, ``test``) of a seed, None outside them."""
    for name, (lo, hi) in SPLITS.items():
        if lo <= seed <= hi:
            return name
    return None


@dataclass(frozen=True)
class Family:
    """A kind of room: its layout, its random generator's salt, its ceiling heights."""

    name: str
    layout: Callable     # rng -> (rects, outline, boxes): the floor plan and its obstacles
    salt: int            # the rooms' generator is seeded with (seed, salt): never reused
    height: tuple = (2.4, 3.2)      # m: the ceiling height is drawn from this range
    walls: tuple = ()    # the wall palette, as WALL_TEXTURES (empty: WALL_TEXTURES)


_REGISTRY = Registry('room family')       # name -> Family, in the order registered


def register_family(family):
    """Add a room family; its name and salt must be new (ValueError says which is not)."""
    if any(f.salt == family.salt for f in _REGISTRY.values()):
        raise ValueError(f'salt {family.salt} is taken: a new family needs a salt of its own, '
                         "or it would draw another family's rooms")
    _REGISTRY.add(family.name, family)


def unregister_family(name):
    """Remove a room family (a test's own); the shipped ones stay."""
    _REGISTRY.remove(name)


def families():
    """Return the names of every registered family, the shipped ones first."""
    return tuple(_REGISTRY)


def family_of(seed):
    """Return the family that ``generate(seed)`` builds: the short form's."""
    return SHORT_FORM[int(seed) % len(SHORT_FORM)]


def spec(seed, family=None):
    """Return the room spec that :func:`.world.load_room` reads for this room."""
    return f'{PREFIX}{family}:{seed}' if family else f'{PREFIX}{seed}'


def name(seed, family=None):
    """Return the name of the generated room (``FAMILY_SEED``), without generating it."""
    return f'{family or family_of(seed)}_{int(seed)}'


def of_spec(text):
    """Return (seed, family) of a generated room's spec, None for any other room."""
    if not str(text).startswith(PREFIX):
        return None
    seed, family = parse_spec(text)
    return seed, family or family_of(seed)


def in_test_range(text):
    """Return True for the spec of a generated room of the test range (no choice is made on)."""
    parsed = of_spec(text)
    return parsed is not None and split_of(parsed[0]) == 'test'


def parse_spec(text):
    """
    Return (seed, family or None) of ``generated:SEED`` or ``generated:FAMILY:SEED``.

    Raises ValueError with the reason for anything else.
    """
    parts = str(text)[len(PREFIX):].split(':') if str(text).startswith(PREFIX) else []
    family = parts[0] if len(parts) == 2 else None
    if len(parts) not in (1, 2) or (family is not None and family not in _REGISTRY) or \
            not parts[-1].isdigit() or len(parts[-1]) > 9:
        raise ValueError(f'a generated room is generated:SEED or generated:FAMILY:SEED with '
                         f'FAMILY one of {", ".join(families())}, not {str(text)[:60]!r}')
    return int(parts[-1]), family


def generate(seed, family=None):
    """
    Return the room document of a generated room.

    Parameters
    ----------
    seed : int
        The room's seed (0 <= seed < 10^9); the same seed gives the same room.
    family : str, optional
        One of :func:`families`; by default :func:`family_of` the seed (the short form).

    Returns
    -------
    dict
        A room document (``name``, ``size``, ``height``, ``walls``, ``boxes``, ``start``,
        ``lighting``, ``baseboard``, ``generated``) that :func:`.world.check_room` accepts.

    """
    seed = int(seed)
    family = family or family_of(seed)
    if family not in _REGISTRY:
        raise ValueError(f'unknown room family {family!r}; one of {", ".join(families())}')
    kind = _REGISTRY[family]
    rng = np.random.default_rng([seed, kind.salt])
    rects, outline, boxes = kind.layout(rng)
    outline, rects, boxes = turn(outline, rects, boxes, int(rng.integers(4)))
    start = start_position(rng, outline, boxes)
    height = float(rng.uniform(*kind.height))
    surfaces = Surfaces(rng, seed, kind.walls or WALL_TEXTURES)
    walls = [dict(zip(('from', 'to'), piece), **surfaces.wall())
             for edge in zip(outline, outline[1:] + outline[:1])
             for piece in pieces(rng, *edge)]
    xs, ys = [p[0] for p in outline], [p[1] for p in outline]
    baseboard = {'height': float(rng.choice([0.0, 0.06, 0.08, 0.1, 0.12])),
                 'level': float(rng.uniform(45, 110))}
    return {
        'name': name(seed, family),
        'description': f'A generated {family} room (seed {seed}, {split_of(seed) or "no"} '
                       'range); sim.generator.',
        'generated': {'family': family, 'seed': seed},
        'size': [r3(max(xs) - min(xs)), r3(max(ys) - min(ys))],
        'height': r3(height),
        'floor': surfaces.floor(),
        'ceiling': {'texture': 'ceiling', 'seed': seed % 1000 + 2, 'scale': 3.6},
        'walls': walls,
        'boxes': [dict(b, **surfaces.obstacle(b)) for b in boxes],
        'start': {'pose': [r3(start[0]), r3(start[1]), r3(float(rng.uniform(-180, 180)))],
                  'spread': [START_SPREAD, START_SPREAD, 180.0]},
        'lighting': {'lamps': lamps(rects, boxes),
                     'ambient': r3(float(rng.uniform(0.25, 0.5)))},
        'baseboard': baseboard,
    }


# -- layouts: (rectangles of the floor plan, outline CCW, boxes) ---------------------------

def _box(rng):
    w, d = rng.uniform(3.0, 12.0, 2)
    outline = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)]
    rects = [(0.0, 0.0, w, d)]
    if w > 4.0 and rng.random() < 0.5:          # a recess in the wall y = 0
        rw, rd = rng.uniform(1.2, min(3.0, w - 2.0)), rng.uniform(0.4, 1.2)
        a = rng.uniform(0.8, w - rw - 0.8)
        outline = [(0.0, 0.0), (a, 0.0), (a, -rd), (a + rw, -rd), (a + rw, 0.0),
                   (w, 0.0), (w, d), (0.0, d)]
        rects.append((a, -rd, a + rw, 0.0))
    return rects, outline, []


def _corridor(rng):
    w, length = rng.uniform(2.4, 4.0), rng.uniform(6.0, 20.0)
    bottom, top = [(0.0, 0.0)], [(length, w)]
    rects = [(0.0, 0.0, length, w)]
    for side in (0, 1):                         # door recesses, 0.2-0.4 m deep
        x = rng.uniform(1.0, 3.0)
        while x < length - 2.0:
            if rng.random() < 0.4:
                dw, dd = rng.uniform(0.9, 1.4), rng.uniform(0.2, 0.4)
                if side == 0:
                    bottom += [(x, 0.0), (x, -dd), (x + dw, -dd), (x + dw, 0.0)]
                    rects.append((x, -dd, x + dw, 0.0))
                else:
                    top += [(length - x, w), (length - x, w + dd),
                            (length - x - dw, w + dd), (length - x - dw, w)]
                    rects.append((length - x - dw, w, length - x, w + dd))
                x += dw
            x += rng.uniform(1.5, 4.0)
    outline = bottom + [(length, 0.0)] + top + [(0.0, w)]
    return rects, outline, []


def _junction(rng):
    w1, w2 = rng.uniform(2.4, 4.0, 2)
    a = rng.uniform(w2 + 3.0, 12.0)             # the bar: the stem and 1.5 m either side
    b = rng.uniform(4.0, 10.0)                  # the stem
    if rng.random() < 0.5:                      # L: bar along x, stem up at x = 0
        outline = [(0.0, 0.0), (a, 0.0), (a, w1), (w2, w1), (w2, w1 + b), (0.0, w1 + b)]
        rects = [(0.0, 0.0, a, w1), (0.0, w1, w2, w1 + b)]
    else:                                       # T: the stem from the bar's middle
        c = rng.uniform(w2 / 2 + 1.0, a - w2 / 2 - 1.0)
        outline = [(0.0, 0.0), (a, 0.0), (a, w1), (c + w2 / 2, w1), (c + w2 / 2, w1 + b),
                   (c - w2 / 2, w1 + b), (c - w2 / 2, w1), (0.0, w1)]
        rects = [(0.0, 0.0, a, w1), (c - w2 / 2, w1, c + w2 / 2, w1 + b)]
    return rects, outline, []


def _hall(rng):
    w, d = rng.uniform(8.0, 12.0, 2)
    nx, ny = int(rng.integers(2, 4)), int(rng.integers(1, 3))
    side = float(rng.uniform(0.3, 0.6))
    boxes = [{'center': [r3(w * (i + 1) / (nx + 1)), r3(d * (j + 1) / (ny + 1))],
              'size': [r3(side), r3(side)], 'yaw_deg': 0.0}
             for i in range(nx) for j in range(ny)]
    if rng.random() < 0.5:                      # a bench or a counter along one wall
        length = rng.uniform(1.5, 3.0)
        x = rng.uniform(1.0, w - length - 1.0)
        boxes.append({'center': [r3(x + length / 2), 0.35], 'size': [r3(length), 0.7],
                      'yaw_deg': 0.0})
    return [(0.0, 0.0, w, d)], [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)], boxes


def _cluttered(rng):
    w, d = rng.uniform(4.0, 7.0, 2)
    boxes = []
    # a clearing for the start, kept free of boxes
    clearing = (rng.uniform(CLEARING, w - CLEARING), rng.uniform(CLEARING, d - CLEARING))
    for _ in range(int(rng.integers(3, 8))):
        for _try in range(30):
            if rng.random() < 0.5:              # a cupboard against a wall
                length, depth = rng.uniform(0.8, 2.2), rng.uniform(0.4, 0.7)
                wall = int(rng.integers(4))
                along = w if wall in (0, 2) else d
                if along < length + 0.2:
                    continue
                s = rng.uniform(0.0, along - length)
                if wall in (0, 2):
                    cx, cy = s + length / 2, depth / 2 if wall == 0 else d - depth / 2
                    sx, sy = length, depth
                else:
                    cx, cy = depth / 2 if wall == 3 else w - depth / 2, s + length / 2
                    sx, sy = depth, length
            else:                               # a box or a stack on the floor
                sx, sy = rng.uniform(0.4, 1.2, 2)
                cx = rng.uniform(sx / 2 + PASSAGE, w - sx / 2 - PASSAGE)
                cy = rng.uniform(sy / 2 + PASSAGE, d - sy / 2 - PASSAGE)
            off = max(abs(cx - clearing[0]) - sx / 2, abs(cy - clearing[1]) - sy / 2)
            if off >= CLEARING and all(_apart((cx, cy, sx, sy), b) for b in boxes):
                boxes.append({'center': [r3(cx), r3(cy)], 'size': [r3(sx), r3(sy)],
                              'yaw_deg': 0.0})
                break
    return [(0.0, 0.0, w, d)], [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)], boxes


def _apart(a, b):
    """Return True when box a (cx, cy, sx, sy) and box b leave a passage between them."""
    (bx, by), (bsx, bsy) = b['center'], b['size']
    gap_x = abs(a[0] - bx) - (a[2] + bsx) / 2
    gap_y = abs(a[1] - by) - (a[3] + bsy) / 2
    return max(gap_x, gap_y) >= PASSAGE


def _block(rng, w, d, sx, sy, margin):
    """Return a box of sx x sy placed at random at least ``margin`` from every wall."""
    cx = rng.uniform(sx / 2 + margin, w - sx / 2 - margin)
    cy = rng.uniform(sy / 2 + margin, d - sy / 2 - margin)
    return {'center': [r3(cx), r3(cy)], 'size': [r3(sx), r3(sy)], 'yaw_deg': 0.0}


def _island(rng):
    """Lay out a room of 4.5-9 m with one or two furniture islands (tables, desks)."""
    w, d = rng.uniform(4.5, 9.0, 2)
    boxes = []
    for _ in range(1 + int(w * d > 40 and rng.random() < 0.6)):
        for _try in range(30):
            sx = rng.uniform(0.8, min(2.4, w - 3.0))      # 1.4 m round it, at least
            sy = rng.uniform(0.7, min(1.6, d - 3.0))
            b = _block(rng, w, d, sx, sy, 1.4)
            if all(_apart((*b['center'], sx, sy), o) for o in boxes):
                boxes.append(b)
                break
    return [(0.0, 0.0, w, d)], [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)], boxes


def _aisles(rng):
    """Lay out a store room of 6-12 x 5-9 m: rows of shelving, aisles of 1.2-2 m."""
    w, d = rng.uniform(6.0, 12.0), rng.uniform(5.0, 9.0)
    depth, aisle = rng.uniform(0.4, 0.8), rng.uniform(1.2, 2.0)
    rows = max(1, min(4, int((d - aisle) // (depth + aisle))))
    y0 = (d - rows * depth - (rows - 1) * aisle) / 2
    boxes = []
    for i in range(rows):
        # passages at the ends: 1.2-2 m, and 2-3 m at one end (the start lies there)
        end_a, end_b = rng.uniform(1.2, 2.0), rng.uniform(2.0, 3.0)
        length = w - end_a - end_b
        cy = y0 + i * (depth + aisle) + depth / 2
        boxes.append({'center': [r3(end_a + length / 2), r3(cy)],
                      'size': [r3(length), r3(depth)], 'yaw_deg': 0.0})
    return [(0.0, 0.0, w, d)], [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)], boxes


def _doorway(rng):
    """Lay out two rooms of 3.5-7 m side by side, joined by a door of 0.9-1.4 m."""
    wa, wb = rng.uniform(3.5, 7.0, 2)
    da, db = rng.uniform(3.5, 7.0, 2)
    t, door = rng.uniform(0.1, 0.3), rng.uniform(0.9, 1.4)
    y0 = rng.uniform(0.5, min(da, db) - door - 0.5)
    x1, x2 = wa, wa + t
    outline = [(0.0, 0.0), (x1, 0.0), (x1, y0), (x2, y0), (x2, 0.0), (x2 + wb, 0.0),
               (x2 + wb, db), (x2, db), (x2, y0 + door), (x1, y0 + door), (x1, da), (0.0, da)]
    rects = [(0.0, 0.0, x1, da), (x1, y0, x2, y0 + door), (x2, 0.0, x2 + wb, db)]
    return rects, outline, []


def _plainroom(rng):
    """Lay out a small room of 4-5.5 m with a table off its middle (plain walls)."""
    w, d = rng.uniform(4.0, 5.5, 2)
    sx, sy = rng.uniform(0.8, 1.3), rng.uniform(0.6, 0.9)
    # 0.9 m or more between the table and a wall, 1.9 m on one side of it (the start)
    gx, gy = rng.uniform(0.9, w - sx - 1.9), rng.uniform(0.9, d - sy - 0.9)
    return [(0.0, 0.0, w, d)], [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)], [
        {'center': [r3(gx + sx / 2), r3(gy + sy / 2)], 'size': [r3(sx), r3(sy)],
         'yaw_deg': 0.0}]


# painted walls: plain, with the sockets, switches, scuffs and doors of .textures
PLAIN_WALLS = (('plain', 2.5, 1.0),)
for _family in (Family('box', _box, 0), Family('corridor', _corridor, 1),
                Family('junction', _junction, 2), Family('hall', _hall, 3, height=(3.0, 4.5)),
                Family('cluttered', _cluttered, 4), Family('island', _island, 5),
                Family('aisles', _aisles, 6), Family('doorway', _doorway, 7),
                Family('plainroom', _plainroom, 8, walls=PLAIN_WALLS)):
    register_family(_family)
_REGISTRY.ship()
# the shipped families (the registry may hold more: families())
FAMILIES = families()
