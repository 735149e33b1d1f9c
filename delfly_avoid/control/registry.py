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
The avoidance policies the ``controller`` parameter chooses from: one line each.

A new policy is one module (its config dataclass, its parameter rows, the policy class
and a :class:`~.policy.Plugin`, as :mod:`.paper` and :mod:`.adaptive`) plus one line in
:data:`POLICIES` below. Everything else is derived from here: ``controller``'s choices,
the rudder_controller node's ``<policy>.*`` parameters (and so ``config/delfly_avoid.yaml``
and docs/nodes.md), the configs in :class:`~.config.ControlConfig`, the tuner's search
space and the ablation's variants. No rclpy.
"""

from . import adaptive, paper, path
from ..base.plugins import Registry

POLICIES = Registry('policy')
POLICIES.add(paper.PLUGIN.name, paper.PLUGIN)          # fig. 6 exactly
POLICIES.add(adaptive.PLUGIN.name, adaptive.PLUGIN)    # the turn that picks its side and length
POLICIES.add(path.PLUGIN.name, path.PLUGIN)            # the oracles' form on the camera's cues
POLICIES.ship()
DEFAULT = 'adaptive'     # the node's and the cores' default ``controller`` (docs/control.md)


def plugin(name):
    """
    Return the Plugin of the policy called ``name`` (KeyError names the choices).

    Parameters
    ----------
    name : str
        The policy's name.

    Returns
    -------
    Plugin
        The policy's record.

    """
    try:
        return POLICIES[name]
    except KeyError:
        raise KeyError(f'no policy {name!r}; the policies: {list(POLICIES)}') from None


def register(new):
    """
    Add a policy (a Plugin) at run time; return it. Its name must be new.

    Parameters
    ----------
    new : Plugin
        The policy's record.

    Returns
    -------
    Plugin
        ``new``.

    """
    return POLICIES.add(new.name, new)


def unregister(name):
    """
    Remove a policy added with :func:`register` (the shipped ones stay).

    Parameters
    ----------
    name : str
        The policy's name.

    """
    POLICIES.remove(name)
