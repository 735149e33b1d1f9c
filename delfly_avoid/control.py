# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Rudder control (paper section 4, fig. 6): detection rule, yaw gate, open-loop turn.

While flying straight (command 0) a collision is detected when
(0 <= tau_OF < tau_max and sigma_OF < tau_sigma_max) or TMG < entropy_threshold.
A detection starts a turn only when |yaw rate| < the gate, so the MAV does not spiral
down. A turn is an open-loop sequence of (command, duration) steps that always runs to
its end before anything new is accepted. Every decision uses the cues of one image (by
their capture stamps), never tau_OF of one image with sigma_OF of another. Time is
always given by the caller. No rclpy.
"""

from dataclasses import dataclass, field
import math
from typing import Optional

from .configs import config_from
from .timing import RateGate

CUES = ('tau', 'tau_sigma', 'yaw_rate', 'entropy')

TURN_MAX_STEPS = 16        # a turn is at most 16 (command, duration) steps ...
TURN_MAX_STEP_S = 10.0     # ... of at most 10 s each: no turn can run away
TIME_EPS = 1e-6            # s: a turn step ends at its duration, whatever the float rounding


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
class ControlConfig:
    """
    Thresholds and the turn.

    The defaults are the paper's (sec. 4), apart from two thresholds calibrated together
    for the packaged dictionary and the simulated DelFly camera (the dictionary's
    calibration record): ``entropy_threshold`` 1.023 bits (the paper's 2.2 bits holds for
    its own dictionary only) and ``tau_max`` 2.216 s (the paper: 2 s).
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

    @property
    def turn_sequence(self):
        """Return the turn as the parameter holds it: [c1, d1, c2, d2, ...]."""
        return [v for pair in zip(self.turn_commands, self.turn_durations) for v in pair]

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
        if self.appearance_rate_hz < 0:
            return 'appearance_rate_hz must be >= 0 (0 = decide at once)'
        if not (self.use_optic_flow or self.use_appearance):
            return ('at least one cue must be on (use_optic_flow or use_appearance); '
                    'stop the node to hand the rudder back to the pilot')
        return None


@dataclass
class Event:
    """A started turn: when, the stamp of the image that fired, which cue(s), the values."""

    t: float
    cues: list
    values: dict
    stamp: float = math.nan        # capture stamp of the image that triggered the turn

    def as_dict(self):
        """Return a JSON-friendly dict (NaN -> None)."""
        vals = {k: (None if v is None or not math.isfinite(v) else round(v, 4))
                for k, v in self.values.items()}
        stamp = round(self.stamp, 6) if math.isfinite(self.stamp) else None
        return {'t': round(self.t, 4), 'stamp': stamp, 'cues': list(self.cues), **vals}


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
    stamp: Optional[float] = None      # capture stamp of the newest image decided


def detect(cfg, tau, tau_sigma, entropy):
    """Return the cues whose condition holds (NaN never holds)."""
    fired = []
    if cfg.use_optic_flow and tau >= 0 and tau < cfg.tau_max and tau_sigma < cfg.tau_sigma_max:
        fired.append('optic_flow')      # comparisons with NaN are False
    if cfg.use_appearance and entropy < cfg.entropy_threshold:
        fired.append('appearance')
    return fired


class RudderController:
    """
    The fig. 6 state machine: STRAIGHT -> TURNING -> STRAIGHT, and STALE without inputs.

    Cues come in per image, each with its image's capture stamp: :meth:`update_flow`
    takes tau_OF, sigma_OF and the yaw rate of one image together, :meth:`update_entropy`
    the TMG of one image. :meth:`step` decides at most once per image: the newest
    optic-flow image while optic flow is fresh (under the appearance rule too: its yaw rate
    gates), else the newest entropy image. The optic-flow rule and the yaw gate use that
    image's values, and the entropy is the newest one whose stamp lies within
    ``input_timeout`` before that image's. An image older than one already decided
    (reordered delivery) is not decided. Staleness is judged by stamps against the time
    given to :meth:`step`, on one clock; a decision is never timed before the image it
    decides (a simulated clock arrives on its own topic and may lag the cues by a message).

    With ``appearance_rate_hz`` > 0, the decision of an optic-flow image waits for that
    image's own entropy when texton_entropy processes it: the same RateGate on the same
    stamps says which images those are. Decisions then depend on the stamps only, never on
    which of the two cues arrives first (lock-step simulation, replay at any speed). An
    image still waiting when a newer one arrives is given up (``appearance_given_up``).
    """

    STRAIGHT, TURNING, STALE = 'straight', 'turning', 'stale'
    ENTROPY_HISTORY = 64           # recent entropy samples kept for reordered delivery

    def __init__(self, config=None):
        self.config = config or ControlConfig()
        reason = self.config.check()
        if reason:
            raise ValueError(reason)
        self.flow = None               # (stamp, tau, tau_sigma, yaw_rate) of the newest image
        self.entropies = []            # [(stamp, entropy)], in stamp order
        self.decided = None            # stamp of the last image decided
        self.state = self.STALE
        self.turn_start = None
        self.turn_steps = None         # the running turn's (commands, durations)
        self.turns = 0
        self.gate_blocks = 0
        self.time_jumps = 0
        self.late_images = 0           # optic-flow images older than one decided
        self.appearance_waits = 0      # images whose decision waited for their entropy
        self.appearance_given_up = 0   # ... and were overtaken by a newer image
        self._gate = None              # (rate, RateGate, {stamp: due}): texton_entropy's
        self._flow_due = False         # the newest flow image has an entropy coming
        self._waiting = None           # stamp of the image waiting for its entropy
        self._last_t = None

    @property
    def values(self):
        """Return the newest value of every cue (NaN when none)."""
        tau, sigma, yaw = self.flow[1:] if self.flow else (math.nan,) * 3
        entropy = self.entropies[-1][1] if self.entropies else math.nan
        return dict(zip(CUES, (tau, sigma, yaw, entropy)))

    def _entropy_due(self, stamp):
        """
        Return whether texton_entropy processes the image of ``stamp`` (its rate gate).

        The replica of texton_entropy's gate starts at the first entropy received, the
        first frame that texton_entropy processed (its gate is due on its first frame), and
        then sees every newer stamp the controller hears of, optic flow and entropy in
        stamp order: so it keeps texton_entropy's phase even when optic-flow images were
        lost. Until the first entropy, nothing is known to be coming.
        """
        rate = self.config.appearance_rate_hz
        if rate <= 0:                     # (with the appearance rule off too: the
            self._gate = None             # entropy an event reports is then exact)
            return False
        if self._gate is None or self._gate[0] != rate:
            return False
        _rate, gate, fed = self._gate
        if stamp in fed:
            return fed[stamp]
        if stamp < max(fed):
            return False                  # older than the schedule: nothing is coming
        fed[stamp] = gate.due(stamp)
        while len(fed) > 8:
            del fed[min(fed)]
        return fed[stamp]

    def _seed_gate(self, stamp):
        """Start the gate replica at texton_entropy's first processed frame; feed it."""
        rate = self.config.appearance_rate_hz
        if rate > 0 and (self._gate is None or self._gate[0] != rate):
            gate = RateGate(rate)
            self._gate = (rate, gate, {stamp: gate.due(stamp)})
        else:
            self._entropy_due(stamp)

    def update_flow(self, stamp, tau, tau_sigma, yaw_rate):
        """Record one image's optic-flow cues (NaN = no estimate); stamp in s."""
        stamp = float(stamp)
        if self.flow is not None and stamp <= self.flow[0]:
            self.late_images += 1
            return
        if self._waiting is not None:
            self.appearance_given_up += 1
            self._waiting = None
        self.flow = (stamp, float(tau), float(tau_sigma), float(yaw_rate))
        self._flow_due = self._entropy_due(stamp)

    def update_entropy(self, stamp, entropy):
        """Record one image's TMG entropy (bits, NaN = none); stamp in s."""
        stamp, hist = float(stamp), self.entropies
        self._seed_gate(stamp)
        if hist and stamp <= hist[-1][0]:
            if any(s == stamp for s, _ in hist):
                return
            hist.append((stamp, float(entropy)))
            hist.sort(key=lambda item: item[0])
        else:
            hist.append((stamp, float(entropy)))
        del hist[:-self.ENTROPY_HISTORY]

    def entropy_for(self, stamp):
        """Return the newest entropy with a stamp in [stamp - input_timeout, stamp]."""
        for s, h in reversed(self.entropies):
            if s <= stamp:
                return h if stamp - s <= self.config.input_timeout else math.nan
        return math.nan

    def stale_cues(self, t):
        """Return the required cue sources whose newest image is older than input_timeout."""
        timeout, stale = self.config.input_timeout, []
        if self.config.use_optic_flow and (self.flow is None or t - self.flow[0] > timeout):
            stale.append('optic_flow')
        if self.config.use_appearance and (
                not self.entropies or t - self.entropies[-1][0] > timeout):
            stale.append('appearance')
        return stale

    def turn_command(self, elapsed, steps=None):
        """
        Return the turn's command after ``elapsed`` seconds, or None when it is over.

        ``steps`` is the running turn's (commands, durations); by default the config's.
        A step ends at its duration within TIME_EPS, so 45 frames at 30 Hz are 1.5 s.
        """
        commands, durations = steps or (self.config.turn_commands, self.config.turn_durations)
        end = 0.0
        for c, d in zip(commands, durations):
            end += d
            if elapsed < end - TIME_EPS:
                return c
        return None

    def _jumped_back(self, t):
        """Handle time that runs backwards (a bag replayed in a loop): return a note."""
        back = self._last_t - t
        self.time_jumps += 1
        # cues stamped after t lie in the future now: forget them
        if self.flow is not None and self.flow[0] > t:
            self.flow = None
            self._waiting = None
        self.entropies = [(s, h) for s, h in self.entropies if s <= t]
        if self.decided is not None and self.decided > t:
            self.decided = None
        self._gate = None
        note = f'time jumped back {back:.3f} s'
        if self.state == self.TURNING:
            self.state, self.turn_start, self.turn_steps = self.STRAIGHT, None, None
            note += ': the running turn ended'
        return note

    def _image(self, t):
        """Return (stamp, tau, tau_sigma, yaw_rate, entropy) of the image to decide, or None."""
        cfg = self.config
        if cfg.use_optic_flow or (self.flow is not None and
                                  t - self.flow[0] <= cfg.input_timeout):
            if self.flow is None:
                return None
            stamp, tau, sigma, yaw = self.flow
            if self._flow_due and not any(s == stamp for s, _ in self.entropies):
                if self._waiting != stamp and (self.decided is None or stamp > self.decided):
                    self._waiting = stamp
                    self.appearance_waits += 1
                return None                       # its entropy is on the way
        else:                                     # the appearance rule without optic flow
            if not self.entropies:
                return None
            stamp = self.entropies[-1][0]
            tau = sigma = yaw = math.nan
        if self.decided is not None and stamp <= self.decided:
            return None
        self._waiting = None
        return stamp, tau, sigma, yaw, self.entropy_for(stamp)

    def step(self, t):
        """Advance to time t and return the Decision (a new detection only on a new image)."""
        cfg = self.config
        note = ''
        if self._last_t is not None and t < self._last_t:
            note = self._jumped_back(t)
        self._last_t = t
        stale = self.stale_cues(t)
        if stale:
            self.state, self.turn_start, self.turn_steps = self.STALE, None, None
            return Decision(None, self.STALE, stale=stale, note=note, stamp=self.decided)
        # never decide before the newest image: a sim clock may lag its cues by a message
        t = max([t] + ([self.flow[0]] if self.flow else []) +
                ([self.entropies[-1][0]] if self.entropies else []))
        image = self._image(t)
        if image is not None:
            self.decided = image[0]
        if self.state == self.TURNING:
            # the running turn keeps the sequence it started with; an image that arrives
            # while it runs is not decided
            c = self.turn_command(t - self.turn_start, self.turn_steps)
            if c is not None:
                return Decision(c, self.TURNING, stamp=self.decided)
            self.state, self.turn_start, self.turn_steps = self.STRAIGHT, None, None
        self.state = self.STRAIGHT
        if image is None:
            return Decision(0.0, self.STRAIGHT, note=note, stamp=self.decided)
        stamp, tau, sigma, yaw, entropy = image
        fired = detect(cfg, tau, sigma, entropy)
        if not fired:
            return Decision(0.0, self.STRAIGHT, note=note, stamp=stamp)
        # an unknown yaw rate (NaN, or no optic flow running) does not block a turn
        if math.isfinite(yaw) and abs(math.degrees(yaw)) >= cfg.yaw_rate_gate_deg_s:
            self.gate_blocks += 1
            return Decision(0.0, self.STRAIGHT, detections=fired, blocked_by_gate=True,
                            note=note, stamp=stamp)
        self.state, self.turn_start = self.TURNING, t
        self.turn_steps = (tuple(cfg.turn_commands), tuple(cfg.turn_durations))
        self.turns += 1
        event = Event(t, fired, dict(zip(CUES, (tau, sigma, yaw, entropy))), stamp)
        return Decision(self.turn_command(0.0, self.turn_steps), self.TURNING, event=event,
                        detections=fired, note=note, stamp=stamp)
