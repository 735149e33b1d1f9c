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
of its own), and also on a near image half, a plain image half and optic flow lost
(:func:`detect_adaptive`; each one a parameter, 0 = off). Its turn goes beyond fig. 6 in
three ways, each of which one parameter switches back to the paper's behaviour:

* **Side** (``turn_direction = 'away'``): the turn goes away from the nearer image half.
  Each half's optic-flow time-to-impact (``Image.tau_left``, ``tau_right``) gives its
  nearness 1 / tau (1/s; a receding half has none); the turn goes right (negative
  command, REP 103) when the left half is nearer by more than ``side_margin``, left when
  the right half is, and to the side of the last turn on a tie (to the right at first).
  A turn that starts within ``side_memory_s`` of the last one's end keeps its side, so
  that in a corner the MAV does not swing back into the wall it just turned from.
  ``'right'`` turns right always, as the paper's c = -0.8.
* **Length**: a turn lasts at least ``turn_min_s`` and goes on while the images decided
  during it still fire, up to ``turn_max_s``; it always ends by that bound, and the image
  decided at its end never starts the next one. Both are judged on the images' capture
  stamps (the first image at or past the bound ends it), so the turns are the same
  whatever the order in which an image's messages arrive. ``turn_min_s = turn_max_s =
  1.5`` is the paper's open-loop turn, to the frame.
* **Gate**: within ``chain_window_s`` after a turn ends, a detection starts a new turn
  (to the same side) whatever the yaw rate: the yaw of the turn just ended would
  otherwise block the turn that a wall still ahead needs. 0 = the paper's gate always.

With ``turn_direction = 'right'``, ``turn_min_s = turn_max_s = 1.5``, ``chain_window_s =
0`` and ``turn_command = 0.8`` it turns as fig. 6 does. No rclpy.
"""

import dataclasses
import math

from .config import TIME_EPS
from .decisions import Decision, direction_of, Event
from .paper import detect, gate_blocks, STRAIGHT, TURNING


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


def detect_adaptive(rule, cfg, image, flow_lost_for=0.0):
    """
    Return the cues that fire: the paper's rule on the adaptive thresholds, and more.

    'half' for a near image half (optic flow), 'half_appearance' for one half plainer
    than the other (appearance variation), 'flow_lost' when the optic flow has given no
    estimate for ``flow_lost_for`` s (capture stamps) up to this image, at least
    ``cfg.flow_lost_s``.
    """
    fired = detect(rule, image.tau, image.tau_sigma, image.entropy)
    if rule.use_optic_flow and nearer_half(image) < cfg.half_tau_max:
        fired.append('half')
    if rule.use_optic_flow and cfg.flow_lost_s > 0 and \
            flow_lost_for >= cfg.flow_lost_s - TIME_EPS:
        fired.append('flow_lost')
    if rule.use_appearance and \
            plain_half(image, cfg.side_entropy_margin) < cfg.half_entropy_threshold:
        fired.append('half_appearance')
    return fired


def nearness(tau):
    """Return 1 / tau (1/s) of an approaching half, 0 for a receding one, NaN if unknown."""
    if math.isnan(tau):
        return math.nan
    return 1.0 / tau if tau > 0 else 0.0


class AdaptivePolicy:
    """STRAIGHT -> TURNING (a side, a length) -> STRAIGHT; see the module docstring."""

    def __init__(self, config):
        self.config = config
        self.state = STRAIGHT
        self.turn_start = None
        self.turn = None               # the running turn's (min s, max s, command)
        self.persists = False          # the newest image decided in the turn still fires
        self._extending = False        # the running turn has gone on past turn_min_s
        self.last_sign = 0             # -1 right, +1 left: the last turn's side
        self.turn_end = None           # when the last turn ended
        self.turns = 0
        self.gate_blocks = 0
        self.chained = 0               # turns started in the chain window, past the gate
        self.extended = 0              # turns that went on past turn_min_s
        self.lost_since = None         # stamp of the first of the images without optic flow

    @property
    def config(self):
        """Return the controller's configuration."""
        return self._config

    @config.setter
    def config(self, cfg):
        self._config = cfg
        a = cfg.adaptive
        # the paper's rule and gate on the adaptive thresholds
        self.rule = dataclasses.replace(
            cfg, tau_max=a.tau_max, tau_sigma_max=a.tau_sigma_max,
            entropy_threshold=a.entropy_threshold, yaw_rate_gate_deg_s=a.yaw_rate_gate_deg_s)

    @property
    def needs_sides(self):
        """Return True when the side or a detection comes from the image halves."""
        a = self.config.adaptive
        return a.turn_direction == 'away' or a.half_tau_max > 0 or \
            a.half_entropy_threshold > 0

    def abort(self):
        """End a running turn at once (stale inputs, time running backwards)."""
        ended = self.state == TURNING
        self.lost_since = None
        self.state, self.turn_start, self.turn = STRAIGHT, None, None
        return ended

    def side(self, t, image, chained, fired=()):
        """
        Return the sign of the new turn's command (-1 right, +1 left) and where it came from.

        'fixed' (turn_direction right), 'chain' (a chained turn keeps the side), 'kept'
        (within side_memory_s of the last turn), 'halves' (the nearer optic-flow half),
        'appearance halves' (the plainer appearance half), 'tie'.
        """
        cfg = self.config.adaptive
        if cfg.turn_direction == 'right':
            return -1, 'fixed'
        if self.last_sign and chained:
            return self.last_sign, 'chain'
        if self.last_sign and cfg.side_memory_s > 0 and self.turn_end is not None and \
                t - self.turn_end <= cfg.side_memory_s:
            return self.last_sign, 'kept'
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

    def _end(self, t):
        self.state, self.turn_start, self.turn, self.turn_end = STRAIGHT, None, None, t

    def decide(self, t, image):
        """
        Return the Decision for the image due now (or None); t is the time.

        The adaptive policy is judged on images alone, on their capture stamps: a turn
        starts at an image, and whether it goes on or ends is decided at each image that
        comes while it runs, so the decisions are the same however the messages of an
        image arrive and however late the clock is. Between images the command holds;
        stale inputs (no image for input_timeout) end a running turn.
        """
        cfg = self.config.adaptive
        if self.state == TURNING:
            t_min, t_max, c = self.turn
            if image is None:
                return Decision(c, TURNING)
            self.persists = bool(detect_adaptive(self.rule, cfg, image,
                                                 self.flow_lost_for(image)))
            elapsed = image.stamp - self.turn_start
            if elapsed < t_min - TIME_EPS:
                return Decision(c, TURNING)
            if elapsed < t_max - TIME_EPS and self.persists:
                if not self._extending:
                    self._extending = True
                    self.extended += 1
                return Decision(c, TURNING)
            self._end(image.stamp)
            return Decision(0.0, STRAIGHT)     # the image at a turn's end starts none
        if image is None:
            return Decision(0.0, STRAIGHT)
        fired = detect_adaptive(self.rule, cfg, image, self.flow_lost_for(image))
        if not fired:
            return Decision(0.0, STRAIGHT)
        s = image.stamp
        chained = (cfg.chain_window_s > 0 and self.turn_end is not None and
                   s - self.turn_end <= cfg.chain_window_s)
        if gate_blocks(self.rule, image.yaw_rate) and not chained:
            self.gate_blocks += 1
            return Decision(0.0, STRAIGHT, detections=fired, blocked_by_gate=True)
        sign, why = self.side(s, image, chained, fired)
        c = sign * cfg.turn_command
        self.state, self.turn_start = TURNING, s
        self.turn = (cfg.turn_min_s, cfg.turn_max_s, c)
        self.persists, self._extending = True, False
        self.last_sign = sign
        self.turns += 1
        self.chained += chained
        values = {**image.values, 'tau_left': image.tau_left, 'tau_right': image.tau_right,
                  'entropy_left': image.entropy_left, 'entropy_right': image.entropy_right}
        event = Event(t, fired, values, image.stamp, direction_of(c), why)
        return Decision(c, TURNING, event=event, detections=fired)
