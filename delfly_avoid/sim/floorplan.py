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
A generated room's floor plan made into a room document: turned, split, surfaced, lit.

The helpers :func:`delfly_avoid.sim.generator.generate` builds every room with, whatever
its family: :func:`turn` (the plan by quarter turns), :func:`pieces` (an edge into wall
pieces), :class:`Surfaces` (the room's palette), :func:`start_position` (free floor
:data:`START_CLEARANCE` m from every wall), :func:`lamps` (ceiling lamps over the plan),
and the point tests :func:`inside`, :func:`in_box`, :func:`clearance`. No rclpy.
"""

import math

import numpy as np

from .geometry import box_walls, distance_to_segments

START_CLEARANCE = 0.9      # m from the start pose's centre to the nearest wall
# wall and obstacle surfaces: (texture, scale m, weight)
WALL_TEXTURES = (('plain', 2.5, 6.0), ('bricks', 1.5, 1.0), ('wood', 1.5, 1.0),
                 ('bookshelf', 2.0, 1.0), ('poster', 1.5, 0.7), ('cupboard', 2.2, 1.0),
                 ('sklearn:china', 2.0, 0.3), ('sklearn:flower', 2.0, 0.3),
                 ('matplotlib:grace_hopper', 1.5, 0.3), ('skimage:page', 1.0, 0.3),
                 ('skimage:immunohistochemistry', 1.5, 0.3))
OBSTACLE_TEXTURES = (('cupboard', 1.8, 2.0), ('wood', 1.0, 2.0), ('plain', 1.5, 1.0),
                     ('poster', 1.0, 0.5), ('bookshelf', 1.5, 0.5))


def r3(x):
    """Return x rounded to the millimetre (the room files' precision)."""
    return round(float(x), 3)


def turn(outline, rects, boxes, quarter):
    """Rotate the plan by quarter x 90 deg and shift it to start at (0, 0)."""
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarter]

    def rot(x, y):
        return c * x - s * y, s * x + c * y
    pts = [rot(*p) for p in outline]
    x0, y0 = min(p[0] for p in pts), min(p[1] for p in pts)
    outline = [(r3(x - x0), r3(y - y0)) for x, y in pts]
    turned = []
    for x1, y1, x2, y2 in rects:
        (a, b), (e, f) = rot(x1, y1), rot(x2, y2)
        turned.append((min(a, e) - x0, min(b, f) - y0, max(a, e) - x0, max(b, f) - y0))
    out_boxes = []
    for box in boxes:
        cx, cy = rot(*box['center'])
        sx, sy = box['size'] if quarter % 2 == 0 else box['size'][::-1]
        out_boxes.append(dict(box, center=[r3(cx - x0), r3(cy - y0)], size=[sx, sy]))
    return outline, turned, out_boxes


def pieces(rng, a, b):
    """Split the edge a -> b into wall pieces of 1.5-4 m: a list of (from, to)."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    cuts = [0.0]
    while length - cuts[-1] > 4.0:
        cuts.append(cuts[-1] + rng.uniform(1.5, 4.0))
    cuts.append(length)
    return [([r3(a[0] + (b[0] - a[0]) * u / length), r3(a[1] + (b[1] - a[1]) * u / length)],
             [r3(a[0] + (b[0] - a[0]) * v / length), r3(a[1] + (b[1] - a[1]) * v / length)])
            for u, v in zip(cuts, cuts[1:]) if v - u > 1e-6]


class Surfaces:
    """The room's palette: a few wall surfaces, reused from one wall piece to the next."""

    def __init__(self, rng, seed, textures=WALL_TEXTURES):
        self.rng, self.seed = rng, seed
        p = np.array([t[2] for t in textures])
        k = rng.choice(len(textures), size=int(rng.integers(2, 6)), p=p / p.sum())
        self.palette = [self._surface(*textures[i][:2], i) for i in k]
        self.last = self.palette[0]

    def _surface(self, texture, scale, salt):
        return {'texture': texture, 'seed': int((self.seed * 7 + int(salt) * 131) % 2 ** 31),
                'scale': r3(scale * self.rng.uniform(0.8, 1.25))}

    def wall(self):
        """Return the surface of the next wall piece (the last one again, often)."""
        if self.rng.random() > 0.6:
            self.last = self.palette[int(self.rng.integers(len(self.palette)))]
        return dict(self.last)

    def obstacle(self, box):
        """Return the surface of a box."""
        p = np.array([t[2] for t in OBSTACLE_TEXTURES])
        i = int(self.rng.choice(len(OBSTACLE_TEXTURES), p=p / p.sum()))
        return self._surface(*OBSTACLE_TEXTURES[i][:2], 50 + i)

    def floor(self):
        """Return the floor's surface: carpet tiles or boards."""
        if self.rng.random() < 0.7:
            return self._surface('carpet', 1.5, 90)
        return self._surface('wood', 2.0, 91)


def inside(outline, x, y):
    """Return True where the points (x, y) lie inside the polygon (crossing number)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    inside = np.zeros(np.broadcast(x, y).shape, bool)
    for (x1, y1), (x2, y2) in zip(outline, outline[1:] + outline[:1]):
        crosses = (y1 > y) != (y2 > y)
        with np.errstate(divide='ignore', invalid='ignore'):
            xc = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < xc)
    return inside


def in_box(boxes, x, y, margin=0.0):
    out = np.zeros(np.broadcast(x, y).shape, bool)
    for b in boxes:
        (cx, cy), (sx, sy) = b['center'], b['size']
        out |= (np.abs(x - cx) < sx / 2 + margin) & (np.abs(y - cy) < sy / 2 + margin)
    return out


def clearance(outline, boxes, x, y):
    """Return the distance of the points (x, y) to the nearest wall or box edge."""
    walls = [[*p, *q] for p, q in zip(outline, outline[1:] + outline[:1])]
    for b in boxes:
        walls += box_walls(b['center'], b['size'])
    return distance_to_segments(walls, x, y)


def start_position(rng, outline, boxes):
    """Return a start position on free floor, START_CLEARANCE m from every wall."""
    xs, ys = [p[0] for p in outline], [p[1] for p in outline]
    gx, gy = np.meshgrid(np.arange(min(xs), max(xs), 0.25), np.arange(min(ys), max(ys), 0.25))
    gx, gy = gx.ravel(), gy.ravel()
    ok = inside(outline, gx, gy) & ~in_box(boxes, gx, gy)
    ok &= clearance(outline, boxes, gx, gy) >= START_CLEARANCE
    k = np.flatnonzero(ok)
    if not len(k):
        raise RuntimeError('no free start position: a generator bug')   # pragma: no cover
    i = int(rng.choice(k))
    return float(gx[i]), float(gy[i])


def lamps(rects, boxes, spacing=2.5):
    """Return ceiling lamps on a grid over every rectangle of the floor plan."""
    lamps = []
    for x1, y1, x2, y2 in rects:
        if min(x2 - x1, y2 - y1) < 1.5:          # a recess: lit from the room
            continue
        nx = max(1, int(math.floor((x2 - x1) / spacing + 0.5)))
        ny = max(1, int(math.floor((y2 - y1) / spacing + 0.5)))
        for i in range(nx):
            for j in range(ny):
                x, y = x1 + (i + 0.5) * (x2 - x1) / nx, y1 + (j + 0.5) * (y2 - y1) / ny
                if not in_box(boxes, x, y) and \
                        all(math.hypot(x - a, y - b) > 1.0 for a, b in lamps):
                    lamps.append([r3(x), r3(y)])
    return lamps
