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
The paper's avoidance policy (sec. 4, fig. 6): detection rule, yaw gate, open-loop turn.

While flying straight (command 0) a collision is detected when
(0 <= tau_OF < tau_max and sigma_OF < tau_sigma_max) or TMG < entropy_threshold.
A detection starts a turn only when |yaw rate| < the gate, so the MAV does not spiral
down. A turn is an open-loop sequence of (command, duration) steps that always runs to
its end before anything new is accepted. The policy sees one image's cues at a time
(the synchroniser, :mod:`delfly_avoid.control.sync`, says which and when) and the time.
No rclpy.
"""

import math

from .config import TIME_EPS
from .decisions import Decision, direction_of, Event

STRAIGHT, TURNING = 'straight', 'turning'


def detect(cfg, tau, tau_sigma, entropy):
    """Return the cues whose condition holds (NaN never holds)."""
    fired = []
    if cfg.use_optic_flow and tau >= 0 and tau < cfg.tau_max and tau_sigma < cfg.tau_sigma_max:
        fired.append('optic_flow')      # comparisons with NaN are False
    if cfg.use_appearance and entropy < cfg.entropy_threshold:
        fired.append('appearance')
    return fired


def gate_blocks(cfg, yaw_rate):
    """Return True when |yaw rate| is at or above the gate (an unknown yaw never blocks)."""
    return math.isfinite(yaw_rate) and abs(math.degrees(yaw_rate)) >= cfg.yaw_rate_gate_deg_s


def turn_command(steps, elapsed):
    """
    Return a (commands, durations) turn's command after ``elapsed`` s, None when over.

    A step ends at its duration within TIME_EPS, so 45 frames at 30 Hz are 1.5 s.
    """
    end = 0.0
    for c, d in zip(*steps):
        end += d
        if elapsed < end - TIME_EPS:
            return c
    return None


class PaperPolicy:
    """
    Fig. 6: STRAIGHT -> TURNING -> STRAIGHT.

    :meth:`decide` takes the time and the image to decide (None when no new image is
    due); it returns a Decision without stamp or note (the synchroniser adds them).
    Images that arrive during a turn are not decided; after the turn, the next image that
    still fires starts the next turn at once ("subsequent open loop turns", sec. 4).
    """

    needs_sides = False

    def __init__(self, config):
        self.config = config
        self.state = STRAIGHT
        self.turn_start = None
        self.turn_steps = None         # the running turn's (commands, durations)
        self.turns = 0
        self.gate_blocks = 0

    def abort(self):
        """End a running turn at once (stale inputs, time running backwards)."""
        ended = self.state == TURNING
        self.state, self.turn_start, self.turn_steps = STRAIGHT, None, None
        return ended

    def decide(self, t, image):
        """Advance to time t with the image due now, or None; return the Decision."""
        cfg = self.config
        if self.state == TURNING:
            # the running turn keeps the sequence it started with; an image that arrives
            # while it runs is not decided
            c = turn_command(self.turn_steps, t - self.turn_start)
            if c is not None:
                return Decision(c, TURNING)
            self.abort()
        if image is None:
            return Decision(0.0, STRAIGHT)
        fired = detect(cfg, image.tau, image.tau_sigma, image.entropy)
        if not fired:
            return Decision(0.0, STRAIGHT)
        if gate_blocks(cfg, image.yaw_rate):
            self.gate_blocks += 1
            return Decision(0.0, STRAIGHT, detections=fired, blocked_by_gate=True)
        self.state, self.turn_start = TURNING, t
        self.turn_steps = (tuple(cfg.turn_commands), tuple(cfg.turn_durations))
        self.turns += 1
        first = next((c for c in cfg.turn_commands if c != 0), 0.0)
        event = Event(t, fired, image.values, image.stamp, direction_of(first))
        return Decision(turn_command(self.turn_steps, 0.0), TURNING, event=event,
                        detections=fired)
