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
Rooms as 2-D floor plans of vertical walls, with a textured floor and ceiling.

A room file (JSON) looks like::

    {"name": "office", "size": [6.0, 7.0], "height": 2.6,
     "floor": {"texture": "carpet", "seed": 3, "scale": 2.0},
     "ceiling": {"texture": "ceiling", "seed": 4, "scale": 3.0},
     "walls": [{"from": [0, 0], "to": [6, 0], "texture": "plain", "seed": 5,
                "scale": 2.5}, ...],
     "boxes": [{"center": [2, 3], "size": [1.6, 0.8], "yaw_deg": 0,
                "texture": "wood", "seed": 6, "scale": 1.0}],
     "start": {"pose": [3.0, 1.0, 90.0], "spread": [0.5, 0.5, 30.0]},
     "lighting": {"lamps": [[3.0, 2.0], [3.0, 5.0]], "ambient": 0.35},
     "baseboard": {"height": 0.08, "level": 70}}

``lighting`` and ``baseboard`` are optional (default: lamps on a 2.5 m grid, a dark 8 cm
baseboard; see :mod:`.lighting` and :mod:`.camera`).

:class:`World` is one simulated flight in a room: the vehicle, its camera and the image
degradation, stepped one camera frame at a time (the node ``delfly_sim`` and the lock-step
runner both step it).

Coordinates follow REP 103: x, y on the floor in metres, z up, yaw counter-clockwise
from the x axis. ``scale`` is the size in metres that one texture image covers.
Boxes (desks, cupboards) become four walls each.
"""

import json
import math
import os

import numpy as np

from . import generator, textures
from .camera import Camera, Degradation
from .geometry import box_walls, distance_to_segments
from .vehicle import Vehicle
from ..base.configs import quote
from ..base.paths import config_path


class Surface:
    """A texture and the metres one texture image spans."""

    def __init__(self, texture, seed=0, scale=2.0, size=512):
        self.name, self.seed, self.scale = texture, int(seed), float(scale)
        self.image = textures.make(texture, size, self.seed)


class Room:
    """Wall segments (N x 4: x1, y1, x2, y2) with a surface each, floor and ceiling."""

    def __init__(self, doc):
        self.doc = doc
        self.name = doc.get('name', 'room')
        self.height = float(doc.get('height', 2.6))
        self.surfaces = []
        self._ids = {}
        self.floor = self._surface(doc.get('floor', {'texture': 'carpet'}))
        self.ceiling = self._surface(doc.get('ceiling', {'texture': 'ceiling'}))
        segs, sid = [], []
        for w in doc.get('walls', []):
            segs.append([*w['from'], *w['to']])
            sid.append(self._surface(w))
        for b in doc.get('boxes', []):
            k = self._surface(b)
            for wall in box_walls(b['center'], b['size'], b.get('yaw_deg', 0.0)):
                segs.append(wall)
                sid.append(k)
        self.segments = np.array(segs, np.float64).reshape(-1, 4)
        self.surface_of = np.array(sid, np.intp)
        start = doc.get('start', {})
        self.start_pose = tuple(start.get('pose', [1.0, 1.0, 0.0]))
        self.start_spread = tuple(start.get('spread', [0.0, 0.0, 0.0]))

    def _surface(self, spec):
        key = (spec.get('texture', 'plain'), int(spec.get('seed', 0)),
               float(spec.get('scale', 2.0)))
        if key not in self._ids:
            self._ids[key] = len(self.surfaces)
            self.surfaces.append(Surface(*key))
        return self._ids[key]

    def ray_hits(self, px, py, dx, dy):
        """
        Intersect 2-D rays from (px, py) along (dx[k], dy[k]) with every wall.

        Returns (t, s, segment): the nearest hit distance in units of |d|, the distance
        along the wall from its start (m), and the wall index; t = inf where nothing is hit.
        """
        a = self.segments[:, :2]
        e = self.segments[:, 2:] - a                       # wall direction
        dx, dy = np.asarray(dx)[:, None], np.asarray(dy)[:, None]
        den = dx * e[None, :, 1] - dy * e[None, :, 0]
        rx, ry = a[None, :, 0] - px, a[None, :, 1] - py
        with np.errstate(divide='ignore', invalid='ignore'):
            t = (rx * e[None, :, 1] - ry * e[None, :, 0]) / den
            u = (rx * dy - ry * dx) / den
        ok = (np.abs(den) > 1e-12) & (t > 1e-9) & (u >= 0) & (u <= 1)
        t = np.where(ok, t, np.inf)
        k = np.argmin(t, axis=1)
        rows = np.arange(len(k))
        tk = t[rows, k]
        sk = u[rows, k] * np.hypot(e[k, 0], e[k, 1])
        return tk, np.where(np.isfinite(tk), sk, 0.0), k

    def distance_ahead(self, x, y, yaw):
        """Return the distance (m) from (x, y) along the heading to the first wall."""
        t, _, _ = self.ray_hits(x, y, [math.cos(yaw)], [math.sin(yaw)])
        return float(t[0])

    def clearance(self, x, y):
        """
        Return the distance (m) from (x, y) to the nearest wall segment.

        A float for one point; arrays of points give an array of their shape.
        """
        d = distance_to_segments(self.segments, x, y)
        return float(d) if d.ndim == 0 else d


class RoomError(ValueError):
    """A room file that cannot be used; the message says why (inputs quoted briefly)."""


MAX_ROOM_FILE_BYTES = 1 << 20       # a room is a few kB of JSON
MAX_WALLS, MAX_BOXES, MAX_SURFACES, MAX_LAMPS = 1000, 200, 32, 100
MAX_COORD = 1000.0                  # m


def _number(value, what, lo=-MAX_COORD, hi=MAX_COORD):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or not lo <= value <= hi:
        raise RoomError(f'{what} must be a number in [{lo:g}, {hi:g}], not {quote(value)}')
    return float(value)


def _point(value, what, n=2, lo=-MAX_COORD, hi=MAX_COORD):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise RoomError(f'{what} must be a list of {n} numbers, not {quote(value)}')
    return [_number(v, what, lo, hi) for v in value]


def _surface_spec(spec, what):
    """Check a surface; return its key (texture, seed, scale), as Room._surface makes it."""
    if not isinstance(spec, dict):
        raise RoomError(f'{what} must be an object, not {quote(spec)}')
    texture = spec.get('texture', 'plain')
    if not isinstance(texture, str) or (texture not in textures.KINDS and
                                        texture not in textures.BUNDLED_PHOTOS):
        raise RoomError(f'{what}: unknown texture {quote(texture)}')
    seed = spec.get('seed', 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 31:
        raise RoomError(f'{what}: seed must be an integer in [0, 2^31), not {quote(seed)}')
    return texture, seed, _number(spec.get('scale', 2.0), f'{what}: scale', 0.01, 100.0)


def check_room(doc):
    """Raise RoomError unless ``doc`` is a room description this simulator can fly."""
    if not isinstance(doc, dict):
        raise RoomError(f'a room is a JSON object, not {quote(doc)}')
    name = doc.get('name', 'room')
    if not isinstance(name, str) or len(name) > 100:
        raise RoomError(f'name must be a string of at most 100 characters, not {quote(name)}')
    _number(doc.get('height', 2.6), 'height', 0.5, 50.0)
    for key in ('floor', 'ceiling'):
        if key in doc:
            _surface_spec(doc[key], key)
    walls, boxes = doc.get('walls', []), doc.get('boxes', [])
    for key, items, most in (('walls', walls, MAX_WALLS), ('boxes', boxes, MAX_BOXES)):
        if not isinstance(items, list) or len(items) > most:
            raise RoomError(f'{key} must be a list of at most {most} items')
    if not walls and not boxes:
        raise RoomError('a room needs at least one wall or box')
    surfaces = set()
    for k, w in enumerate(walls):
        surfaces.add(_surface_spec(w, f'walls[{k}]'))
        _point(w.get('from'), f'walls[{k}].from')
        _point(w.get('to'), f'walls[{k}].to')
    for k, b in enumerate(boxes):
        surfaces.add(_surface_spec(b, f'boxes[{k}]'))
        _point(b.get('center'), f'boxes[{k}].center')
        _point(b.get('size'), f'boxes[{k}].size', lo=0.01)
        _number(b.get('yaw_deg', 0.0), f'boxes[{k}].yaw_deg', -360.0, 360.0)
    if len(surfaces) > MAX_SURFACES:
        raise RoomError(f'{len(surfaces)} different wall surfaces; at most {MAX_SURFACES}')
    lighting = doc.get('lighting', {})
    if not isinstance(lighting, dict):
        raise RoomError(f'lighting must be an object, not {quote(lighting)}')
    lamps = lighting.get('lamps', [])
    if not isinstance(lamps, list) or len(lamps) > MAX_LAMPS:
        raise RoomError(f'lighting.lamps must be a list of at most {MAX_LAMPS} points')
    for k, lamp in enumerate(lamps):
        _point(lamp, f'lighting.lamps[{k}]')
    for key, lo, hi in (('ambient', 0.0, 10.0), ('panel', 0.0, 5.0), ('spacing', 0.5, 50.0)):
        if key in lighting:
            _number(lighting[key], f'lighting.{key}', lo, hi)
    base = doc.get('baseboard', {})
    if not isinstance(base, dict):
        raise RoomError(f'baseboard must be an object, not {quote(base)}')
    for key, lo, hi in (('height', 0.0, 1.0), ('level', 0.0, 255.0)):
        if key in base:
            _number(base[key], f'baseboard.{key}', lo, hi)
    start = doc.get('start', {})
    if not isinstance(start, dict):
        raise RoomError(f'start must be an object, not {quote(start)}')
    if 'pose' in start:
        _point(start['pose'], 'start.pose', n=3)
    if 'spread' in start:
        _point(start['spread'], 'start.spread', n=3, lo=0.0)


def load_room(name_or_path):
    """
    Load a built-in room by name, a room JSON file by path, or a generated room.

    ``generated:SEED`` and ``generated:FAMILY:SEED`` are rooms of :mod:`.generator`. A
    file is size-capped before it is read, parsed defensively and checked against the
    schema (:func:`check_room`) before a Room is built; anything wrong is a RoomError
    (a ValueError) that says why.
    """
    if not isinstance(name_or_path, str) or not name_or_path or len(name_or_path) > 4096:
        raise RoomError(f'a room is a built-in name or a file path, not {quote(name_or_path)}')
    if name_or_path.startswith(generator.PREFIX):
        try:
            doc = generator.generate(*generator.parse_spec(name_or_path))
        except ValueError as e:
            raise RoomError(str(e)) from None
        check_room(doc)
        return Room(doc)
    path = name_or_path
    if not os.path.isfile(path):
        path = config_path('rooms', f'{name_or_path}.json')
    if not os.path.isfile(path):
        raise RoomError(f'no room {quote(name_or_path)} (built-in: {builtin_rooms()})')
    try:
        if os.path.getsize(path) > MAX_ROOM_FILE_BYTES:
            raise RoomError(f'the room file is larger than {MAX_ROOM_FILE_BYTES} bytes')
        with open(path, 'rb') as f:
            raw = f.read(MAX_ROOM_FILE_BYTES + 1)
        doc = json.loads(raw.decode('utf-8'))
    except RoomError:
        raise
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as e:
        raise RoomError(f'cannot read the room file {quote(path)}: '
                        f'{type(e).__name__}: {str(e)[:100]}') from None
    check_room(doc)
    return Room(doc)


SHIPPED_ROOMS = ('office', 'plain', 'bookshelf')   # the rooms docs/results.md reports on


def builtin_rooms():
    """Return the names of the rooms shipped in config/rooms."""
    rooms = config_path('rooms')
    if not os.path.isdir(rooms):
        return []
    return sorted(f[:-5] for f in os.listdir(rooms) if f.endswith('.json'))


def single_wall(distance=3.0, texture='noise', seed=5, scale=2.0, width=40.0, height=6.0):
    """Return a room with one wide wall across x = distance (for exact approach tests)."""
    return Room({'name': 'wall', 'height': height, 'lighting': {'lamps': []},
                 'floor': {'texture': 'carpet', 'seed': 1, 'scale': 2.0},
                 'ceiling': {'texture': 'ceiling', 'seed': 2, 'scale': 2.0},
                 'walls': [{'from': [distance, width / 2], 'to': [distance, -width / 2],
                            'texture': texture, 'seed': seed, 'scale': scale}]})


class World:
    """
    One flight: a room, the vehicle, its camera and the degradation, on the sim clock.

    :meth:`step` flies one camera frame with a rudder command: the vehicle moves (after
    ``start_delay``: the pilot holds it at its launch pose until then), a collision
    relaunches it at the room's start, and the frame of the new pose is rendered and
    degraded. :attr:`frame` is the newest frame (the first is rendered at t = 0). With
    ``render`` False there is no camera and :attr:`frame` is None: a pilot fed the truth
    (an oracle, :mod:`.oracle`) flies the same vehicle, relaunch and clock blind.
    """

    def __init__(self, room, vehicle_config=None, seed=0, degradation=0.5, fps=30.0,
                 start_delay=0.0, lens=None, render=True):
        self.room = room
        self.camera = Camera(room, lens=lens) if render else None   # lens None: the pinhole
        self.degradation = Degradation(degradation, seed=seed, frame_rate=fps) if render \
            else None
        self.vehicle = Vehicle(room, vehicle_config, seed=seed)
        self.dt = 1.0 / fps
        self.start_delay = float(start_delay)
        self.frames = 0                # frames flown; t = frames * dt, never summed up
        self.t = 0.0
        self.frame = self.render()

    def render(self):
        """Return the degraded gray camera frame of the vehicle's pose at time t (None blind)."""
        if self.camera is None:
            return None
        s = self.vehicle.state
        return self.degradation.apply(self.camera.render(s.x, s.y, s.z, s.yaw), self.t)

    def step(self, command):
        """
        Fly one frame with ``command``; return the collision (t, x, y) or None.

        After a collision the vehicle is launched again (caught by the pilot), and the
        new frame shows the launch pose.

        Parameters
        ----------
        command : float
            The rudder command in [-1, 1] applied over this frame (positive = left).

        Returns
        -------
        dict or None
            ``{'t', 'x', 'y'}`` (s, m) of a collision (the DelFly is then launched again), or
            None.

        """
        v = self.vehicle
        if self.t >= self.start_delay:
            v.step(command, self.dt)
        self.frames += 1
        self.t = self.frames * self.dt
        collision = None
        if v.collided():
            v.collisions += 1
            collision = {'t': self.t, 'x': v.state.x, 'y': v.state.y,
                         'count': v.collisions}
            v.state = v.launch()
        self.frame = self.render()
        return collision
