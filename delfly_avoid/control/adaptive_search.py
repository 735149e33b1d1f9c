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
The adaptive policy's search space (the tuner's) and its ablation variants.

:func:`space` is the policy's own ranges (:data:`SPACE`) and the side rule choice, then
each plug-in's own (``<plug-in>.<parameter>``, from the side rules' and detections'
registries as they are now). ``turn_max_s`` is searched as ``turn_min_s +
turn_extra_s``, so that it is never below it (:func:`resolve_searched`). No rclpy.
"""

from .paper import PaperConfig
from .policy import Range
from .sides import SIDE_RULES

# the policy's own searched parameters (the side rule and the plug-ins' come from their
# registries: space())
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
    'side_entropy_margin': Range(0.2, 3.0),
    'side_tau_max': Range(0.5, 5.0),
    'side_margin': Range(0.0, 0.5),
    'side_memory_s': Range(0.0, 3.0),
}
THRESHOLDS = ('tau_max', 'tau_sigma_max', 'entropy_threshold', 'yaw_rate_gate_deg_s')


def space(plugin_classes):
    """
    Return {parameter: Range}: the policy's own, the side rule, every plug-in's own.

    Parameters
    ----------
    plugin_classes : callable
        Returns the plug-ins by name (side rules, then detections).

    Returns
    -------
    dict
        {parameter name without ``adaptive.``: Range}.

    """
    out = dict(SPACE)
    classes = plugin_classes()
    out['side_rule'] = Range(choices=tuple(SIDE_RULES))
    for name, cls in classes.items():
        out.update({f'{name}.{k}': r for k, r in cls.space.items()})
    return out


def resolve_searched(values, turn_min_s):
    """
    Return parameter values from searched ones (turn_extra_s -> turn_max_s).

    ``turn_min_s`` (s) is the policy's default, for values that do not search it.

    Parameters
    ----------
    values : dict
        Searched values by name.
    turn_min_s : float
        The policy's default least turn (s), for values that do not search it.

    Returns
    -------
    dict
        Parameter values by name (``turn_max_s`` in s from ``turn_extra_s``).

    """
    out = {k: v for k, v in values.items() if k != 'turn_extra_s'}
    if 'turn_extra_s' in values:
        out['turn_max_s'] = out.get('turn_min_s', turn_min_s) + values['turn_extra_s']
    return out


def searched_value(cfg, name):
    """
    Return the searched quantity ``name`` of a config (turn_extra_s, plug-ins' too).

    Parameters
    ----------
    cfg : AdaptiveConfig
        The config.
    name : str
        A searched name: a field, ``turn_extra_s`` or ``<plug-in>.<parameter>``.

    Returns
    -------
    object
        Its value in ``cfg``.

    """
    if name == 'turn_extra_s':
        return cfg.turn_max_s - cfg.turn_min_s
    plugin, dot, param = name.partition('.')
    return getattr(cfg.plugins[plugin], param) if dot else getattr(cfg, name)


def variants(cfg):
    """
    Return the ablation's [(label, {parameter: value})]: one ingredient changed at a time.

    The fixed side (``right``; ``away`` when that is ``cfg``'s), a fixed turn, no clear
    threshold (when it has one), the other side of the gate waiver, no near half, the
    plain half switched the other way, no flow lost, and fig. 6's thresholds.

    Parameters
    ----------
    cfg : AdaptiveConfig
        The config the ablation starts from (the shipped one).

    Returns
    -------
    list of tuple
        (label, {parameter name without ``adaptive.``: value}).

    """
    other_side = 'right' if cfg.side_rule != 'right' else 'away'
    if cfg.chain_window_s > 0:
        gate = ('without gate waiver (chain_window_s 0)', {'chain_window_s': 0.0})
    else:
        gate = (f'gate waived for {cfg.turn_min_s:g} s after a turn',
                {'chain_window_s': cfg.turn_min_s})
    paper = PaperConfig()
    if cfg.plugins['half_appearance'].entropy_threshold > 0:
        half_appearance = ('without half appearance (half_appearance.entropy_threshold 0)',
                           {'half_appearance.entropy_threshold': 0.0})
    else:
        half_appearance = ('with half appearance (half_appearance.entropy_threshold 2, '
                           'margin 0.5)', {'half_appearance.entropy_threshold': 2.0,
                                           'side_entropy_margin': 0.5})
    clear = [('without the clear threshold (clear_entropy_threshold 0)',
              {'clear_entropy_threshold': 0.0})] if cfg.clear_entropy_threshold > 0 else []
    return [
        (f'side_rule {other_side}', {'side_rule': other_side}),
        ('without length (a fixed turn)', {'turn_max_s': cfg.turn_min_s}),
        *clear,
        gate,
        ('without half (half.tau_max 0)', {'half.tau_max': 0.0}),
        half_appearance,
        ('without flow lost (flow_lost.after_s 0)', {'flow_lost.after_s': 0.0}),
        ("with fig. 6's thresholds", {k: getattr(paper, k) for k in THRESHOLDS
                                      if getattr(paper, k) != getattr(cfg, k)}),
    ]
