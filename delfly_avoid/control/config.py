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
The controller's configuration: the cues in use, the staleness, the policy and its config.

:class:`ControlConfig` holds what the synchroniser and every policy share (which cues,
``input_timeout``, ``appearance_rate_hz``), the name of the policy that flies
(``controller``), and one config per registered policy (``policies``, by name; also
readable as ``config.paper``, ``config.adaptive`` ...). Each policy's config dataclass
owns its defaults, in the policy's own module. No rclpy.
"""

from dataclasses import dataclass, field, fields, replace
import warnings

from ..base.configs import config_from
from ..vision.lens import FOV_HORIZONTAL_DEG


# the cue selections: the rudder_controller parameters of each (which cues the policy
# uses); None = no controller and no bridge: the rudder stays with the pilot, who flies
# straight. Which policy flies is the controller parameter, apart from this.
CUES = {
    'both': {'use_optic_flow': True, 'use_appearance': True},
    'optic_flow': {'use_optic_flow': True, 'use_appearance': False},
    'appearance': {'use_optic_flow': False, 'use_appearance': True},
    'none': None,
}
# the old spellings, accepted for one release with a warning
OLD_CUES = {'paper': 'both'}


def cue_selection(name, warn=None):
    """
    Return the cue selection ``name`` names, else ValueError.

    An old spelling is passed to ``warn`` with the message (default: a FutureWarning).

    Parameters
    ----------
    name : str
        A key of :data:`CUES`, or an old spelling.
    warn : callable, optional
        Gets the message of an old spelling (default: a FutureWarning).

    Returns
    -------
    str
        The selection's name now.

    """
    if name in OLD_CUES:
        message = (f'the cue selection {name!r} is now {OLD_CUES[name]!r}; the old name '
                   'goes in the next release')
        if warn is None:
            warnings.warn(message, FutureWarning, stacklevel=2)
        else:
            warn(message)
        name = OLD_CUES[name]
    if name not in CUES:
        raise ValueError(f'no cue selection {name!r}; the selections: {list(CUES)}')
    return name


def _registry():
    from . import registry       # (the policies import this module's neighbours)
    return registry


def _default_controller():
    return _registry().DEFAULT


@dataclass
class ControlConfig:
    """
    What the synchroniser and the policies share, the policy in use, and every policy's config.

    ``controller`` names the policy that decides (default: the registry's DEFAULT);
    ``policies`` holds a config per registered policy, by name (missing ones are filled
    in with their defaults).
    """

    use_optic_flow: bool = True
    use_appearance: bool = True
    input_timeout: float = 0.5          # s
    appearance_rate_hz: float = 0.0     # > 0: wait for the entropy of the images it is due on
    fov_horizontal_deg: float = FOV_HORIZONTAL_DEG   # the camera's: where the halves look
    controller: str = field(default_factory=_default_controller)
    policies: dict = field(default_factory=dict)

    def __post_init__(self):
        given = self.policies           # the registered ones not given: their defaults
        self.policies = {name: given[name] if name in given else p.make_config()
                         for name, p in _registry().POLICIES.items()}
        self.policies.update(given)

    def __getattr__(self, name):
        policies = self.__dict__.get('policies')
        if policies is not None and name in policies:
            return policies[name]
        raise AttributeError(f'{type(self).__name__} has no {name!r}')

    @classmethod
    def of(cls, controller, **values):
        """
        Return the config flying ``controller``, its own fields and the shared ones by name.

        ``ControlConfig.of('paper', tau_max=2.0, input_timeout=1.0)``: the names of the
        shared fields go to this config, every other one to the policy's config (a
        plug-in's as ``**{'memory.keep_s': 6.0}``).

        Parameters
        ----------
        controller : str
            The policy that flies.
        **values
            Shared fields and the policy's own (a plug-in's as ``**{'memory.keep_s': 6.0}``).

        Returns
        -------
        ControlConfig
            The config.

        """
        shared = {f.name for f in fields(cls)}
        cfg = cls(controller=controller, **{k: v for k, v in values.items() if k in shared})
        own = {k: v for k, v in values.items() if k not in shared}
        policy = cfg.policies[controller]
        update = getattr(policy, 'updated', None)   # a config with plug-ins' values
        cfg.policies[controller] = update(own) if update else replace(policy, **own)
        return cfg

    @classmethod
    def from_params(cls, values):
        """
        Build from the node's parameter dict: shared names, ``<policy>.*`` per policy.

        Parameters
        ----------
        values : dict
            rudder_controller's parameters by name.

        Returns
        -------
        ControlConfig
            The config (its ``check`` says whether it is consistent).

        """
        policies = {}
        for name, p in _registry().POLICIES.items():
            prefix = name + '.'
            policies[name] = p.make_config(
                {k[len(prefix):]: v for k, v in values.items() if k.startswith(prefix)})
        return config_from(cls, values, policies=policies)

    def check(self):
        """Return None when consistent, else the reason."""
        if self.appearance_rate_hz < 0:
            return 'appearance_rate_hz must be >= 0 (0 = decide at once)'
        if not (self.use_optic_flow or self.use_appearance):
            return ('at least one cue must be on (use_optic_flow or use_appearance); '
                    'stop the node to hand the rudder back to the pilot')
        names = list(_registry().POLICIES)
        if self.controller not in names:
            return f'controller must be one of {names}, not {self.controller!r}'
        for name in names:
            check = getattr(self.policies[name], 'check', None)
            reason = check() if check else None
            if reason:
                return reason
        return None
