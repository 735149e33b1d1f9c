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

"""The controller's configuration: fig. 6's thresholds and turn, and the adaptive policy's."""

from dataclasses import dataclass, field

from ..configs import config_from

TURN_MAX_STEPS = 16        # a turn is at most 16 (command, duration) steps ...
TURN_MAX_STEP_S = 10.0     # ... of at most 10 s each: no turn can run away
TIME_EPS = 1e-6            # s: a turn step ends at its duration, whatever the float rounding

# the avoidance policies the `controller` parameter selects
CONTROLLERS = ('paper', 'adaptive')
# the turn directions of the adaptive policy: away from the nearer image half (optic
# flow), or always to the right as the paper's c = -0.8
DIRECTIONS = ('away', 'right')


def check_turn_sequence(value):
    """Return None when ``value`` is a valid [c1, d1, c2, d2, ...] turn, else the reason."""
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
class AdaptiveConfig:
    """
    The adaptive policy's own thresholds and turn (the ``adaptive.*`` parameters).

    It detects with the paper's rule on thresholds of its own, so that the paper's
    controller keeps its calibrated ones when ``controller`` switches; the defaults are
    the tuned values (``tune_controller``, training seeds only). See
    :mod:`delfly_avoid.control.adaptive` for what each one does.
    """

    tau_max: float = 2.775
    tau_sigma_max: float = 2.541
    entropy_threshold: float = 0.914
    yaw_rate_gate_deg_s: float = 34.08
    turn_command: float = 0.813          # |command| of a turn (the paper: 0.8)
    turn_direction: str = 'right'        # away from the nearer half, or always right
    side_margin: float = 0.172           # 1/s: nearness difference below which it is a tie
    side_tau_max: float = 0.753          # s: the halves choose only when one is this near
    half_tau_max: float = 1.19           # s: a half nearer than this fires too (0 = never)
    half_entropy_threshold: float = 0.4  # bit: a half plainer than this fires (0 = never)
    side_entropy_margin: float = 2.0     # bit: ... when the other half has this much more
    flow_lost_s: float = 0.133           # s: no optic-flow estimate this long fires (0 = never)
    side_memory_s: float = 1.073         # s: a turn this soon after the last keeps its side
    turn_min_s: float = 0.533            # s: every turn lasts at least this ...
    turn_max_s: float = 0.941            # s: ... and at most this, while still detected
    chain_window_s: float = 0.0          # s: this soon after a turn, the gate is waived

    def check(self):
        """Return None when consistent, else the reason."""
        if self.turn_direction not in DIRECTIONS:
            return (f'adaptive.turn_direction must be one of {list(DIRECTIONS)}, '
                    f'not {self.turn_direction!r}')
        if not 0 < self.turn_command <= 1:
            return 'adaptive.turn_command must lie in (0, 1]'
        if not 0 < self.turn_min_s <= self.turn_max_s <= TURN_MAX_STEP_S:
            return (f'the adaptive turn needs 0 < turn_min_s <= turn_max_s <= '
                    f'{TURN_MAX_STEP_S} s, not {self.turn_min_s} and {self.turn_max_s}')
        return None


ADAPTIVE = 'adaptive.'      # the prefix of the adaptive policy's parameter names


@dataclass
class ControlConfig:
    """
    Thresholds, the turn, and the policy that uses them.

    The defaults are the paper's (sec. 4, ``controller = 'paper'``), apart from two
    thresholds calibrated together for the packaged dictionary and the simulated DelFly
    camera (the dictionary's calibration record): ``entropy_threshold`` 1.023 bits (the
    paper's 2.2 bits holds for its own dictionary only) and ``tau_max`` 2.216 s (the
    paper: 2 s). ``adaptive`` holds the adaptive policy's own (:class:`AdaptiveConfig`);
    the paper's policy ignores it.
    """

    tau_max: float = 2.216
    tau_sigma_max: float = 2.0
    entropy_threshold: float = 1.023
    yaw_rate_gate_deg_s: float = 12.0
    turn_commands: tuple = (-0.8,)
    turn_durations: tuple = (1.5,)
    use_optic_flow: bool = True
    use_appearance: bool = True
    input_timeout: float = 0.5
    appearance_rate_hz: float = 0.0     # > 0: wait for the entropy of the images it is due on
    controller: str = 'paper'
    adaptive: AdaptiveConfig = field(default_factory=AdaptiveConfig)

    @property
    def turn_sequence(self):
        """Return the turn as the parameter holds it: [c1, d1, c2, d2, ...]."""
        return [v for pair in zip(self.turn_commands, self.turn_durations) for v in pair]

    @classmethod
    def from_params(cls, values):
        """Build from a node's parameter dict (unknown keys ignored; adaptive.* nested)."""
        cfg = config_from(cls, values)
        cfg.adaptive = config_from(AdaptiveConfig, {
            k[len(ADAPTIVE):]: v for k, v in values.items() if k.startswith(ADAPTIVE)})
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
        if self.appearance_rate_hz < 0:
            return 'appearance_rate_hz must be >= 0 (0 = decide at once)'
        if not (self.use_optic_flow or self.use_appearance):
            return ('at least one cue must be on (use_optic_flow or use_appearance); '
                    'stop the node to hand the rudder back to the pilot')
        if self.controller not in CONTROLLERS:
            return f'controller must be one of {list(CONTROLLERS)}, not {self.controller!r}'
        return self.adaptive.check()
