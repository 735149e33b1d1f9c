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
How much of the side the camera sees: the optic-flow halves and the bearings, against truth.

    python3 -m delfly_avoid.tools.bench.halves [--rooms generated:30-59] [--seeds 1]
        [--set NAME=VALUE ...] [--jobs 2]

Flies the shipped controller in-process (the flights of ``batch --engine inprocess``)
and measures two things on those flights:

* **The halves against their truth.** On the images where the true halves' nearness
  (1 / their time-to-impact, :func:`~delfly_avoid.sim.truth.true_halves`, 1/s)
  differs by more than DIFFERENCE and the nearer half is within NEAR_S, the share of
  images where the camera's halves (``tau_left``, ``tau_right``) call the same half
  nearer, in straight flight and in turns (rudder over).
* **What a bearing tells of the side.** At every turn start where the true free distance
  at +-SIDE_BEARING_DEG differs by at least SIDE_DIFFERENCE_M (the out-of-view oracle's
  side), the share of turns where the true free distance at +-b deg is larger on the
  same side, for b in BEARINGS_DEG: how much of the side a camera seeing +-b would know.

A probe of the simulator's truth, never a flight mode. The figures are in docs/results.md.
"""

import sys

import numpy as np

from .truth_cues import flight_arguments, flights_of
from ...runs import FlightJob, fly_many
from ...runs.cluster import scheduler_client
from ...sim.lockstep import fly
from ...sim.truth import true_halves

DIFFERENCE = 0.3            # 1/s: true halves that differ by more than this ...
NEAR_S = 2.0                # s: ... with the nearer within this: the images judged
SIDE_BEARING_DEG = 60.0     # deg: the side a turn should take: the freer at +-this ...
SIDE_DIFFERENCE_M = 0.5     # m: ... where the two differ by at least this
BEARINGS_DEG = (15.3, 23.0, 30.0, 45.0)


def free_distances(room, x, y, yaw, bearings):
    """Return the free distance (m) from (x, y) at yaw + each bearing (rad), one ray cast."""
    b = yaw + np.asarray(bearings, float)
    t, _, _ = room.ray_hits(x, y, np.cos(b), np.sin(b))
    return np.asarray(t, float)


def nearness(tau):
    """Return 1 / tau (1/s) of approaching halves, 0 of receding, NaN of unknown (on arrays)."""
    tau = np.asarray(tau, float)
    with np.errstate(divide='ignore', invalid='ignore'):
        return np.where(tau > 0, 1.0 / tau, np.where(np.isnan(tau), np.nan, 0.0))


def measure(flight):
    """
    Return one flight's counts: {'straight' | 'turning': (agree, judged), bearing: (...)}.

    The bearings' keys are their degrees (BEARINGS_DEG, and SIDE_BEARING_DEG itself, which
    agrees with itself at every judged turn).
    """
    room, r = flight.room, flight.rows
    speed = flight.config.vehicle.speed
    true = nearness([true_halves(room, x, y, yaw, speed)          # (n, 2): left, right
                     for x, y, yaw in zip(r['x'], r['y'], r['yaw'])])
    seen = np.column_stack([nearness(r['tau_left']), nearness(r['tau_right'])])
    d_true, d_seen = true[:, 0] - true[:, 1], seen[:, 0] - seen[:, 1]
    judged = (np.abs(d_true) > DIFFERENCE) & (true.max(1) > 1.0 / NEAR_S) & np.isfinite(d_seen)
    agree = np.sign(d_true) == np.sign(d_seen)
    out = {}
    for name, m in (('straight', judged & (r['command'] == 0)),
                    ('turning', judged & (r['command'] != 0))):
        out[name] = (int((agree & m).sum()), int(m.sum()))
    bearings = (*BEARINGS_DEG, SIDE_BEARING_DEG)
    dt = 1.0 / flight.config.fps
    for b in bearings:
        out[b] = (0, 0)
    rad = np.radians(np.repeat(bearings, 2) * np.tile([1.0, -1.0], len(bearings)))
    for turn in flight.turns:
        k = int(round(turn['stamp'] / dt))
        free = free_distances(room, r['x'][k], r['y'][k], r['yaw'][k], rad).reshape(-1, 2)
        side = free[-1, 0] - free[-1, 1]
        if abs(side) < SIDE_DIFFERENCE_M:
            continue
        for b, (left, right) in zip(bearings, free):
            a, n = out[b]
            out[b] = (a + int(np.sign(left - right) == np.sign(side)), n + 1)
    return out


def _measure(job):
    return measure(fly(job.config))


def table(rooms, seeds, control=None, duration=60.0, jobs=2, client=None):
    """Return the counts summed over the flights ({key: (agree, judged)}, :func:`measure`)."""
    work = [FlightJob(spec, seed, duration, dict(control or {})) for spec in rooms
            for seed in seeds]
    total = {}

    def record(_k, counts):
        for key, (a, n) in counts.items():
            a0, n0 = total.get(key, (0, 0))
            total[key] = (a0 + a, n0 + n)
    if fly_many(_measure, work, record, client=client, workers=jobs, desc='flights'):
        raise KeyboardInterrupt
    return total


def markdown(total):
    """Return the lines of the two Markdown tables of :func:`table`'s counts."""
    def share(key):
        a, n = total.get(key, (0, 0))
        return f'{a / n:.2f}' if n else '-', n
    lines = ['| images (true halves differ) | camera halves agree | images |', '|---|---|---|']
    for name in ('straight', 'turning'):
        lines.append('| {} | {} | {} |'.format(name, *share(name)))
    lines += ['', f'| true free distance at +-b deg | the +-{SIDE_BEARING_DEG:g} deg side | '
              'turns |', '|---|---|---|']
    for b in BEARINGS_DEG:
        lines.append('| {:g} | {} | {} |'.format(b, *share(b)))
    return lines


def main(argv=None):
    """Command-line entry point."""
    args = flight_arguments(__doc__).parse_args(argv)
    rooms, control = flights_of(args)
    with scheduler_client(args.scheduler) as client:
        total = table(rooms, args.seeds, control, args.duration, args.jobs, client)
    for line in markdown(total):
        print(line, flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
