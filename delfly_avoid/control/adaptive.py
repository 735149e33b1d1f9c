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
  the wall it just turned from; where the rule chooses nothing, :func:`.halves.fall_back`.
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

from dataclasses import replace
from functools import partial
import math

from . import adaptive_search as search
from .adaptive_config import (AdaptiveConfig, old_names, plugin_classes,  # noqa: F401
                              rows)
from .baseline import EntropyBaseline
from .decisions import Decision, direction_of, Event
from .detections import DETECTIONS
from .halves import fall_back
from .policy import HALF_CUES, Plugin, PolicyBase, STRAIGHT, TIME_EPS, TURNING
from .rules import detect, gate_blocks, Rule
from .sides import SIDE_RULES

DIRECTIONS = tuple(SIDE_RULES)       # the shipped side rules (control/sides.py)


def clear_rule(rule, cfg):
    """
    Return the rule a running turn goes on by: the clear thresholds where set.

    Parameters
    ----------
    rule : Rule
        The detection rule.
    cfg : AdaptiveConfig
        The policy's config.

    Returns
    -------
    Rule
        The rule with ``clear_tau_max`` (s) and ``clear_entropy_threshold`` (bit) where set.

    """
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
        ('tie'): :func:`.halves.fall_back`. 'fixed' is side rule right's.

        Parameters
        ----------
        t : float
            The image's capture stamp (s).
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).
        chained : bool
            The turn starts within ``chain_window_s`` of the last one, past the gate.
        fired : sequence of str
            The cues that fired.

        Returns
        -------
        tuple
            (sign, why): -1 right or +1 left, and what chose it (an event's ``side_from``).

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
        """
        Return the cues that fire on an observed image: fig. 6's rule, then the plug-ins.

        Parameters
        ----------
        rule : Rule
            The detection rule, or a running turn's clear rule.
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        Returns
        -------
        list of str
            The cues that fire, in order.

        """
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
