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
The adaptive avoidance policy: fig. 6's detection, a turn that picks its side and length.

It detects with the paper's rule (:func:`delfly_avoid.control.paper.detect`, on thresholds
of its own), and also on a near image half, a plain image half, optic flow lost and a
fused detector's file (:func:`detect_adaptive`; each one a parameter, 0 or '' = off; the
detector: :mod:`.detector`). Its turn goes beyond fig. 6 in three ways, each of which one
parameter switches back to the paper's behaviour:

* **Side** (``turn_direction = 'away'``): the turn goes away from the nearer image half.
  Each half's optic-flow time-to-impact (``Image.tau_left``, ``tau_right``) gives its
  nearness 1 / tau (1/s; a receding half has none); the turn goes right (negative
  command, REP 103) when the left half is nearer by more than ``side_margin``, left when
  the right half is, and to the side of the last turn on a tie (to the right at first).
  A turn that starts within ``side_memory_s`` of the last one's end keeps its side, so
  that in a corner the MAV does not swing back into the wall it just turned from.
  ``'right'`` turns right always, as the paper's c = -0.8. ``'open'`` turns to the side
  that has looked more open over the last ``side_window_s``: every image adds its
  evidence, the halves' nearness difference (left - right, 1/s) plus
  ``side_entropy_weight`` x their TMG difference (right - left, bits: a plainer half is a
  nearer surface), to an exponential average with that time constant (on the capture
  stamps); the turn goes right when the left has been nearer by more than
  ``side_margin``, left when the right has, and keeps the last side on a tie. A wall
  approached at a shallow angle is nearer on its side for seconds before it fires, so
  the average sees it where one image's halves are noise. ``'memory'`` turns away from
  the side that was seen nearer at the headings of the last ``memory_s`` (each half's
  nearness kept at the heading it looked at, up to ``memory_sector_deg`` off the heading
  of now: :class:`~.memory.HeadingMemory`), so that a wall just turned away from, now
  out of view, still counts; where the memory has too little on either side it turns as
  ``'away'``.
* **Length**: a turn lasts at least ``turn_min_s`` and goes on while the images decided
  during it still fire, up to ``turn_max_s``; it always ends by that bound, and the image
  decided at its end never starts the next one. While it runs, an image fires on the
  looser *clear* thresholds where they are set (``clear_entropy_threshold``,
  ``clear_tau_max``; 0 = the detection's own): hysteresis, so that a turn started at a
  wall goes on until the view looks open again, not only until the wall is out of the
  detection's reach. Both are judged on the images' capture
  stamps (the first image at or past the bound ends it), so the turns are the same
  whatever the order in which an image's messages arrive. ``turn_min_s = turn_max_s =
  1.5`` is the paper's open-loop turn, to the frame.
* **Gate**: within ``chain_window_s`` after a turn ends, a detection starts a new turn
  (to the same side) whatever the yaw rate: the yaw of the turn just ended would
  otherwise block the turn that a wall still ahead needs. 0 = the paper's gate always.

With ``turn_direction = 'right'``, ``turn_min_s = turn_max_s = 1.5``, ``chain_window_s =
0`` and ``turn_command = 0.8`` it turns as fig. 6 does. No rclpy.
"""

from dataclasses import dataclass, replace
from functools import partial
import math

from .baseline import EntropyBaseline
from .decisions import Decision, direction_of, Event
from .detector import CueHistory, DetectorError, load_cached
from .memory import nearness
from .paper import PaperConfig
from .policy import (HALF_CUES, Plugin, PolicyBase, Range, STRAIGHT, TIME_EPS, TURN_MAX_STEP_S,
                     TURNING)
from .rules import detect, gate_blocks, Rule
from .sides import Map, Memory, Open, rows as side_rows, SIDE_RULES
from ..base.configs import field_default
from ..base.spec import Param

# the turn directions: away from the nearer image half (optic flow), always to the right
# as the paper's c = -0.8, to the side that has looked more open (both cues, averaged), or
# away from the side that was nearer at the headings seen over the last seconds (memory)
DIRECTIONS = tuple(SIDE_RULES)                 # the shipped side rules (control/sides.py)


@dataclass
class AdaptiveConfig:
    """
    The adaptive policy's own thresholds and turn (the ``adaptive.*`` parameters).

    It detects with the paper's rule on thresholds of its own, so that the paper's
    controller keeps its calibrated ones when ``controller`` switches; the defaults are
    the tuned values (``tune_controller``, training seeds only), with the entropy
    threshold and the half appearance chosen again on training seeds for the realistic
    renders, and the turn (its command, length, clear threshold and side) chosen on
    generated training rooms and the shipped rooms' training seeds
    (docs/studies-2026-12-24.md). See
    :mod:`delfly_avoid.control.adaptive` for what each one does.
    """

    tau_max: float = 2.775
    tau_sigma_max: float = 2.541
    entropy_threshold: float = 2.557     # bit: the calibrated one of the paper policy
    yaw_rate_gate_deg_s: float = 34.08
    turn_command: float = 1.0            # |command| of a turn (the paper: 0.8)
    turn_direction: str = 'memory'       # away from the side seen nearer (DIRECTIONS)
    side_margin: float = 0.1             # 1/s: nearness difference below which it is a tie
    side_tau_max: float = 0.753          # s: the halves choose only when one is this near
    half_tau_max: float = 1.19           # s: a half nearer than this fires too (0 = never)
    half_entropy_threshold: float = 0.0  # bit: a half plainer than this fires (0 = never)
    side_entropy_margin: float = 2.0     # bit: ... when the other half has this much more
    flow_lost_s: float = 0.133           # s: no optic-flow estimate this long fires (0 = never)
    side_memory_s: float = 1.073         # s: a turn this soon after the last keeps its side
    # the side rules' own parameters (control/sides.py owns their defaults and rows)
    side_window_s: float = Open.defaults['side_window_s']            # s: 'open'
    side_entropy_weight: float = Open.defaults['side_entropy_weight']  # 1/s per bit: 'open'
    memory_s: float = Memory.defaults['memory_s']                    # s: 'memory'
    memory_sector_deg: float = Memory.defaults['memory_sector_deg']  # deg: 'memory'
    map_bin_deg: float = Map.defaults['map_bin_deg']                 # deg: 'map'
    map_keep_s: float = Map.defaults['map_keep_s']                   # s: 'map'
    map_free_s: float = Map.defaults['map_free_s']                   # s: 'map'
    map_valley_deg: float = Map.defaults['map_valley_deg']           # deg: 'map'
    map_turn_max_s: float = Map.defaults['map_turn_max_s']           # s: 'map'
    map_moving: bool = Map.defaults['map_moving']                    # 'map'
    turn_min_s: float = 0.533            # s: every turn lasts at least this ...
    turn_max_s: float = 3.0              # s: ... and at most this, while still detected
    clear_entropy_threshold: float = 2.9  # bit: in a turn, TMG below this still fires (0 = off)
    clear_tau_max: float = 0.0           # s: in a turn, tau_OF below this still fires (0 = off)
    # appearance relative to the room (control/baseline.py): 0 = the absolute thresholds
    entropy_relative_s: float = 0.0      # s: the baseline's window
    entropy_quantile: float = 0.9        # the baseline: this quantile of the window's TMG
    entropy_drop: float = 0.8            # bit: detection below the baseline by this
    clear_entropy_drop: float = 0.4      # bit: in a turn, below the baseline by this fires
    chain_window_s: float = 0.0          # s: this soon after a turn, the gate is waived
    # active looking: a weave in straight flight, so the side rule sees both sides
    weave_command: float = 0.0           # |command| of the weave (0 = fly straight)
    weave_period_s: float = 4.0          # s: its period, from the end of the last turn
    detector_file: str = ''              # a fused detector's file ('default', a path; '' off)
    detector_threshold: float = 0.0      # its probability threshold (0 = the file's)

    def check(self):
        """Return None when consistent, else the reason."""
        if self.detector_file:
            try:
                load_cached(self.detector_file)
            except DetectorError as e:
                return f'adaptive.detector_file: {e}'
        if self.turn_direction not in SIDE_RULES:
            return (f'adaptive.turn_direction must be one of {list(SIDE_RULES)}, '
                    f'not {self.turn_direction!r}')
        if not 0 < self.turn_command <= 1:
            return 'adaptive.turn_command must lie in (0, 1]'
        if not 0 < self.turn_min_s <= self.turn_max_s <= TURN_MAX_STEP_S:
            return (f'the adaptive turn needs 0 < turn_min_s <= turn_max_s <= '
                    f'{TURN_MAX_STEP_S} s, not {self.turn_min_s} and {self.turn_max_s}')
        return None


_default = partial(field_default, AdaptiveConfig)

PARAMS = (
    Param('tau_max', _default('tau_max'),
          'Adaptive: detection when 0 <= tau_OF < this and sigma_OF < adaptive.tau_sigma_max '
          '(the paper rule on thresholds of its own).', lo=0.0, hi=100.0, unit='s'),
    Param('tau_sigma_max', _default('tau_sigma_max'),
          'Adaptive: ... and sigma_OF below this.', lo=0.0, hi=100.0, unit='s'),
    Param('entropy_threshold', _default('entropy_threshold'),
          'Adaptive: detection when TMG entropy is below this.', lo=0.0, hi=32.0, unit='bit'),
    Param('yaw_rate_gate_deg_s', _default('yaw_rate_gate_deg_s'),
          'Adaptive: a detection starts a turn only when |yaw rate| is below this, or '
          'within adaptive.chain_window_s after a turn.', lo=0.0, hi=1000.0, unit='deg/s'),
    Param('half_tau_max', _default('half_tau_max'),
          "Adaptive: detection also when the nearer image half's time-to-impact is below "
          'this (a wall beside the path); 0 = off.', lo=0.0, hi=100.0, unit='s'),
    Param('half_entropy_threshold', _default('half_entropy_threshold'),
          'Adaptive: detection also when the TMG entropy of an image half (appearance/halves) '
          "is below this and below the other half's by adaptive.side_entropy_margin (a "
          'plain surface close up on one side); 0 = off.', lo=0.0, hi=32.0, unit='bit'),
    Param('flow_lost_s', _default('flow_lost_s'),
          'Adaptive: detection also when the optic flow has given no estimate (too few '
          'features tracked: a textureless surface filling the view) for this long, on '
          "the images' capture stamps; 0 = off.", lo=0.0, hi=10.0, unit='s'),
    Param('turn_direction', _default('turn_direction'),
          'Adaptive: away = turn away from the nearer image half; right = always right, as '
          'the paper; open = to the side that has looked more open (both cues, averaged '
          'over adaptive.side_window_s); memory = away from the side seen nearer at the '
          'headings of the last adaptive.memory_s (out of view too); map = towards open '
          'space on the nearness map round the MAV, the turn ending there (adaptive.map_*).',
          choices=DIRECTIONS),
    Param('side_tau_max', _default('side_tau_max'),
          'Adaptive: the halves choose the side only when the nearer one is nearer than '
          'this; else the turn keeps the last side.', lo=0.0, hi=1000.0, unit='s'),
    Param('side_margin', _default('side_margin'),
          'Adaptive: the halves choose the side only when their nearness (1 / tau) differs '
          'by more than this.', lo=0.0, hi=100.0, unit='1/s'),
    Param('side_entropy_margin', _default('side_entropy_margin'),
          'Adaptive: appearance halves that differ by more than this: the plainer one can '
          'fire (adaptive.half_entropy_threshold) and, where the optic-flow halves do not '
          'choose, the turn goes away from it.', lo=0.0, hi=32.0, unit='bit'),
    Param('side_memory_s', _default('side_memory_s'),
          "Adaptive: a turn that starts within this of the last one's end keeps its side.",
          lo=0.0, hi=60.0, unit='s'),
    *side_rows(),
    Param('detector_file', _default('detector_file'),
          "Adaptive: a fused detector's file (train_detector; 'default' = the packaged "
          'one): detection also when its probability of a wall within its horizon is at '
          "least adaptive.detector_threshold; '' = off.", max_len=4096),
    Param('detector_threshold', _default('detector_threshold'),
          "Adaptive: the fused detector's probability threshold; 0 = the file's own.",
          lo=0.0, hi=0.999),
    Param('turn_command', _default('turn_command'),
          'Adaptive: |rudder command| of a turn (paper: 0.8).', lo=0.01, hi=1.0),
    Param('turn_min_s', _default('turn_min_s'),
          'Adaptive: every turn lasts at least this ...', lo=0.01, hi=10.0, unit='s'),
    Param('turn_max_s', _default('turn_max_s'),
          'Adaptive: ... and goes on while its images still fire, up to this (>= '
          'adaptive.turn_min_s).', lo=0.01, hi=10.0, unit='s'),
    Param('clear_entropy_threshold', _default('clear_entropy_threshold'),
          'Adaptive: while a turn runs, TMG entropy below this still counts as detected, so '
          'that the turn goes on (up to adaptive.turn_max_s) until the view looks open: '
          'hysteresis above adaptive.entropy_threshold; 0 = the detection threshold.',
          lo=0.0, hi=32.0, unit='bit'),
    Param('clear_tau_max', _default('clear_tau_max'),
          'Adaptive: while a turn runs, 0 <= tau_OF below this (and sigma_OF below '
          'adaptive.tau_sigma_max) still counts as detected; 0 = adaptive.tau_max.',
          lo=0.0, hi=100.0, unit='s'),
    Param('entropy_relative_s', _default('entropy_relative_s'),
          'Adaptive: appearance relative to the room: the TMG thresholds become the '
          'baseline (adaptive.entropy_quantile of the TMG of the last this many seconds) '
          'minus adaptive.entropy_drop (detection) and adaptive.clear_entropy_drop (a turn '
          'goes on); 0 = the absolute adaptive.entropy_threshold and '
          'adaptive.clear_entropy_threshold.', lo=0.0, hi=600.0, unit='s'),
    Param('entropy_quantile', _default('entropy_quantile'),
          'Adaptive, relative appearance: the quantile of the recent TMG that is the '
          "room's open view.", lo=0.0, hi=1.0),
    Param('entropy_drop', _default('entropy_drop'),
          'Adaptive, relative appearance: detection when the TMG is this far below the '
          'baseline.', lo=0.0, hi=32.0, unit='bit'),
    Param('clear_entropy_drop', _default('clear_entropy_drop'),
          'Adaptive, relative appearance: while a turn runs, a TMG this far below the '
          'baseline still counts as detected (hysteresis).', lo=0.0, hi=32.0, unit='bit'),
    Param('chain_window_s', _default('chain_window_s'),
          'Adaptive: a detection this soon after a turn starts the next one to the same side '
          'whatever the yaw rate; 0 = the gate always holds.', lo=0.0, hi=10.0, unit='s'),
    Param('weave_command', _default('weave_command'),
          'Adaptive, active looking: in straight flight the rudder weaves, weave_command '
          'sin(2 pi t / weave_period_s) from the end of the last turn, so that the side '
          'rule (memory, map) has seen both sides before the next detection; 0 = straight.',
          lo=0.0, hi=0.5),
    Param('weave_period_s', _default('weave_period_s'),
          "Adaptive, active looking: the weave's period.", lo=0.5, hi=30.0, unit='s'),
)


def nearer_half(image):
    """Return the smaller non-negative time-to-impact of the two halves (s), else NaN."""
    taus = [t for t in (image.tau_left, image.tau_right) if t >= 0]
    return min(taus) if taus else math.nan


def plain_half(image, margin):
    """
    Return the TMG entropy (bits) of a half plainer than the other by more than margin.

    One side plain and the other not is a surface close up on that side; both plain is a
    plain wall that fills the view, which the paper's rule judges. NaN when neither.
    """
    h_left, h_right = image.entropy_left, image.entropy_right
    if not (math.isfinite(h_left) and math.isfinite(h_right)):
        return math.nan
    return min(h_left, h_right) if abs(h_left - h_right) > margin else math.nan


def detect_adaptive(rule, cfg, image, flow_lost_for=0.0, learned=False):
    """
    Return the cues that fire: the paper's rule on the adaptive thresholds, and more.

    'half' for a near image half (optic flow), 'half_appearance' for one half plainer
    than the other (appearance variation), 'flow_lost' when the optic flow has given no
    estimate for ``flow_lost_for`` s (capture stamps) up to this image, at least
    ``cfg.flow_lost_s``, 'learned' when the fused detector fired on it (``learned``).
    """
    fired = detect(rule, image.tau, image.tau_sigma, image.entropy)
    if learned:
        fired.append('learned')
    if rule.use_optic_flow and nearer_half(image) < cfg.half_tau_max:
        fired.append('half')
    if rule.use_optic_flow and cfg.flow_lost_s > 0 and \
            flow_lost_for >= cfg.flow_lost_s - TIME_EPS:
        fired.append('flow_lost')
    if rule.use_appearance and \
            plain_half(image, cfg.side_entropy_margin) < cfg.half_entropy_threshold:
        fired.append('half_appearance')
    return fired


def clear_rule(rule, cfg):
    """Return the rule a running turn goes on by: the clear thresholds where set."""
    return replace(rule, tau_max=cfg.clear_tau_max or rule.tau_max,
                   entropy_threshold=cfg.clear_entropy_threshold or rule.entropy_threshold)


class AdaptivePolicy(PolicyBase):
    """STRAIGHT -> TURNING (a side, a length) -> STRAIGHT; see the module docstring."""

    name = 'adaptive'

    def __init__(self, config):
        self.turn_start = None
        self.turn = None               # the running turn's (min s, max s, command)
        self.persists = False          # the newest image decided in the turn still fires
        self._extending = False        # the running turn has gone on past turn_min_s
        self.last_sign = 0             # -1 right, +1 left: the last turn's side
        self.turn_end = None           # when the last turn ended
        self.chained = 0               # turns started in the chain window, past the gate
        self.extended = 0              # turns that went on past turn_min_s
        self.lost_since = None         # stamp of the first of the images without optic flow
        self._rules = {}               # the side rules used so far, by name (their state)
        self.history = CueHistory()    # the fused detector's features ...
        self.probability = math.nan    # ... and its probability for the newest image
        self.baseline = EntropyBaseline()   # the room's recent TMG (relative appearance)
        super().__init__(config)

    def configured(self):
        """Take the thresholds and the fused detector (if any) into use."""
        self.rule = Rule.of(self.config, self.own)
        self.clear_rule = clear_rule(self.rule, self.own)
        name = self.own.turn_direction
        if name not in self._rules:
            self._rules[name] = SIDE_RULES[name](self.own)
        for rule in self._rules.values():
            rule.configure(self.own)
        self.side_rule = self._rules[name]
        self.baseline.window_s = self.own.entropy_relative_s
        self.baseline.quantile = self.own.entropy_quantile
        self.detector = load_cached(self.own.detector_file) if self.own.detector_file \
            else None

    def learned(self, image):
        """Return whether the fused detector fires on this image (False without one)."""
        if self.detector is None:
            return False
        self.probability = float(self.detector.probability(self.history.add(image)))
        return self.probability >= self.detector.threshold_of(self.own.detector_threshold)

    @property
    def needs(self):
        """Return the image halves when the side or a detection comes from them."""
        a = self.own
        halves = self.side_rule.needs_halves or a.half_tau_max > 0 or \
            a.half_entropy_threshold > 0 or bool(a.detector_file)
        return (frozenset(HALF_CUES) if halves else frozenset()) | self.side_rule.needs_cues

    def counters(self):
        """Return the turns started, the gate's blocks, chained and extended turns."""
        return {**super().counters(), 'chained_turns': self.chained,
                'extended_turns': self.extended}

    def abort(self):
        """End a running turn at once (stale inputs, time running backwards)."""
        ended = self.state == TURNING
        self.lost_since = None
        for rule in self._rules.values():
            rule.reset()
        self.history.reset()
        self.baseline.reset()
        self.state, self.turn_start, self.turn = STRAIGHT, None, None
        return ended

    def side(self, t, image, chained, fired=()):
        """
        Return the sign of the new turn's command (-1 right, +1 left) and where it came from.

        The side rule (``turn_direction``, :mod:`.sides`) chooses first where it is
        ``fixed``; then a chained turn keeps the side ('chain'), and so does a turn within
        side_memory_s of the last one ('kept'); then the rule ('open', 'memory', or a
        rule of one's own); where it chooses nothing, the nearer optic-flow half
        ('halves'), the plainer appearance half ('appearance halves'), else the last side
        ('tie'). 'fixed' is turn_direction right's.
        """
        cfg, rule = self.own, self.side_rule
        if rule.fixed:
            return rule.choose(image, self.last_sign)
        if self.last_sign and chained:
            return self.last_sign, 'chain'
        if self.last_sign and cfg.side_memory_s > 0 and self.turn_end is not None and \
                t - self.turn_end <= cfg.side_memory_s:
            return self.last_sign, 'kept'
        chosen = rule.choose(image, self.last_sign)
        if chosen is not None:
            return chosen
        left, right = nearness(image.tau_left), nearness(image.tau_right)
        if math.isfinite(left) and math.isfinite(right) and \
                abs(left - right) > cfg.side_margin and nearer_half(image) < cfg.side_tau_max:
            return (-1 if left > right else 1), 'halves'
        # the appearance halves: a plain surface close up on one side, whatever the flow
        h_left, h_right = image.entropy_left, image.entropy_right
        if math.isfinite(h_left) and math.isfinite(h_right) and (
                'half_appearance' in fired or abs(h_left - h_right) > cfg.side_entropy_margin):
            if h_left != h_right:
                return (-1 if h_left < h_right else 1), 'appearance halves'
        return (self.last_sign or -1), 'tie'

    def flow_lost_for(self, image):
        """
        Return for how long (s, capture stamps) the optic flow has had no estimate.

        0 while the newest image has a tau_OF; else the time from the first image of the
        run without one to this image (a textureless surface filling the view leaves the
        corner detector too few features to track).
        """
        if math.isfinite(image.tau):
            self.lost_since = None
            return 0.0
        if self.lost_since is None:                # (abort() forgets it on a jump back)
            self.lost_since = image.stamp
        return image.stamp - self.lost_since

    def _keep_baseline(self, image):
        """Add the image's TMG to the room's baseline, when the relative rule is on."""
        if self.own.entropy_relative_s > 0:
            self.baseline.add(image.stamp, image.entropy)

    def thresholds(self):
        """
        Return the detection rule and the clear rule of now.

        With ``entropy_relative_s`` > 0 their TMG thresholds are the baseline (the room's
        recent TMG, :class:`.baseline.EntropyBaseline`) minus ``entropy_drop`` and
        ``clear_entropy_drop``; until the window holds enough images, the absolute ones.
        """
        cfg = self.own
        base = self.baseline.value() if cfg.entropy_relative_s > 0 else math.nan
        if not math.isfinite(base):
            return self.rule, self.clear_rule
        return (replace(self.rule, entropy_threshold=base - cfg.entropy_drop),
                replace(self.clear_rule, entropy_threshold=base - cfg.clear_entropy_drop))

    def detects(self, image):
        """
        Return the cues that fire on an image as a detection would, starting no turn.

        The shipped rule "whatever its form" (relative thresholds, halves, flow lost, the
        fused detector), for evaluate_cues' per-frame column; it keeps what the policy
        keeps between images (the baseline, how long the flow has been lost).
        """
        self._keep_baseline(image)
        rule, _clear = self.thresholds()
        return detect_adaptive(rule, self.own, image, self.flow_lost_for(image),
                               self.learned(image))

    def _end(self, t):
        self.state, self.turn_start, self.turn, self.turn_end = STRAIGHT, None, None, t

    def _straight(self, t, **kw):
        """Return straight flight's Decision at ``t``: rudder centred, or the weave."""
        cfg = self.own
        if cfg.weave_command <= 0:
            return Decision(0.0, STRAIGHT, **kw)
        since = t - (self.turn_end if self.turn_end is not None else 0.0)
        return Decision(cfg.weave_command * math.sin(2 * math.pi * since / cfg.weave_period_s),
                        STRAIGHT, **kw)

    def decide(self, t, image):
        """
        Return the Decision for the image due now (or None); t is the time.

        The adaptive policy is judged on images alone, on their capture stamps: a turn
        starts at an image, and whether it goes on or ends is decided at each image that
        comes while it runs, so the decisions are the same however the messages of an
        image arrive and however late the clock is. Between images the command holds;
        stale inputs (no image for input_timeout) end a running turn.
        """
        cfg = self.own
        if image is not None:
            self.side_rule.observe(image)
            self._keep_baseline(image)
        rule, clear = self.thresholds()
        learned = image is not None and self.learned(image)
        if self.state == TURNING:
            t_min, t_max, c = self.turn
            if image is None:
                return Decision(c, TURNING)
            self.persists = bool(detect_adaptive(clear, cfg, image,
                                                 self.flow_lost_for(image), learned))
            elapsed = image.stamp - self.turn_start
            if elapsed < t_min - TIME_EPS:
                return Decision(c, TURNING)
            goes_on = self.side_rule.goes_on(image, self.persists, 1 if c > 0 else -1)
            if elapsed < self.side_rule.turn_limit(t_max) - TIME_EPS and goes_on:
                if not self._extending:
                    self._extending = True
                    self.extended += 1
                return Decision(c, TURNING)
            self._end(image.stamp)
            return self._straight(image.stamp)   # the image at a turn's end starts none
        if image is None:
            return self._straight(t)
        fired = detect_adaptive(rule, cfg, image, self.flow_lost_for(image), learned)
        if not fired:
            return self._straight(image.stamp)
        s = image.stamp
        chained = (cfg.chain_window_s > 0 and self.turn_end is not None and
                   s - self.turn_end <= cfg.chain_window_s)
        if gate_blocks(self.rule, image.yaw_rate) and not chained:
            self.gate_blocks += 1
            return self._straight(s, detections=fired, blocked_by_gate=True)
        self.side_rule.at_turn_start()
        sign, why = self.side(s, image, chained, fired)
        c = sign * cfg.turn_command
        self.state, self.turn_start = TURNING, s
        self.turn = (cfg.turn_min_s, cfg.turn_max_s, c)
        self.persists, self._extending = True, False
        self.last_sign = sign
        self.turns += 1
        self.chained += chained
        values = {**image.reported, 'tau_left': image.tau_left, 'tau_right': image.tau_right,
                  'entropy_left': image.entropy_left, 'entropy_right': image.entropy_right}
        values.update(self.side_rule.values())
        if self.detector is not None:
            values['probability'] = self.probability
        event = Event(t, fired, values, image.stamp, direction_of(c), why)
        return Decision(c, TURNING, event=event, detections=fired)


# the tuner's search space; turn_max_s is searched as turn_min_s + turn_extra_s, so that
# it is never below it (resolve_searched)
SPACE = {
    'tau_max': Range(1.5, 3.5),
    'tau_sigma_max': Range(0.5, 4.0),
    'entropy_threshold': Range(1.5, 3.2),
    'yaw_rate_gate_deg_s': Range(6.0, 40.0),
    'turn_command': Range(0.6, 1.0),
    'turn_min_s': Range(0.5, 2.0),
    'turn_extra_s': Range(0.0, 4.0),
    'clear_entropy_threshold': Range(0.0, 3.5),
    'chain_window_s': Range(0.0, 1.5),
    'half_tau_max': Range(0.0, 2.5),
    'half_entropy_threshold': Range(0.0, 3.0),
    'side_entropy_margin': Range(0.2, 3.0),
    'flow_lost_s': Range(0.0, 0.5),
    'side_tau_max': Range(0.5, 5.0),
    'side_margin': Range(0.0, 0.5),
    'side_memory_s': Range(0.0, 3.0),
    'side_window_s': Range(0.2, 4.0),
    'side_entropy_weight': Range(0.0, 2.0),
    'memory_s': Range(1.0, 10.0),
    'memory_sector_deg': Range(30.0, 150.0),
    'turn_direction': Range(choices=DIRECTIONS),
}
THRESHOLDS = ('tau_max', 'tau_sigma_max', 'entropy_threshold', 'yaw_rate_gate_deg_s')


def resolve_searched(values):
    """Return parameter values from searched ones (turn_extra_s -> turn_max_s)."""
    out = {k: v for k, v in values.items() if k != 'turn_extra_s'}
    if 'turn_extra_s' in values:
        out['turn_max_s'] = out.get('turn_min_s', AdaptiveConfig.turn_min_s) + \
            values['turn_extra_s']
    return out


def searched_value(cfg, name):
    """Return the searched quantity ``name`` of a config (turn_extra_s included)."""
    if name == 'turn_extra_s':
        return cfg.turn_max_s - cfg.turn_min_s
    return getattr(cfg, name)


def variants(cfg):
    """
    Return the ablation's [(label, {parameter: value})]: one ingredient changed at a time.

    The fixed side (``right``; ``away`` when that is ``cfg``'s), a fixed turn, no clear
    threshold (when it has one), the other side of the gate waiver, no near half, the
    plain half switched the other way, no flow lost, and fig. 6's thresholds.
    """
    other_side = 'right' if cfg.turn_direction != 'right' else 'away'
    if cfg.chain_window_s > 0:
        gate = ('without gate waiver (chain_window_s 0)', {'chain_window_s': 0.0})
    else:
        gate = (f'gate waived for {cfg.turn_min_s:g} s after a turn',
                {'chain_window_s': cfg.turn_min_s})
    paper = PaperConfig()
    if cfg.half_entropy_threshold > 0:
        half_appearance = ('without half appearance (half_entropy_threshold 0)',
                           {'half_entropy_threshold': 0.0})
    else:
        half_appearance = ('with half appearance (half_entropy_threshold 2, margin 0.5)',
                           {'half_entropy_threshold': 2.0, 'side_entropy_margin': 0.5})
    clear = [('without the clear threshold (clear_entropy_threshold 0)',
              {'clear_entropy_threshold': 0.0})] if cfg.clear_entropy_threshold > 0 else []
    return [
        (f'turn_direction {other_side}', {'turn_direction': other_side}),
        ('without length (a fixed turn)', {'turn_max_s': cfg.turn_min_s}),
        *clear,
        gate,
        ('without half (half_tau_max 0)', {'half_tau_max': 0.0}),
        half_appearance,
        ('without flow lost (flow_lost_s 0)', {'flow_lost_s': 0.0}),
        ("with fig. 6's thresholds", {k: getattr(paper, k) for k in THRESHOLDS
                                      if getattr(paper, k) != getattr(cfg, k)}),
    ]


PLUGIN = Plugin(
    name='adaptive', policy=AdaptivePolicy, config=AdaptiveConfig, params=PARAMS,
    summary='the same cues on thresholds of its own, more detections (a near or a plain '
            'image half, optic flow lost) and a full-rudder turn that lasts while the view '
            'is not clear, away from the side seen nearer at the headings of the last '
            'seconds (turn_direction memory, as shipped), or fixed, or away from the nearer '
            'image half; the adaptive.* parameters (docs/control.md)',
    space=SPACE, variants=variants, resolve=resolve_searched, searched=searched_value)
