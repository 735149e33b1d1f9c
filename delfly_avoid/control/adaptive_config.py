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
The adaptive policy's configuration: its own fields and rows, and its plug-ins' values.

:class:`AdaptiveConfig` holds the policy's thresholds, side, turn, gate, relative
appearance and weave (the ``adaptive.*`` parameters) and, in ``plugins``, each side
rule's and detection's own values (``adaptive.<plug-in>.<parameter>``; their rows and
defaults are the plug-ins'). :func:`rows` gives the rows as the registries hold them now;
:func:`old_names` the renamed ones, taken for one release. See :mod:`.adaptive` for what
each one does. No rclpy.
"""

from dataclasses import dataclass, field, fields, replace
from functools import partial
from types import SimpleNamespace
import warnings

from .detections import DETECTIONS
from .policy import TURN_MAX_STEP_S
from .sides import SIDE_RULES, summaries
from ..base.configs import field_default
from ..base.plugins import settings
from ..base.spec import Param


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

        Parameters
        ----------
        values : dict
            The policy's parameters by name (without ``adaptive.``).

        Returns
        -------
        AdaptiveConfig
            The config (its ``check`` says whether it is consistent).

        """
        return cls().updated(values)

    def updated(self, values):
        """
        Return a copy with ``values`` (fields and ``<plug-in>.<parameter>``) changed.

        Parameters
        ----------
        values : dict
            Field names and ``<plug-in>.<parameter>`` names, with their values; an old name is
            taken with a FutureWarning.

        Returns
        -------
        AdaptiveConfig
            The new config (KeyError for a plug-in or parameter it does not have).

        """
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
