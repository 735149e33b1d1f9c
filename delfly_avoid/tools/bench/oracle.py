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
What perfect perception reaches: the package's vehicle flown on the simulator's truth.

    python3 -m delfly_avoid.tools.bench.oracle [--rooms generated:30-89] [--seeds 1]
        [--duration 60] [--seen-s 3 6 10 20]

No camera and no cue: each frame the oracle knows the true time-to-impact along the
heading and the free distance along any bearing (the room's ray cast). It detects a wall
when the time-to-impact is below ``detect_s`` (with ``width_m``, the least of three
parallel rays, the centre's and two ``width_m`` to either side: the body's path, not
only its centre line), and turns to the side whose free distance at +-``look_deg`` is
larger (``look_deg`` 0 = always right, as the paper's c = -0.8). With ``seen_s`` > 0 the
free distances come not from the room but from what the camera saw (:class:`SeenWalls`:
the wall points in its field of view over the last ``seen_s``, held in the room's frame,
a map with perfect perception and perfect odometry, or with ``seen_moving`` False kept at
the heading they were seen at, as a polar map's bins); a bearing it has not seen falls
back to the edges of the view of the moment. It turns with the short turn
that the study on the three shipped rooms found (at least ``turn_min_s`` 0.533 s, on
while detected, at most ``turn_max_s`` 0.941 s, |command| 0.813), or with ``clear_s`` at
``command`` until the path ahead is free for ``clear_s`` of flight. The same vehicle
model, drafts, start poses and collision rule as every flight
(:mod:`delfly_avoid.sim.vehicle`).

It prints, per oracle, collisions a minute (mean over the flights, 90th-percentile and
worst room), turning fraction and coverage: a bound on what a controller of that form
can reach with cues that were never wrong. The camera sees +-30.65 deg (61.3 deg
horizontal field of view): ``look_deg`` 30 is the most a side judged from the image of
the moment can know, 60 needs what was seen before: the last two take it from what the
view saw (``seen_s``), held in the room (the most a map of the view can hold) or at its
heading. Nothing is asserted here; the figures are in docs/results.md.
"""

import argparse
from dataclasses import dataclass, replace
import math
import sys

import numpy as np

from .truth import path_distance
from ..cli import rooms as room_specs, seeds as seed_list
from ...control.polar_map import wrap
from ...sim.lockstep import cached_room
from ...sim.metrics import circling_fraction, distance_flown, FreeFloor, turning_fraction
from ...sim.vehicle import Vehicle, VehicleConfig
from ...vision.lens import FOV_HORIZONTAL_DEG

# the short turn of tune_controller's study on the three shipped rooms
SHORT_TURN = {'command': 0.813, 'turn_min_s': 0.533, 'turn_max_s': 0.941}


class SeenWalls:
    """
    The wall points the camera saw over the last ``keep_s``, in the room's frame.

    What a map fed by perfect perception holds with perfect odometry: each frame, the true
    hits of ``rays`` rays across the lens's field of view (``fov_deg``, deg); the free
    distance along a bearing is the nearest kept point within ``cone_deg`` of it. With
    ``moving`` False each hit keeps the heading and the range it was seen at instead, as a
    polar map's bins do (the MAV's flight since then not taken into account).

    Parameters
    ----------
    keep_s : float
        How long a point seen is kept (s).
    fov_deg : float
        The camera's horizontal field of view (deg).
    rays : int
        Rays cast across it a frame.
    cone_deg : float
        The half-width (deg) of the cone round a bearing whose kept points count.
    moving : bool
        Hold each hit where it was in the room (True) or at its heading and range.

    """

    def __init__(self, keep_s, fov_deg=FOV_HORIZONTAL_DEG, rays=121, cone_deg=3.0,
                 moving=True):
        self.keep_s, self.cone = float(keep_s), math.radians(cone_deg)
        half = math.radians(fov_deg) / 2
        self.bearings = np.linspace(-half, half, rays)
        self.moving = bool(moving)
        # each frame's hits: (stamp s, x m, y m), or (stamp, heading rad, range m)
        self.frames = []

    def see(self, room, state, t):
        """Keep the true hits of the view at pose ``state`` (stamp ``t``, s)."""
        b = state.yaw + self.bearings
        d, _, _ = room.ray_hits(state.x, state.y, np.cos(b), np.sin(b))
        ok = np.isfinite(d)
        if self.moving:
            self.frames.append((t, state.x + d[ok] * np.cos(b[ok]),
                                state.y + d[ok] * np.sin(b[ok])))
        else:
            self.frames.append((t, b[ok], d[ok]))
        while self.frames and self.frames[0][0] < t - self.keep_s - 1e-9:
            self.frames.pop(0)

    def free_distance(self, x, y, bearing):
        """Return the distance (m) to the nearest kept point near ``bearing`` (rad), NaN unseen."""
        if not self.frames:
            return math.nan
        a = np.concatenate([f[1] for f in self.frames])
        b = np.concatenate([f[2] for f in self.frames])
        if self.moving:
            a, b = np.arctan2(b - y, a - x), np.hypot(a - x, b - y)
        off = np.abs(wrap(a - bearing))
        near = off <= self.cone
        return float(np.min(b[near])) if near.any() else math.nan


@dataclass
class Oracle:
    """One oracle controller: when it detects, which side it takes, how it turns."""

    detect_s: float = 2.0                 # s: true time-to-impact that starts a turn
    look_deg: float = 30.0                # deg: the bearings compared; 0 = always right
    width_m: float = 0.0                  # m: the side rays' offset (0 = the centre ray only)
    clear_s: float = 0.0                  # s: turn until the path is free this long (0 = short)
    command: float = SHORT_TURN['command']
    turn_min_s: float = SHORT_TURN['turn_min_s']
    turn_max_s: float = SHORT_TURN['turn_max_s']
    side_memory_s: float = 0.0            # s: a turn this soon after the last keeps its side
    seen_s: float = 0.0                   # s: the side from what was seen so long (0: room)
    seen_moving: bool = True              # ... held where it was (False: at its heading)

    def side(self, room, state, seen=None):
        """
        Return -1 (right) or +1 (left): the freer of the bearings +-look_deg.

        From the room itself, or, given ``seen`` (:class:`SeenWalls`), from what the camera
        saw; when either bearing was not seen, from the edges of the view of the moment.
        """
        if self.look_deg <= 0:
            return -1
        a = math.radians(self.look_deg)
        if seen is None:
            left = room.distance_ahead(state.x, state.y, state.yaw + a)
            right = room.distance_ahead(state.x, state.y, state.yaw - a)
        else:
            left = seen.free_distance(state.x, state.y, state.yaw + a)
            right = seen.free_distance(state.x, state.y, state.yaw - a)
            if math.isnan(left) or math.isnan(right):
                edge = float(seen.bearings[-1])
                left = room.distance_ahead(state.x, state.y, state.yaw + edge)
                right = room.distance_ahead(state.x, state.y, state.yaw - edge)
        return 1 if left > right else -1

    def time_to_impact(self, room, state, speed):
        """Return the true time-to-impact (s) of the centre line, or of the body's path."""
        return path_distance(room, state, self.width_m) / speed


# the detection and clear times of the last three were chosen on generated:30-89 (seed 1)
_UNTIL_CLEAR = {'command': 1.0, 'width_m': 0.25}
ORACLES = {
    'always right, short turn, detect 2 s': Oracle(look_deg=0.0),
    'side from +-30 deg (in view), short turn, 2 s': Oracle(),
    'the same, on the path of the body (+-0.25 m)': Oracle(width_m=0.25),
    'in view, path, full rudder until 3 s are free, detect 3 s': Oracle(
        detect_s=3.0, clear_s=3.0, **_UNTIL_CLEAR),
    'in view, path, full rudder until 5 s are free, detect 3 s': Oracle(
        detect_s=3.0, clear_s=5.0, **_UNTIL_CLEAR),
    'side from +-60 deg (out of view), path, until 4 s free, 2.5 s': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, **_UNTIL_CLEAR),
    # seen_s chosen on generated:30-89 and generated:FAMILY:0-9 (3, 6, 10, 20 s)
    'the same, +-60 deg from what the view saw (a map)': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, seen_s=10.0, **_UNTIL_CLEAR),
    'the same, what was seen kept at its heading (a polar map)': Oracle(
        detect_s=2.5, look_deg=60.0, clear_s=4.0, seen_s=10.0, seen_moving=False,
        **_UNTIL_CLEAR),
}


def fly(room, seed, oracle, duration=60.0, fps=30.0, floor=None):
    """
    Fly one seeded flight under an oracle; return collisions, turning fraction, coverage.

    Parameters
    ----------
    room : Room
        The room (:func:`delfly_avoid.sim.world.load_room`).
    seed : int
        The vehicle's seed (start pose, drafts), as in every flight of that seed.
    oracle : Oracle
        The controller.
    duration, fps : float
        Flight time (s) and control rate (Hz).
    floor : FreeFloor, optional
        The room's free floor for the coverage (built here when not given).

    Returns
    -------
    dict
        ``collisions``, ``collisions_per_min``, ``turns``, ``flight_time_s``,
        ``turning_fraction``, ``coverage``, ``distance_m`` and ``circling_fraction``
        (``Flight.measures``'), and the ``commands`` of every frame.

    """
    vehicle = Vehicle(room, VehicleConfig(), seed=seed)
    speed = vehicle.config.speed
    dt = 1.0 / fps
    n = int(round(duration * fps))
    xs, ys, commands = np.empty(n), np.empty(n), np.empty(n)
    collisions, turns, turn_start, turn_end, sign = 0, 0, None, -math.inf, -1
    seen = SeenWalls(oracle.seen_s, moving=oracle.seen_moving) if oracle.seen_s > 0 else None
    for k in range(n):
        t, s = k * dt, vehicle.state
        if seen is not None:
            seen.see(room, s, t)
        tti = oracle.time_to_impact(room, s, speed)
        detected = tti < oracle.detect_s
        if turn_start is None and detected:
            if not (oracle.side_memory_s > 0 and t - turn_end <= oracle.side_memory_s):
                sign = oracle.side(room, s, seen)
            turn_start, turns = t, turns + 1
        elif turn_start is not None:
            elapsed = t - turn_start
            if oracle.clear_s > 0:
                done = tti > oracle.clear_s
            else:
                done = (not detected and elapsed >= oracle.turn_min_s - 1e-9) or \
                    elapsed >= oracle.turn_max_s - 1e-9
            if done:
                turn_start, turn_end = None, t
        command = sign * oracle.command if turn_start is not None else 0.0
        xs[k], ys[k], commands[k] = s.x, s.y, command
        vehicle.step(command, dt)
        if vehicle.collided():                    # caught and launched again, as World does
            collisions += 1
            vehicle.state = vehicle.launch()
            turn_start = None
    times = np.arange(n) * dt
    return {'collisions': collisions, 'collisions_per_min': collisions / (duration / 60.0),
            'turns': turns, 'flight_time_s': round(float(times[-1]), 2) if n else 0.0,
            'turning_fraction': turning_fraction(commands),
            'coverage': (floor or FreeFloor(room)).coverage(xs, ys),
            'distance_m': round(distance_flown(xs, ys), 3),
            'circling_fraction': round(circling_fraction(times, xs, ys), 4),
            'commands': commands}


def fly_room(item):
    """
    Fly every oracle in one room (``(room spec, seed, duration)``); return their summaries.

    One summary a flight, as ``fly_job``'s: the room's spec, its family, the oracle as the
    ``label``, and :func:`fly`'s figures (the commands left out).
    """
    from ...sim import generator
    spec, seed, duration = item
    room = cached_room(spec)
    floor = FreeFloor(room)
    generated = generator.of_spec(spec)
    family = generated[1] if generated else room.name
    out = []
    for label, oracle in ORACLES.items():
        f = fly(room, seed, oracle, duration, floor=floor)
        f.pop('commands')
        out.append({'room': room.name, 'family': family, 'seed': seed, 'label': label,
                    'controller': 'oracle', 'cues': 'truth', 'closest_approach_m': math.nan,
                    **{k: (round(v, 4) if isinstance(v, float) else v)
                       for k, v in f.items()}})
    return out


def table(rooms, seeds, oracles=None, duration=60.0):
    """Return one row per oracle: collisions a minute (mean, p90 and worst room), etc."""
    rooms = [cached_room(spec) for spec in rooms]
    floors = [FreeFloor(room) for room in rooms]        # one per room, for every flight
    rows = []
    for label, oracle in (oracles or ORACLES).items():
        per_room, turning, coverage = [], [], []
        for room, floor in zip(rooms, floors):
            flights = [fly(room, s, oracle, duration, floor=floor) for s in seeds]
            per_room.append(np.mean([f['collisions_per_min'] for f in flights]))
            turning += [f['turning_fraction'] for f in flights]
            coverage += [f['coverage'] for f in flights]
        rows.append({'oracle': label, 'collisions_per_min': float(np.mean(per_room)),
                     'p90_room': float(np.percentile(per_room, 90)),
                     'worst_room': float(np.max(per_room)),
                     'turning_fraction': float(np.mean(turning)),
                     'coverage': float(np.mean(coverage))})
    return rows


def markdown(rows, label, title=None):
    """Return the lines of a Markdown table of ``rows`` (:func:`table`'s), by ``label``."""
    lines = [f'| {title or label} | collisions / min | p90 room | worst room | turning | '
             'coverage |', '|---|---|---|---|---|---|']
    for r in rows:
        lines.append(f'| {r[label]} | {r["collisions_per_min"]:.2f} | {r["p90_room"]:.2f} | '
                     f'{r["worst_room"]:.2f} | {r["turning_fraction"]:.3f} | '
                     f'{r["coverage"]:.3f} |')
    return lines


def parser():
    """Return the command line's options (the results' oracle study reads them too)."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--rooms', nargs='+', default=['generated:30-89'])
    ap.add_argument('--seeds', type=seed_list, default=[1])
    ap.add_argument('--duration', type=float, default=60.0)
    ap.add_argument('--seen-s', type=float, nargs='+', default=None, metavar='S',
                    help='fly the oracles that take the side from what was seen with each '
                    'of these keeps (s) instead of their own')
    return ap


def with_keeps(keeps, oracles=None):
    """Return the oracles, each one that keeps what was seen once per keep (s) of ``keeps``."""
    out = {}
    for label, oracle in (oracles or ORACLES).items():
        if oracle.seen_s > 0 and keeps:
            out.update({f'{label} [{s:g} s]': replace(oracle, seen_s=s) for s in keeps})
        else:
            out[label] = oracle
    return out


def main(argv=None):
    """Command-line entry point."""
    args = parser().parse_args(argv)
    rooms = list(room_specs(args.rooms).values())
    print(f'{len(rooms)} rooms x seeds {args.seeds}, {args.duration:.0f} s each\n')
    oracles = with_keeps(args.seen_s)
    for line in markdown(table(rooms, args.seeds, oracles, args.duration), 'oracle'):
        print(line, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
