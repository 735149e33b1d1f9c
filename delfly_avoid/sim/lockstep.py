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
The flight loop: one simulated flight, frame by frame, without ROS, whoever pilots it.

Every frame the pilot (:class:`Pilot`) sees the world and gives a rudder command; the
vehicle flies it from the next frame on (one frame of latency, as over the radio), a
collision relaunches it (:class:`~.world.World`), and the frame's pose, truth, cues and
command are recorded. The package's pilot, :class:`CameraPilot`, runs the same cores the
nodes run: render -> degrade -> optic flow (every frame) and texton entropy (13 Hz, on
frame times) -> the cue table's cues (``cues.feed``: the ``compute`` of every row, as the
nodes publish them) -> rudder controller, its command sent over the radio (an RC
override's whole microseconds); it gives the same turns as the nodes in lock-step (a
test). An oracle (:mod:`.oracle`) is a pilot fed the truth, flown by this same loop.
Deterministic for a seed, and faster than real time. No rclpy.
"""

from dataclasses import dataclass, field
import functools
import math
import os
from typing import Protocol

import numpy as np

from .mav_vehicle import over_the_radio
from .metrics import circling_fraction, distance_flown, FreeFloor, turning_fraction
from .vehicle import VehicleConfig
from .world import load_room, Room, World
from ..base.timing import RateGate
from ..control import ControlConfig, RudderController
from ..control.config import CUES
from ..control.policy import TURNING
from ..cues import feed
from ..vision.lens import camera_lens, LENSES
from ..vision.optic_flow import FlowConfig, OpticFlow
from ..vision.textons import default_dictionary_path, TextonConfig, TextonDictionary, TextonEntropy


@dataclass
class FlightConfig:
    """One simulated flight."""

    room: str = 'office'      # a name, a room file or a generated spec (or a Room)
    duration: float = 60.0
    seed: int = 1
    degradation: float = 0.5
    cues: str = 'both'                                 # control.config.CUES
    fps: float = 30.0
    lens: str = 'delfly'                               # lens.LENSES: the camera's lens
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    control: dict = field(default_factory=dict)       # overrides of rudder_controller params
    flow: dict = field(default_factory=dict)          # overrides of optic_flow params
    samples: int = TextonConfig.samples
    pilot: object = None      # who flies it: a callable of this config giving a Pilot
    #                           (None: the package's CameraPilot; an oracle: sim/oracle.py)


@dataclass
class Flight:
    """The record of a flight: per-frame arrays plus the events."""

    room: object
    rows: dict
    turns: list
    collisions: list
    config: FlightConfig

    def summary(self):
        """Return flight time, collisions, turns by cue and the closest approach to a wall."""
        r = self.rows
        minutes = max(r['t'][-1] - r['t'][0], 1e-9) / 60.0 if len(r['t']) else 1e-9
        by_cue = {}
        for turn in self.turns:
            key = '+'.join(turn['cues'])
            by_cue[key] = by_cue.get(key, 0) + 1
        return {
            'room': self.room.name, 'cues': self.config.cues, 'seed': self.config.seed,
            'flight_time_s': round(float(r['t'][-1]) if len(r['t']) else 0.0, 2),
            'collisions': len(self.collisions), 'turns': len(self.turns),
            'turns_by_cue': by_cue,
            'collisions_per_min': round(len(self.collisions) / minutes, 3),
            'turns_per_min': round(len(self.turns) / minutes, 3),
            'closest_approach_m': round(float(np.min(r['clearance'])), 3),
            'turning_fraction': round(turning_fraction(r['turn_command']), 4),
            'coverage': round(FreeFloor(self.room).coverage(r['x'], r['y']), 4),
        }

    def measures(self):
        """Return how the flight went between collisions: metres flown and circling share."""
        r = self.rows
        return {'distance_m': round(distance_flown(r['x'], r['y']), 3),
                'circling_fraction': round(circling_fraction(r['t'], r['x'], r['y']), 4)}


@functools.lru_cache(maxsize=8)
def _room(name_or_path, _stamp):
    return load_room(name_or_path)


def cached_room(name_or_path):
    """
    Return the Room of a name or file, loaded once per process while the file stands.

    Building a room's textures takes about 0.5 s, a tenth of a minute's flight; a worker
    that flies many flights in the same room builds them once. A room is read, never
    changed, by a flight.
    """
    try:
        st = os.stat(name_or_path)
        stamp = (st.st_mtime_ns, st.st_size)
    except (OSError, TypeError, ValueError):
        stamp = None                      # a built-in name
    return _room(name_or_path, stamp)


def cue_cores(cfg):
    """
    Return the cores a flight runs, as the nodes would with their defaults and ``cfg``.

    (optic flow, texton entropy, texton_entropy's rate gate, half samples, the rudder
    controller or None when the cue selection flies without one).
    """
    flow = OpticFlow(FlowConfig.from_params({**LENSES[cfg.lens], **cfg.flow}))
    tex_cfg = TextonConfig()
    ctl = None
    if CUES[cfg.cues] is not None:    # the controller's lens is the optic flow's
        lens = {'fov_horizontal_deg': flow.config.fov_horizontal_deg}
        ctl = RudderController(ControlConfig.from_params({**CUES[cfg.cues], **lens,
                                                          **cfg.control}))
    # the appearance per column only where the policy reads it (it costs its own samples)
    columns = tex_cfg.profile_columns if ctl is not None and \
        'appearance_columns' in ctl.policy.needs else 0
    tex = TextonEntropy(TextonDictionary.load(default_dictionary_path()), cfg.samples,
                        tex_cfg.image_width, tex_cfg.image_height, seed=cfg.seed,
                        columns=columns, fov_horizontal_deg=flow.config.fov_horizontal_deg)
    return flow, tex, RateGate(tex_cfg.rate_hz), tex_cfg.half_samples, ctl


class Pilot(Protocol):
    """
    Who flies a flight: sees the world each frame and gives the rudder command.

    ``sees``: it needs the camera's frames (``World.frame``; else the world is not
    rendered); ``radio``: its command goes over the radio (an RC override's whole
    microseconds) rather than straight to the vehicle.
    """

    sees: bool
    radio: bool

    def step(self, world, t):
        """Return (command, turning, event dict or None, {cue: value}) for the frame at t (s)."""

    def relaunched(self):
        """Take the relaunch after a collision (what the pilot can know of it)."""


class CameraPilot:
    """
    The package's pilot: the camera's cues, as the nodes compute them, and the controller.

    The cores of the nodes with their defaults and the flight's overrides
    (:func:`cue_cores`); no controller when the cue selection flies without one (the
    rudder stays centred).
    """

    sees = True
    radio = True

    def __init__(self, cfg):
        self.flow, self.tex, self.gate, self.half_samples, self.ctl = cue_cores(cfg)
        self.entropy, self.halves = math.nan, (math.nan, math.nan)
        self.command, self.turning = 0.0, False

    def estimate(self, world, t):
        """Return the optic flow's estimate of the newest frame."""
        return self.flow.update(world.frame, t)

    def step(self, world, t):
        """Return this frame's command, turn state, new turn's event and cues."""
        gray = world.frame
        est = self.estimate(world, t)
        outputs = [('optic_flow', self.flow.output(gray, est))]
        if self.gate.due(t):
            appearance = self.tex.output(gray, self.half_samples)
            outputs.append(('appearance', appearance))
            self.entropy, self.halves = appearance.entropy, appearance.halves or self.halves
        cues = {'tau': est.tau, 'tau_sigma': est.tau_sigma, 'entropy': self.entropy,
                'yaw_rate': est.yaw_rate, 'tau_left': est.tau_left,
                'tau_right': est.tau_right, 'entropy_left': self.halves[0],
                'entropy_right': self.halves[1]}
        event = None
        if self.ctl is not None:
            for source, output in outputs:        # as the nodes send them: cues.feed
                feed(self.ctl, t, source, output)
            d = self.ctl.step(t)
            self.command = 0.0 if d.command is None else d.command
            self.turning = d.state == TURNING
            if d.event is not None:
                event = d.event.as_dict()
        return self.command, self.turning, event, cues

    def relaunched(self):
        """
        Take nothing of it: the nodes cannot know of the catch.

        The optic flow is not reset, as the optic_flow node's is not: both see the same
        jump in the images and decide the same.
        """


ROW_KEYS = ('t', 'x', 'y', 'yaw', 'yaw_rate_true', 'tti_true', 'distance_ahead', 'clearance',
            'tau', 'tau_sigma', 'entropy', 'yaw_rate', 'tau_left', 'tau_right', 'entropy_left',
            'entropy_right', 'command', 'turn_command')


def fly(cfg):
    """
    Fly one seeded flight in lock-step, without ROS.

    Parameters
    ----------
    cfg : FlightConfig
        The room, duration (s), seed, degradation, cue selection, frame rate (Hz), the
        overrides of the rudder_controller and optic_flow parameters, and the pilot
        (the package's camera and controller unless given).

    Returns
    -------
    Flight
        Per-frame rows (time s, pose m and rad, truth, cues, command), the turns started
        and the collisions; the same seed gives the same flight.

    """
    room = cfg.room if isinstance(cfg.room, Room) else cached_room(cfg.room)
    pilot = (cfg.pilot or CameraPilot)(cfg)
    world = World(room, cfg.vehicle, seed=cfg.seed, degradation=cfg.degradation, fps=cfg.fps,
                  lens=camera_lens(cfg.lens), render=pilot.sees)
    vehicle = world.vehicle
    dt = 1.0 / cfg.fps
    n = int(round(cfg.duration * cfg.fps))
    rows = {k: np.full(n, np.nan) for k in ROW_KEYS}
    turns, collisions = [], []
    for k in range(n):
        t = k * dt
        s = vehicle.state
        command, turning, event, cues = pilot.step(world, t)
        if event is not None:
            turns.append({**event, 'x': s.x, 'y': s.y})
        ahead = vehicle.distance_ahead()                 # Vehicle.time_to_impact's, cast once
        speed = vehicle.config.speed
        rows_k = {'t': t, 'x': s.x, 'y': s.y, 'yaw': s.yaw,
                  'yaw_rate_true': vehicle.total_yaw_rate(),
                  'tti_true': ahead / speed if speed > 0 else math.inf, 'distance_ahead': ahead,
                  'clearance': room.clearance(s.x, s.y), **cues, 'command': command,
                  # a turn's command (0 in straight flight, where a weave may move the rudder)
                  'turn_command': command if turning else 0.0}
        for key, v in rows_k.items():
            rows[key][k] = v
        # applied from the next frame on, as the vehicle end gets it
        collision = world.step(over_the_radio(command) if pilot.radio else command)
        if collision is not None:                        # caught and launched again
            collisions.append({'t': t + dt, 'x': collision['x'], 'y': collision['y']})
            pilot.relaunched()
    return Flight(room, rows, turns, collisions, cfg)
