# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Rudder control (paper section 4, fig. 6): detection rule, yaw gate, open-loop turn.

While flying straight (command 0) a collision is detected when
(0 <= tau_OF < tau_max and sigma_OF < tau_sigma_max) or TMG < entropy_threshold.
A detection starts a turn only when |yaw rate| < the gate, so the MAV does not spiral
down. A turn is an open-loop sequence of (command, duration) steps that always runs to
its end before anything new is accepted. Time is always given by the caller. No rclpy.
"""

from dataclasses import dataclass, field
import math
from typing import Optional

from .params import config_from, default

CUES = ('tau', 'tau_sigma', 'yaw_rate', 'entropy')


def _d(name):
    return default('rudder_controller', name)


@dataclass
class ControlConfig:
    """Thresholds and the turn (defaults from delfly_avoid.params.RUDDER_CONTROLLER)."""

    tau_max: float = _d('tau_max')
    tau_sigma_max: float = _d('tau_sigma_max')
    entropy_threshold: float = _d('entropy_threshold')
    yaw_rate_gate_deg_s: float = _d('yaw_rate_gate_deg_s')
    turn_commands: tuple = tuple(_d('turn_sequence')[0::2])
    turn_durations: tuple = tuple(_d('turn_sequence')[1::2])
    use_optic_flow: bool = _d('use_optic_flow')
    use_appearance: bool = _d('use_appearance')
    input_timeout: float = _d('input_timeout')

    @classmethod
    def from_params(cls, values):
        """Build from a node's parameter dict (unknown keys ignored)."""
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
        if not (self.use_optic_flow or self.use_appearance):
            return ('at least one cue must be on (use_optic_flow or use_appearance); '
                    'stop the node to hand the rudder back to the pilot')
        return None

    @property
    def required(self):
        """Return the cues whose freshness the rule needs."""
        need = []
        if self.use_optic_flow:
            need += ['tau', 'tau_sigma']
        if self.use_appearance:
            need += ['entropy']
        return need


@dataclass
class Event:
    """A started turn: the time, which cue(s) fired, and every cue's value."""

    t: float
    cues: list
    values: dict

    def as_dict(self):
        """Return a JSON-friendly dict (NaN -> None)."""
        vals = {k: (None if v is None or not math.isfinite(v) else round(v, 4))
                for k, v in self.values.items()}
        return {'t': round(self.t, 4), 'cues': list(self.cues), **vals}


@dataclass
class Decision:
    """What the controller says at one instant; command None = stale, send nothing."""

    command: Optional[float]
    state: str
    event: Optional[Event] = None
    detections: list = field(default_factory=list)
    blocked_by_gate: bool = False
    stale: list = field(default_factory=list)
    note: str = ''                     # e.g. why a turn ended early (a jump back in time)


def detect(cfg, tau, tau_sigma, entropy):
    """Return the cues whose condition holds (NaN never holds)."""
    fired = []
    if cfg.use_optic_flow and tau >= 0 and tau < cfg.tau_max and tau_sigma < cfg.tau_sigma_max:
        fired.append('optic_flow')      # comparisons with NaN are False
    if cfg.use_appearance and entropy < cfg.entropy_threshold:
        fired.append('appearance')
    return fired


class RudderController:
    """The fig. 6 state machine: STRAIGHT -> TURNING -> STRAIGHT, and STALE without inputs."""

    STRAIGHT, TURNING, STALE = 'straight', 'turning', 'stale'

    def __init__(self, config=None):
        self.config = config or ControlConfig()
        reason = self.config.check()
        if reason:
            raise ValueError(reason)
        self.values = dict.fromkeys(CUES, math.nan)
        self.stamps = dict.fromkeys(CUES)
        self.state = self.STALE
        self.turn_start = None
        self.turn_steps = None         # the running turn's (commands, durations)
        self.turns = 0
        self.gate_blocks = 0
        self.time_jumps = 0
        self._last_t = None

    def update_cue(self, name, value, t):
        """Record a cue value received at time t (NaN = the cue has no estimate)."""
        if name not in self.values:
            raise KeyError(name)
        self.values[name] = float(value)
        self.stamps[name] = float(t)

    def stale_cues(self, t):
        """Return the required cues older than input_timeout (or never received)."""
        timeout = self.config.input_timeout
        return [k for k in self.config.required
                if self.stamps[k] is None or t - self.stamps[k] > timeout]

    def turn_command(self, elapsed, steps=None):
        """
        Return the turn's command after ``elapsed`` seconds, or None when it is over.

        ``steps`` is the running turn's (commands, durations); by default the config's.
        """
        commands, durations = steps or (self.config.turn_commands, self.config.turn_durations)
        end = 0.0
        for c, d in zip(commands, durations):
            end += d
            if elapsed < end:
                return c
        return None

    def _jumped_back(self, t):
        """Handle time that runs backwards (a bag replayed in a loop): return a note."""
        back = self._last_t - t
        self.time_jumps += 1
        # cue times from before the jump lie in the future now: forget them
        for k, st in self.stamps.items():
            if st is not None and st > t:
                self.stamps[k] = None
        note = f'time jumped back {back:.3f} s'
        if self.state == self.TURNING:
            self.state, self.turn_start, self.turn_steps = self.STRAIGHT, None, None
            note += ': the running turn ended'
        return note

    def step(self, t):
        """Advance to time t and return the Decision."""
        cfg = self.config
        note = ''
        if self._last_t is not None and t < self._last_t:
            note = self._jumped_back(t)
        self._last_t = t
        stale = self.stale_cues(t)
        if stale:
            self.state, self.turn_start, self.turn_steps = self.STALE, None, None
            return Decision(None, self.STALE, stale=stale, note=note)
        if self.state == self.TURNING:
            # the running turn keeps the sequence it started with
            c = self.turn_command(t - self.turn_start, self.turn_steps)
            if c is not None:
                return Decision(c, self.TURNING)
            self.state, self.turn_start, self.turn_steps = self.STRAIGHT, None, None
        self.state = self.STRAIGHT
        v = self.values
        fired = detect(cfg, v['tau'], v['tau_sigma'], v['entropy'])
        if not fired:
            return Decision(0.0, self.STRAIGHT, note=note)
        yaw = v['yaw_rate']
        yaw_fresh = self.stamps['yaw_rate'] is not None and \
            t - self.stamps['yaw_rate'] <= cfg.input_timeout
        # an unknown yaw rate (NaN, or no optic flow running) does not block a turn
        if yaw_fresh and math.isfinite(yaw) and \
                abs(math.degrees(yaw)) >= cfg.yaw_rate_gate_deg_s:
            self.gate_blocks += 1
            return Decision(0.0, self.STRAIGHT, detections=fired, blocked_by_gate=True,
                            note=note)
        self.state, self.turn_start = self.TURNING, t
        self.turn_steps = (tuple(cfg.turn_commands), tuple(cfg.turn_durations))
        self.turns += 1
        event = Event(t, fired, dict(v))
        return Decision(self.turn_command(0.0, self.turn_steps), self.TURNING, event=event,
                        detections=fired, note=note)
