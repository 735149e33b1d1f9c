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
Its parameters are ``paper.*`` on the rudder_controller node. No rclpy.
"""

from dataclasses import dataclass
from functools import partial

from .decisions import Decision, direction_of, Event
from .policy import (Plugin, PolicyBase, STRAIGHT, TIME_EPS, TURN_MAX_STEP_S, TURN_MAX_STEPS,
                     TURNING)
from .rules import detect, gate_blocks, Rule  # noqa: F401 (fig. 6's own, in rules.py)
from ..base.configs import config_from, field_default
from ..base.spec import Param

# The paper's literal values (sec. 4): its thresholds hold for its own dictionary and
# camera only; config/paper_literal.yaml holds them in params-file form.
LITERAL = {'tau_max': 2.0, 'tau_sigma_max': 2.0, 'entropy_threshold': 2.2,
           'yaw_rate_gate_deg_s': 12.0, 'turn_sequence': [-0.8, 1.5]}


def check_turn_sequence(value):
    """
    Return None when ``value`` is a valid [c1, d1, c2, d2, ...] turn, else the reason.

    Parameters
    ----------
    value : list of float
        [c1, d1, c2, d2, ...]: commands in [-1, 1] and durations (s).

    Returns
    -------
    str or None
        The reason it is not a turn.

    """
    if len(value) == 0 or len(value) % 2:
        return 'turn_sequence needs (command, duration) pairs: an even, non-zero length'
    if len(value) > 2 * TURN_MAX_STEPS:
        return f'turn_sequence has {len(value) // 2} steps; at most {TURN_MAX_STEPS}'
    commands, durations = value[0::2], value[1::2]
    if any(abs(c) > 1 for c in commands):
        return 'turn_sequence commands must lie in [-1, 1]'
    if any(d < 0 for d in durations) or sum(durations) <= 0:
        return 'turn_sequence durations must be >= 0 s with a positive total'
    if any(d > TURN_MAX_STEP_S for d in durations):
        return f'turn_sequence: a step lasts at most {TURN_MAX_STEP_S} s'
    return None


@dataclass
class PaperConfig:
    """
    Fig. 6's thresholds and turn (the ``paper.*`` parameters).

    The paper's values (:data:`LITERAL`), apart from two thresholds calibrated together
    for the packaged dictionary and the simulated DelFly camera (the dictionary's
    calibration record): ``entropy_threshold`` 2.557 bits (the paper: 2.2 bits, with its
    own dictionary) and ``tau_max`` 2.722 s (the paper: 2 s).
    """

    tau_max: float = 2.722             # s
    tau_sigma_max: float = 2.0         # s
    entropy_threshold: float = 2.557   # bit
    yaw_rate_gate_deg_s: float = 12.0
    turn_commands: tuple = (-0.8,)
    turn_durations: tuple = (1.5,)

    @property
    def turn_sequence(self):
        """Return the turn as the parameter holds it: [c1, d1, c2, d2, ...]."""
        return [v for pair in zip(self.turn_commands, self.turn_durations) for v in pair]

    @classmethod
    def from_params(cls, values):
        """
        Build from the policy's parameters (turn_sequence split into its two lists).

        Parameters
        ----------
        values : dict
            The policy's parameters by name (without ``paper.``).

        Returns
        -------
        PaperConfig
            The config.

        """
        cfg = config_from(cls, values)
        seq = values.get('turn_sequence')
        if seq is not None:                   # [c1, d1, c2, d2, ...]
            cfg.turn_commands = tuple(float(c) for c in seq[0::2])
            cfg.turn_durations = tuple(float(d) for d in seq[1::2])
        return cfg

    def check(self):
        """Return None when consistent, else the reason."""
        if len(self.turn_commands) != len(self.turn_durations):
            return (f'turn_commands has {len(self.turn_commands)} steps but turn_durations '
                    f'has {len(self.turn_durations)}')
        if not self.turn_commands:
            return 'the turn needs at least one step'
        if any(abs(c) > 1 for c in self.turn_commands):
            return 'turn commands must lie in [-1, 1]'
        if any(d < 0 for d in self.turn_durations) or sum(self.turn_durations) <= 0:
            return 'turn durations must be >= 0 with a positive total'
        return None


_default = partial(field_default, PaperConfig)

PARAMS = (
    Param('tau_max', _default('tau_max'),
          'Detection when 0 <= tau_OF < tau_max ... The default is calibrated with '
          'entropy_threshold (the calibration record: tau* = 2 s, FPR <= 0.2, sigma held at '
          "the paper's 2 s); the paper: 2 s (config/paper_literal.yaml).", lo=0.0,
          hi=100.0, unit='s'),
    Param('tau_sigma_max', _default('tau_sigma_max'),
          '... and sigma_OF < tau_sigma_max (paper: 2 s).', lo=0.0,
          hi=100.0, unit='s'),
    Param('entropy_threshold', _default('entropy_threshold'),
          'Detection when TMG entropy < entropy_threshold. '
          'The default is calibrated for the packaged dictionary, with tau_max (its calibration '
          "record: tau* = 2 s, FPR <= 0.2 on simulated approaches); the paper's 2.2 bits "
          'holds for its own dictionary only (config/paper_literal.yaml).', lo=0.0, hi=32.0,
          unit='bit'),
    Param('yaw_rate_gate_deg_s', _default('yaw_rate_gate_deg_s'),
          'A detection starts a turn only when |yaw rate| is '
          'below this (paper: 12 deg/s).', lo=0.0, hi=1000.0, unit='deg/s'),
    Param('turn_sequence', PaperConfig().turn_sequence,
          'Open-loop turn as (command, duration) pairs: '
          '[c1, d1, c2, d2, ...], commands in [-1, 1], durations in s (paper: -0.8 for '
          '~1.5 s). One parameter, so `ros2 param set` changes it in one step.',
          check=check_turn_sequence),
)


def turn_command(steps, elapsed):
    """
    Return a (commands, durations) turn's command after ``elapsed`` s, None when over.

    A step ends at its duration within TIME_EPS, so 45 frames at 30 Hz are 1.5 s.

    Parameters
    ----------
    steps : tuple
        (commands, durations in s) of the turn.
    elapsed : float
        The time since the turn began (s).

    Returns
    -------
    float or None
        The command in [-1, 1], None once the turn is over.

    """
    end = 0.0
    for c, d in zip(*steps):
        end += d
        if elapsed < end - TIME_EPS:
            return c
    return None


class PaperPolicy(PolicyBase):
    """
    Fig. 6: STRAIGHT -> TURNING -> STRAIGHT.

    :meth:`decide` takes the time and the image to decide (None when no new image is
    due); it returns a Decision without stamp or note (the synchroniser adds them).
    Images that arrive during a turn are not decided; after the turn, the next image that
    still fires starts the next turn at once ("subsequent open loop turns", sec. 4).
    """

    name = 'paper'

    def __init__(self, config):
        self.turn_start = None
        self.turn_steps = None         # the running turn's (commands, durations)
        super().__init__(config)

    def configured(self):
        """Take the thresholds into use (a running turn keeps its sequence)."""
        self.rule = Rule.of(self.config, self.own)

    def abort(self):
        """End a running turn at once (stale inputs, time running backwards)."""
        ended = self.state == TURNING
        self.state, self.turn_start, self.turn_steps = STRAIGHT, None, None
        return ended

    def detects(self, image):
        """Return the cues that fire on an image (fig. 6's rule), starting no turn."""
        return detect(self.rule, image.tau, image.tau_sigma, image.entropy)

    def decide(self, t, image):
        """Advance to time t with the image due now, or None; return the Decision."""
        if self.state == TURNING:
            # the running turn keeps the sequence it started with; an image that arrives
            # while it runs is not decided
            c = turn_command(self.turn_steps, t - self.turn_start)
            if c is not None:
                return Decision(c, TURNING)
            self.abort()
        if image is None:
            return Decision(0.0, STRAIGHT)
        fired = detect(self.rule, image.tau, image.tau_sigma, image.entropy)
        if not fired:
            return Decision(0.0, STRAIGHT)
        if gate_blocks(self.rule, image.yaw_rate):
            self.gate_blocks += 1
            return Decision(0.0, STRAIGHT, detections=fired, blocked_by_gate=True)
        own = self.own
        self.state, self.turn_start = TURNING, t
        self.turn_steps = (tuple(own.turn_commands), tuple(own.turn_durations))
        self.turns += 1
        first = next((c for c in own.turn_commands if c != 0), 0.0)
        event = Event(t, fired, image.reported, image.stamp, direction_of(first))
        return Decision(turn_command(self.turn_steps, 0.0), TURNING, event=event,
                        detections=fired)


PLUGIN = Plugin(
    name='paper', policy=PaperPolicy, config=PaperConfig, params=PARAMS,
    summary='fig. 6 exactly: the thresholds and the open-loop turn_sequence of paper.*')
