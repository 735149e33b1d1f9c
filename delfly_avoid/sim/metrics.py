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
What a flight did besides colliding: time spent turning and the room covered.

A vehicle that circles in the middle of a room never collides; these two measures make
that visible. ``turning_fraction`` is the share of the flight's frames with a non-zero
rudder command. ``coverage`` is the share of the room's free floor, in square cells of
``CELL`` m, that the flight visited: a cell is free floor when its centre lies farther
than the half-span from every wall and can be reached from the room's start pose without
crossing one. Works on any room file. :func:`rates` turns the summaries of many flights
into the figures every table reports (the batch, the ablation, the tuner). No rclpy.
"""

from collections import deque
import math

import numpy as np

from .vehicle import HALF_SPAN

CELL = 0.5      # m


def rates(summaries):
    """
    Return what a set of flights did, as every table of the package reports it.

    Parameters
    ----------
    summaries : list of dict
        Flight summaries (``sim.lockstep.Flight.summary`` or the node engine's), each with
        ``flight_time_s``, ``collisions``, ``turns``, ``turning_fraction``, ``coverage``
        and ``closest_approach_m``.

    Returns
    -------
    dict
        ``collisions_per_min`` and ``turns_per_min`` (the counts over the total flight
        time, 1/min), ``turning_fraction`` and ``coverage`` (means over the flights),
        ``closest_m`` (the least closest approach, m; NaN without flights) and ``flights``.

    """
    minutes = max(sum(s['flight_time_s'] for s in summaries) / 60.0, 1e-9)
    n = max(len(summaries), 1)
    return {'collisions_per_min': sum(s['collisions'] for s in summaries) / minutes,
            'turns_per_min': sum(s['turns'] for s in summaries) / minutes,
            'turning_fraction': sum(s['turning_fraction'] for s in summaries) / n,
            'coverage': sum(s['coverage'] for s in summaries) / n,
            'closest_m': min((s['closest_approach_m'] for s in summaries), default=math.nan),
            'flights': len(summaries)}


def per_room(summaries, key='room'):
    """Return {room: :func:`rates` of its flights}, rooms in the order first flown."""
    rooms = dict.fromkeys(s[key] for s in summaries)
    return {r: rates([s for s in summaries if s[key] == r]) for r in rooms}


def turning_fraction(commands):
    """Return the share of commands (one per frame) that are not 0 (NaN counts as 0)."""
    c = np.asarray(commands, float)
    return float(np.mean(np.nan_to_num(c) != 0)) if len(c) else 0.0


class FreeFloor:
    """The room's free floor as a grid of cells; :meth:`coverage` of a track over it."""

    def __init__(self, room, cell=CELL, margin=HALF_SPAN):
        self.cell = float(cell)
        seg = room.segments
        xs, ys = seg[:, [0, 2]].ravel(), seg[:, [1, 3]].ravel()
        self.origin = (float(xs.min()), float(ys.min()))
        nx = max(1, int(math.ceil((xs.max() - xs.min()) / cell)))
        ny = max(1, int(math.ceil((ys.max() - ys.min()) / cell)))
        cx = self.origin[0] + (np.arange(nx) + 0.5) * cell
        cy = self.origin[1] + (np.arange(ny) + 0.5) * cell
        gx, gy = np.meshgrid(cx, cy, indexing='ij')
        clear = room.clearance(gx, gy) > margin
        self.free = np.zeros((nx, ny), bool)
        start = self.index(*room.start_pose[:2])
        if start is None or not clear[start]:
            self.free = clear                  # no reachable start: every clear cell
            return
        self.free[start] = True
        todo = deque([start])
        while todo:
            i, j = todo.popleft()
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                a, b = i + di, j + dj
                if not (0 <= a < nx and 0 <= b < ny) or self.free[a, b] or not clear[a, b]:
                    continue
                # a wall between the two centres separates them
                t, _, _ = room.ray_hits(cx[i], cy[j], [cx[a] - cx[i]], [cy[b] - cy[j]])
                if t[0] > 1.0:
                    self.free[a, b] = True
                    todo.append((a, b))

    @property
    def cells(self):
        """Return the number of free cells."""
        return int(self.free.sum())

    def index(self, x, y):
        """Return the (i, j) cell of a point, or None outside the grid."""
        i = int(math.floor((x - self.origin[0]) / self.cell))
        j = int(math.floor((y - self.origin[1]) / self.cell))
        nx, ny = self.free.shape
        return (i, j) if 0 <= i < nx and 0 <= j < ny else None

    def coverage(self, x, y):
        """Return the share of free cells that the track (x[k], y[k]) in metres visits."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        ok = np.isfinite(x) & np.isfinite(y)
        i = np.floor((x[ok] - self.origin[0]) / self.cell).astype(int)
        j = np.floor((y[ok] - self.origin[1]) / self.cell).astype(int)
        nx, ny = self.free.shape
        inside = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
        visited = np.zeros_like(self.free)
        visited[i[inside], j[inside]] = True
        return float((visited & self.free).sum() / max(self.cells, 1))
