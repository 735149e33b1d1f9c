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
What a policy is: the protocol every avoidance policy keeps, and its plug-in record.

A policy decides what to do with one image's cues (:class:`~.decisions.Image`) at a time;
the synchroniser (:mod:`.sync`) says which image and when, and knows no policy. A policy
module holds four things: its config dataclass (the defaults), its parameter rows
(:class:`~delfly_avoid.base.spec.Param`, names without the policy's prefix), the policy class,
and a :class:`Plugin` that ties them together. One line in :mod:`.registry` then makes
it a choice of the ``controller`` parameter: its parameters appear on the node as
``<name>.<parameter>``, in ``config/delfly_avoid.yaml`` and in docs/nodes.md, and the
tuner and the ablation find its search space and its variants there. No rclpy.
"""

from dataclasses import dataclass, field
from typing import Callable, Optional, Protocol

from .. import cues as C
from ..base.configs import config_from

STRAIGHT, TURNING = 'straight', 'turning'
TURN_MAX_STEPS = 16        # a turn is at most 16 (command, duration) steps ...
TURN_MAX_STEP_S = 10.0     # ... of at most 10 s each: no turn can run away
TIME_EPS = 1e-6            # s: a turn step ends at its duration, whatever the float rounding
# the cues of the image halves (the cue table's HALF rows: optic_flow/halves, the
# optic-flow time-to-impact of each half, and appearance/halves, their TMG); a policy
# names in ``needs`` the cues of the table, beyond an image's own, it decides on, and the
# synchroniser waits for them
HALF_CUES = tuple(c.name for c in C.TABLE.values() if c.per == C.HALF)


class Policy(Protocol):
    """
    The protocol of an avoidance policy.

    Constructed with the controller's :class:`~.config.ControlConfig` (its own section is
    ``config.policies[name]``); :attr:`config` may be set again at any time (a running
    turn keeps the shape it started with).
    """

    state: str            # STRAIGHT or TURNING
    turns: int            # turns started
    gate_blocks: int      # detections the yaw-rate gate kept from starting a turn

    @property
    def needs(self) -> frozenset:
        """Return the cues of the table beyond the DECIDED and SAMPLED ones it decides on now."""

    def abort(self) -> bool:
        """End a running turn at once; return whether one was running."""

    def decide(self, t, image):
        """
        Return the Decision at time t (s) for the image due now, or None if none is.

        Parameters
        ----------
        t : float
            The time now (s), on the clock of the cues' stamps.
        image : Image or None
            The image due now (:class:`~.decisions.Image`), or None.

        Returns
        -------
        Decision or None
            The rudder command in [-1, 1] (positive = left), the state, a new turn's event.

        """

    def detects(self, image) -> list:
        """
        Return the cues that fire on an image as a detection would, starting no turn.

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        Returns
        -------
        list of str
            The cues that fire.

        """

    def counters(self) -> dict:
        """Return the policy's counters by name (``turns`` and ``gate_blocks`` at least)."""


class PolicyBase(Policy):
    """
    What the shipped policies share: the ``config`` property, their own section, counters.

    It derives from the :class:`Policy` protocol, whose methods document what a policy's
    ``decide``, ``detects`` and ``abort`` take and give.

    A subclass names itself (``name``, its registry name), gets its own config as
    ``self.own`` each time ``config`` is set, and may refine :meth:`configured`.
    """

    name = ''
    needs = frozenset()

    def __init__(self, config):
        self.state, self.turns, self.gate_blocks = STRAIGHT, 0, 0
        self.config = config

    @property
    def config(self):
        """Return the controller's configuration."""
        return self._config

    @config.setter
    def config(self, cfg):
        self._config, self.own = cfg, cfg.policies[self.name]
        self.configured()

    def configured(self):
        """Take a new configuration into use (called each time ``config`` is set)."""

    def counters(self):
        """Return the turns started and the detections the gate blocked."""
        return {'turns': self.turns, 'gate_blocks': self.gate_blocks}


@dataclass(frozen=True)
class Range:
    """A searched parameter of the tuner: [lo, hi] (float), or one of ``choices``."""

    lo: float = 0.0
    hi: float = 1.0
    choices: tuple = ()


@dataclass(frozen=True)
class Plugin:
    """
    One avoidance policy, as the registry holds it.

    ``params`` are its parameter rows without the prefix (or a callable giving them, when
    they follow registries of plug-ins); ``space`` ({parameter: Range}, the tuner's, or a
    callable giving it) and ``variants`` (a callable of its config giving [(label, {parameter:
    value})], the ablation's) may be empty; ``resolve`` maps searched values to parameter
    values when a searched quantity is not a parameter itself.
    """

    name: str
    policy: type
    config: type
    params: object                            # a tuple of Param, or a callable giving one
    summary: str                              # one line, for the controller parameter
    space: object = field(default_factory=dict)   # {parameter: Range}, or a callable
    variants: Optional[Callable] = None
    resolve: Optional[Callable] = None
    searched: Optional[Callable] = None

    def rows(self):
        """Return the policy's parameter rows: ``params``, or what calling it gives now."""
        return tuple(self.params() if callable(self.params) else self.params)

    def search_space(self):
        """Return the tuner's space {parameter: Range}: ``space``, or what calling it gives now."""
        return dict(self.space() if callable(self.space) else self.space)

    def make_config(self, values=None):
        """
        Return the policy's config from its parameter dict (names without the prefix).

        Parameters
        ----------
        values : dict, optional
            The policy's parameters by name (without its prefix).

        Returns
        -------
        object
            The policy's config dataclass.

        """
        build = getattr(self.config, 'from_params', None)
        return build(values or {}) if build else config_from(self.config, values or {})
