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
of its own), and also with the detection plug-ins (:mod:`.detections`: a near image half,
a plain image half, optic flow lost, a fused detector's file; each off at its parameters'
zero). Its turn goes beyond fig. 6 in three ways, each of which one parameter switches
back to the paper's behaviour:

* **Side** (``side_rule``, a plug-in of :mod:`.sides`): ``'away'`` turns away from the
  nearer image half (each half's optic-flow time-to-impact gives its nearness 1 / tau;
  the turn goes right, negative command, REP 103, when the left half is nearer by more
  than ``side_margin``, left when the right half is, and to the side of the last turn on a
  tie); ``'right'`` turns right always, as the paper's c = -0.8; ``'open'`` to the side
  that has looked more open over the last seconds; ``'memory'`` away from the side seen
  nearer at the headings of the last seconds (out of view too); ``'map'`` towards open
  space on a nearness map round the MAV. A turn that starts within ``side_memory_s`` of
  the last one's end keeps its side, so that in a corner the MAV does not swing back into
  the wall it just turned from; where the rule chooses nothing, :func:`.sides.fall_back`.
* **Length**: a turn lasts at least ``turn_min_s`` and goes on while the images decided
  during it still fire, up to ``turn_max_s``; it always ends by that bound, and the image
  decided at its end never starts the next one. While it runs, an image fires on the
  looser *clear* thresholds where they are set (``clear_entropy_threshold``,
  ``clear_tau_max``; 0 = the detection's own): hysteresis, so that a turn started at a
  wall goes on until the view looks open again. Both are judged on the images' capture
  stamps (the first image at or past the bound ends it), so the turns are the same
  whatever the order in which an image's messages arrive. ``turn_min_s = turn_max_s =
  1.5`` is the paper's open-loop turn, to the frame.
* **Gate**: within ``chain_window_s`` after a turn ends, a detection starts a new turn
  (to the same side) whatever the yaw rate: the yaw of the turn just ended would
  otherwise block the turn that a wall still ahead needs. 0 = the paper's gate always.

With ``side_rule = 'right'``, ``turn_min_s = turn_max_s = 1.5``, ``chain_window_s = 0``,
``turn_command = 0.8`` and the detections off it turns as fig. 6 does. The tuner's space
and the ablation's variants are :mod:`.adaptive_search`'s. No rclpy.
"""

from dataclasses import dataclass, field, fields, replace
from functools import partial
import math
from types import SimpleNamespace
import warnings

from . import adaptive_search as search
from .baseline import EntropyBaseline
from .decisions import Decision, direction_of, Event
from .detections import DETECTIONS
from .policy import HALF_CUES, Plugin, PolicyBase, STRAIGHT, TIME_EPS, TURN_MAX_STEP_S, TURNING
from .rules import detect, gate_blocks, Rule
from .sides import fall_back, SIDE_RULES, summaries
from ..base.configs import field_default
from ..base.plugins import settings
from ..base.spec import Param

DIRECTIONS = tuple(SIDE_RULES)       # the shipped side rules (control/sides.py)


def plugin_classes():
    """Return every plug-in that owns rows under ``adaptive.``: side rules, then detections."""
    both = {**SIDE_RULES}
    for name, cls in DETECTIONS.items():
        if name in both:
            raise ValueError(f'a side rule and a detection are both called {name!r}')
        both[name] = cls
    return both


@dataclass
class AdaptiveConfig:
    """
    The adaptive policy's own thresholds and turn (the ``adaptive.*`` parameters).

    It detects with the paper's rule on thresholds of its own, so that the paper's
    controller keeps its calibrated ones when ``controller`` switches; the defaults are
    the tuned values (``tune_controller``, training seeds only), with the entropy
    threshold and the half appearance chosen again on training seeds for the realistic
    renders, and the turn (its command, length, clear threshold and side) chosen on
    generated training rooms and the shipped rooms' training seeds (docs/control.md).
    ``plugins`` holds each side rule's and detection's own values, by its name (the
    rows' defaults where none are given). See :mod:`delfly_avoid.control.adaptive`.
    """

    tau_max: float = 2.775
    tau_sigma_max: float = 2.541
    entropy_threshold: float = 2.557     # bit: the calibrated one of the paper policy
    yaw_rate_gate_deg_s: float = 34.08
    turn_command: float = 1.0            # |command| of a turn (the paper: 0.8)
    side_rule: str = 'memory'            # away from the side seen nearer (control/sides.py)
    side_margin: float = 0.1             # 1/s: nearness difference below which it is a tie
    side_tau_max: float = 0.753          # s: the halves choose only when one is this near
    side_entropy_margin: float = 2.0     # bit: appearance halves that differ by this
    side_memory_s: float = 1.073         # s: a turn this soon after the last keeps its side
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
    plugins: dict = field(default_factory=dict)   # plug-in name -> its own values

    def __post_init__(self):
        given = self.plugins
        self.plugins = {name: given[name] if isinstance(given.get(name), SimpleNamespace)
                        else settings(cls.params, given.get(name))
                        for name, cls in plugin_classes().items()}

    @classmethod
    def from_params(cls, values):
        """
        Build from the policy's parameters (names without ``adaptive.``).

        ``<plug-in>.<parameter>`` names go to that plug-in; an old name (a row's ``old``)
        is taken for one release with a FutureWarning.
        """
        return cls().updated(values)

    def updated(self, values):
        """Return a copy with ``values`` (fields and ``<plug-in>.<parameter>``) changed."""
        own, plugins = {}, {name: vars(v).copy() for name, v in self.plugins.items()}
        renamed = old_names()
        for key, value in values.items():
            if key in renamed:
                warnings.warn(f'adaptive.{key} is now adaptive.{renamed[key]}; the old name '
                              'goes in the next release', FutureWarning, stacklevel=3)
                key = renamed[key]
            name, dot, param = key.partition('.')
            if dot:
                if name not in plugins:
                    raise KeyError(f'adaptive has no plug-in {name!r}')
                plugins[name][param] = value
            else:
                own[key] = value
        known = {f.name for f in fields(self)}
        return replace(self, **{k: v for k, v in own.items() if k in known},
                       plugins={name: settings(plugin_classes()[name].params, v)
                                for name, v in plugins.items()})

    def check(self):
        """Return None when consistent, else the reason."""
        if self.side_rule not in SIDE_RULES:
            return (f'adaptive.side_rule must be one of {list(SIDE_RULES)}, '
                    f'not {self.side_rule!r}')
        for name, cls in DETECTIONS.items():
            reason = cls.check(self.plugins[name])
            if reason:
                return reason
        if not 0 < self.turn_command <= 1:
            return 'adaptive.turn_command must lie in (0, 1]'
        if not 0 < self.turn_min_s <= self.turn_max_s <= TURN_MAX_STEP_S:
            return (f'the adaptive turn needs 0 < turn_min_s <= turn_max_s <= '
                    f'{TURN_MAX_STEP_S} s, not {self.turn_min_s} and {self.turn_max_s}')
        return None


_default = partial(field_default, AdaptiveConfig)

OWN = (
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
    Param('side_tau_max', _default('side_tau_max'),
          'Adaptive: the halves choose the side only when the nearer one is nearer than '
          'this; else the turn keeps the last side.', lo=0.0, hi=1000.0, unit='s'),
    Param('side_margin', _default('side_margin'),
          'Adaptive: the halves choose the side only when their nearness (1 / tau) differs '
          'by more than this.', lo=0.0, hi=100.0, unit='1/s'),
    Param('side_entropy_margin', _default('side_entropy_margin'),
          'Adaptive: appearance halves that differ by more than this: the plainer one can '
          'fire (adaptive.half_appearance.entropy_threshold) and, where the optic-flow '
          'halves do not choose, the turn goes away from it.', lo=0.0, hi=32.0, unit='bit'),
    Param('side_memory_s', _default('side_memory_s'),
          "Adaptive: a turn that starts within this of the last one's end keeps its side.",
          lo=0.0, hi=60.0, unit='s'),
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


def rows():
    """
    Return the ``adaptive.*`` rows: its own, then each plug-in's under the plug-in's name.

    The side rule's choices and text, and the plug-ins' rows, are the registries' as they
    are now: a plug-in registered at run time is there with no other edit.
    """
    side = Param('side_rule', _default('side_rule'),
                 'Adaptive: which way a turn goes, a side rule (control/sides.py): '
                 + summaries() + '.', choices=tuple(SIDE_RULES), old='turn_direction')
    own = OWN[:4] + (side,) + OWN[4:]
    return own + tuple(replace(p, name=f'{name}.{p.name}')
                       for name, cls in plugin_classes().items() for p in cls.params)


def old_names():
    """Return {old name: name} of the renamed ``adaptive.*`` parameters (one release)."""
    return {p.old: p.name for p in rows() if p.old}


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
        self._rules = {}               # the side rules used so far, by name (their state)
        self.detections = {}           # the detection plug-ins, by name (their state)
        self.baseline = EntropyBaseline()   # the room's recent TMG (relative appearance)
        super().__init__(config)

    def configured(self):
        """Take the thresholds, the side rule and the detections into use."""
        own = self.own
        self.rule = Rule.of(self.config, own)
        self.clear_rule = clear_rule(self.rule, own)
        name = own.side_rule
        if name not in self._rules:
            self._rules[name] = SIDE_RULES[name](own, own.plugins[name])
        for rule_name, rule in self._rules.items():
            rule.configure(own, own.plugins[rule_name])
        self.side_rule = self._rules[name]
        for name, cls in DETECTIONS.items():
            if name in self.detections:
                self.detections[name].configure(own, own.plugins[name])
            else:
                self.detections[name] = cls(own, own.plugins[name])
        self.baseline.window_s = own.entropy_relative_s
        self.baseline.quantile = own.entropy_quantile

    @property
    def needs(self):
        """Return the image halves when the side or a detection comes from them."""
        out = frozenset(HALF_CUES) if self.side_rule.needs_halves else frozenset()
        for detection in self.detections.values():
            out |= detection.needs()
        return out | self.side_rule.needs_cues

    def counters(self):
        """Return the turns started, the gate's blocks, chained and extended turns."""
        return {**super().counters(), 'chained_turns': self.chained,
                'extended_turns': self.extended}

    def abort(self):
        """End a running turn at once (stale inputs, time running backwards)."""
        ended = self.state == TURNING
        for rule in self._rules.values():
            rule.reset()
        for detection in self.detections.values():
            detection.reset()
        self.baseline.reset()
        self.state, self.turn_start, self.turn = STRAIGHT, None, None
        return ended

    def side(self, t, image, chained, fired=()):
        """
        Return the sign of the new turn's command (-1 right, +1 left) and where it came from.

        The side rule (``side_rule``, :mod:`.sides`) chooses first where it is
        ``fixed``; then a chained turn keeps the side ('chain'), and so does a turn within
        side_memory_s of the last one ('kept'); then the rule ('open', 'memory', or a
        rule of one's own); where it chooses nothing, the nearer optic-flow half
        ('halves'), the plainer appearance half ('appearance halves'), else the last side
        ('tie'): :func:`.sides.fall_back`. 'fixed' is side rule right's.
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
        return chosen if chosen is not None else fall_back(cfg, image, fired, self.last_sign)

    def _observe(self, image):
        """See a new image: the side rule, the room's baseline, every detection (once)."""
        self.side_rule.observe(image)
        if self.own.entropy_relative_s > 0:
            self.baseline.add(image.stamp, image.entropy)
        for detection in self.detections.values():
            detection.observe(image)

    def fired(self, rule, image):
        """Return the cues that fire on an observed image: fig. 6's rule, then the plug-ins."""
        out = detect(rule, image.tau, image.tau_sigma, image.entropy)
        out += [name for name, d in self.detections.items() if d.fires(rule, image)]
        return out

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
        for detection in self.detections.values():
            detection.observe(image)
        if self.own.entropy_relative_s > 0:
            self.baseline.add(image.stamp, image.entropy)
        rule, _clear = self.thresholds()
        return self.fired(rule, image)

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
            self._observe(image)
        rule, clear = self.thresholds()
        if self.state == TURNING:
            t_min, t_max, c = self.turn
            if image is None:
                return Decision(c, TURNING)
            self.persists = bool(self.fired(clear, image))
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
        fired = self.fired(rule, image)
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
        for detection in self.detections.values():
            values.update(detection.values())
        event = Event(t, fired, values, image.stamp, direction_of(c), why)
        return Decision(c, TURNING, event=event, detections=fired)


PLUGIN = Plugin(
    name='adaptive', policy=AdaptivePolicy, config=AdaptiveConfig, params=rows,
    summary='the same cues on thresholds of its own, more detections (a near or a plain '
            'image half, optic flow lost) and a full-rudder turn that lasts while the view '
            'is not clear, away from the side seen nearer at the headings of the last '
            'seconds (side_rule memory, as shipped), or fixed, or away from the nearer '
            'image half; the adaptive.* parameters (docs/control.md)',
    space=partial(search.space, plugin_classes), variants=search.variants,
    resolve=partial(search.resolve_searched, turn_min_s=AdaptiveConfig.turn_min_s),
    searched=search.searched_value)
