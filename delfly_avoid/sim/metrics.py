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
into the figures every table reports (the batch, the ablation, the tuner).

Two more say how a flight went between collisions: :func:`distance_flown` (m, relaunch
jumps left out; the literature's metres between collisions) and
:func:`circling_fraction`, the share of the flight spent in stretches of at least
``CIRCLE_HOLD_S`` that stay within ``CIRCLE_RADIUS`` of their own mean position (a MAV
circling in a corner or at the end of a corridor). No rclpy.
"""

from collections import deque
import math

import numpy as np

from .vehicle import HALF_SPAN

CELL = 0.5      # m
JUMP_M = 0.5            # m: a step this long between two frames is a relaunch, not flight
CIRCLE_RADIUS = 1.0     # m: a stretch that stays within this of its mean position ...
CIRCLE_HOLD_S = 10.0    # s: ... for at least this long is circling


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
    out = {'collisions_per_min': sum(s['collisions'] for s in summaries) / minutes,
           'turns_per_min': sum(s['turns'] for s in summaries) / minutes,
           'turning_fraction': sum(s['turning_fraction'] for s in summaries) / n,
           'coverage': sum(s['coverage'] for s in summaries) / n,
           'closest_m': min((s['closest_approach_m'] for s in summaries), default=math.nan),
           'flights': len(summaries)}
    if summaries and all('distance_m' in s for s in summaries):   # Flight.measures()
        collisions = sum(s['collisions'] for s in summaries)
        distance = sum(s['distance_m'] for s in summaries)
        out['m_per_collision'] = distance / collisions if collisions else math.inf
    if summaries and all('circling_fraction' in s for s in summaries):
        out['circling_fraction'] = sum(s['circling_fraction'] for s in summaries) / n
    return out


def per_room(summaries, key='room'):
    """Return {room: :func:`rates` of its flights}, rooms in the order first flown."""
    rooms = dict.fromkeys(s[key] for s in summaries)
    return {r: rates([s for s in summaries if s[key] == r]) for r in rooms}


def distance_flown(x, y, jump=JUMP_M):
    """Return the length (m) of a track of positions (m), steps longer than ``jump`` left out."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    steps = np.hypot(np.diff(x), np.diff(y))
    return float(steps[np.isfinite(steps) & (steps <= jump)].sum())


def circling_fraction(t, x, y, radius=CIRCLE_RADIUS, hold_s=CIRCLE_HOLD_S):
    """
    Return the share of a track's frames that lie in a stretch of circling.

    A stretch of ``hold_s`` s (on the frames' times ``t``) circles when every position in
    it lies within ``radius`` m of the stretch's mean position; a frame counts when any
    such stretch holds it. A track shorter than ``hold_s`` never circles.

    Parameters
    ----------
    t, x, y : array_like
        The frames' times (s, evenly spaced) and positions (m).
    radius : float
        m.
    hold_s : float
        s.

    Returns
    -------
    float
        In [0, 1].

    """
    t, xy = np.asarray(t, float), np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    n = len(t)
    if n < 2:
        return 0.0
    w = int(round(hold_s / float(np.median(np.diff(t))))) + 1     # frames in a stretch
    if w > n:
        return 0.0
    windows = np.lib.stride_tricks.sliding_window_view(xy, w, axis=0)   # (n-w+1, 2, w)
    centre = windows.mean(axis=2, keepdims=True)
    reach = np.sqrt(((windows - centre) ** 2).sum(axis=1)).max(axis=1)
    starts = np.flatnonzero(reach <= radius)
    covered = np.zeros(n + 1, int)
    np.add.at(covered, starts, 1)
    np.add.at(covered, starts + w, -1)
    return float((np.cumsum(covered)[:n] > 0).mean())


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
