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

"""Rendered camera sequences with exact ground truth (time-to-impact, yaw rate)."""

import math

import numpy as np

from .camera import Camera, Degradation
from .world import single_wall


def wall_approach(tau_start=3.0, tau_end=0.3, speed=1.0, yaw_rate_deg_s=0.0,
                  degradation=0.0, seed=0, fps=30.0, texture='noise', scale=1.5,
                  segment_s=0.5, height=1.5, incidence_deg=0.0, **degradation_kwargs):
    """
    Fly a DelFly-FOV camera at constant speed toward a fronto-parallel textured wall.

    Returns a dict of lists: ``frames`` (uint8 160 x 120), ``t`` (s), ``tau`` (true
    time-to-impact along the heading, s; negative when receding: speed < 0) and
    ``yaw_rate`` (true, rad/s, REP 103). With a yaw rate the flight is cut into segments
    of ``segment_s`` in which the heading turns at that constant rate through the wall
    normal (so the wall stays in view); segments are 2 s apart in time, which restarts
    tracking. The camera moves along its heading; ``incidence_deg`` turns the heading
    away from the wall normal (an oblique approach; tau is along the heading).
    """
    wall_x = 20.0
    room = single_wall(wall_x, texture=texture, seed=seed + 5, scale=scale)
    cam = Camera(room)
    deg = Degradation(degradation, seed=seed, frame_rate=fps, **degradation_kwargs)
    om = math.radians(yaw_rate_deg_s)
    v = abs(speed)
    dt = 1.0 / fps
    out = {'frames': [], 't': [], 'tau': [], 'yaw_rate': []}
    if om == 0.0:
        starts, seg_frames = [tau_start], int(round((tau_start - tau_end) * fps)) + 1
    else:
        seg_frames = int(round(segment_s * fps))
        starts = list(np.arange(tau_start, tau_end + segment_s - 1e-9, -segment_s))
    t0 = 0.0
    for tau0 in starts:
        psi = math.radians(incidence_deg) - om * (seg_frames - 1) * dt / 2
        x = wall_x - tau0 * v * math.cos(math.radians(incidence_deg))
        y = 0.0
        for k in range(seg_frames):
            t = t0 + k * dt
            d = room.distance_ahead(x, y, psi)
            if d / v < 0.05:
                break
            out['frames'].append(deg.apply(cam.render(x, y, height, psi), t))
            out['t'].append(t)
            out['tau'].append(d / v if speed >= 0 else -d / v)
            out['yaw_rate'].append(om)
            psi += om * dt
            step = speed * dt
            x += step * math.cos(psi)
            y += step * math.sin(psi)
        t0 = t + 2.0
    return out


def room_approaches(room, seed, count=4, degradation=0.5, speed=0.6, fps=30.0,
                    start_distance=5.5, half_span=0.14, height=1.2):
    """
    Straight flights at the walls of a room, labelled for the evaluation (sec. 3.2).

    Each flight starts at a seeded random pose from which the wall ahead is at least
    ``start_distance`` away (moved forward so that it is exactly that far), and flies
    straight at ``speed`` until the body is within ``half_span`` of a wall. The true
    time-to-contact of a frame is the distance ahead along the heading over the speed, as
    the simulator's sim/time_to_impact, and its distance is that distance ahead. Returns a
    list of evaluation.Sequence.
    """
    from ..evaluation import Sequence
    from .world import load_room
    room = load_room(room) if isinstance(room, str) else room
    rng = np.random.default_rng(seed)
    cam = Camera(room)
    xs, ys = room.segments[:, [0, 2]], room.segments[:, [1, 3]]
    out = []
    for k in range(count):
        for _ in range(10000):
            x, y = rng.uniform(xs.min(), xs.max()), rng.uniform(ys.min(), ys.max())
            yaw = rng.uniform(-math.pi, math.pi)
            d = room.distance_ahead(x, y, yaw)
            if room.clearance(x, y) > 3 * half_span and start_distance <= d < 50.0:
                break
        else:
            raise RuntimeError(f'{room.name}: no pose with {start_distance} m ahead')
        x += (d - start_distance) * math.cos(yaw)
        y += (d - start_distance) * math.sin(yaw)
        deg = Degradation(degradation, seed=seed * 1000 + k, frame_rate=fps)
        frames, t, ttc, dist = [], [], [], []
        dt = 1.0 / fps
        while room.clearance(x, y) >= half_span and len(frames) < 100000:
            tk = len(frames) * dt
            frames.append(deg.apply(cam.render(x, y, height, yaw), tk))
            t.append(tk)
            dist.append(room.distance_ahead(x, y, yaw))
            ttc.append(dist[-1] / speed)
            x += speed * dt * math.cos(yaw)
            y += speed * dt * math.sin(yaw)
        out.append(Sequence(f'sim:{room.name}:deg{degradation:g}',
                            f'{room.name}:deg{degradation:g}:seed{seed}:{k}', frames, t, ttc,
                            {'start': [round(x, 3), round(y, 3), round(math.degrees(yaw), 1)]},
                            distance=dist))
    return out
