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
DelFly II vehicle model for the simulator (no rclpy).

Constant forward speed along the heading; the pilot holds the height; the yaw rate
follows the rudder command with first-order dynamics, plus random drafts (an
Ornstein-Uhlenbeck yaw disturbance). A collision is the body coming within its
half-span (0.14 m: the DelFly II spans 28 cm) of a wall.

Forward speed: 0.6 m/s by default. The DelFly II flies indoors slowly, well below its
top speed; at 0.6 m/s the paper's tau_max of 2 s means detecting a wall about 1.2 m
ahead, and a 1.5 s turn at -0.8 rudder (about 70 deg/s) has a radius of about 0.5 m,
which fits the avoidance manoeuvres in the paper's 6 x 7 m office (fig. 7).
"""

from dataclasses import dataclass
import math

import numpy as np

HALF_SPAN = 0.14


@dataclass
class VehicleConfig:
    """Vehicle parameters (the defaults; the delfly_sim parameters take them)."""

    speed: float = 0.6
    yaw_time_constant: float = 0.3
    max_yaw_rate_deg_s: float = 90.0
    draft_deg_s: float = 4.0
    draft_time_constant: float = 1.5
    height: float = 1.2
    half_span: float = HALF_SPAN


@dataclass
class VehicleState:
    """Pose and yaw rate (REP 103: yaw counter-clockwise from x, rad)."""

    x: float
    y: float
    yaw: float
    yaw_rate: float = 0.0
    draft: float = 0.0
    z: float = 1.2


class Vehicle:
    """Integrates the model at fixed steps."""

    def __init__(self, room, config=None, seed=0, pose=None):
        self.room = room
        self.config = config or VehicleConfig()
        self.rng = np.random.default_rng(seed)
        self.state = self.launch(pose)
        self.collisions = 0

    def launch(self, pose=None):
        """Return a start state: the given pose, or the room's start pose with its spread."""
        if pose is None:
            x, y, yaw_deg = self.room.start_pose
            sx, sy, syaw = self.room.start_spread
            for _ in range(100):
                px = x + self.rng.uniform(-sx, sx)
                py = y + self.rng.uniform(-sy, sy)
                if self.room.clearance(px, py) > 3 * self.config.half_span:
                    break
            pose = (px, py, yaw_deg + self.rng.uniform(-syaw, syaw))
        return VehicleState(pose[0], pose[1], math.radians(pose[2]), z=self.config.height)

    def step(self, command, dt):
        """
        Advance by dt with a rudder command in [-1, 1] (positive = turn left).

        Parameters
        ----------
        command : float
            The rudder command in [-1, 1] (positive = turn left, REP 103).
        dt : float
            The time step (s).

        Notes
        -----
        Updates ``state`` in place: the pose (m, rad) and the yaw rate (rad/s).

        """
        c = self.config
        s = self.state
        command = max(-1.0, min(1.0, float(command)))
        target = command * math.radians(c.max_yaw_rate_deg_s)
        s.yaw_rate += (target - s.yaw_rate) * (1 - math.exp(-dt / c.yaw_time_constant))
        # drafts: Ornstein-Uhlenbeck yaw-rate disturbance with sd draft_deg_s
        a = math.exp(-dt / c.draft_time_constant)
        s.draft = a * s.draft + math.sqrt(1 - a * a) * math.radians(c.draft_deg_s) * \
            self.rng.standard_normal()
        s.yaw = (s.yaw + (s.yaw_rate + s.draft) * dt + math.pi) % (2 * math.pi) - math.pi
        s.x += c.speed * dt * math.cos(s.yaw)
        s.y += c.speed * dt * math.sin(s.yaw)

    def total_yaw_rate(self):
        """Return the true yaw rate (rad/s) including the draft."""
        return self.state.yaw_rate + self.state.draft

    def distance_ahead(self):
        """Return the distance (m) to the wall straight ahead along the heading."""
        s = self.state
        return self.room.distance_ahead(s.x, s.y, s.yaw)

    def time_to_impact(self):
        """Return the true time-to-impact along the heading (s)."""
        return self.distance_ahead() / self.config.speed if self.config.speed > 0 else math.inf

    def collided(self):
        """Return True when the body is within its half-span of a wall."""
        return self.room.clearance(self.state.x, self.state.y) < self.config.half_span
