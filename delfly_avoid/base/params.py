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
Every node's parameters, by node: an index of the rows their cores own.

Each core describes its parameters with :class:`~delfly_avoid.base.spec.Param` rows beside its
config dataclass, whose defaults they take (``textons.PARAMS``, ``optic_flow.PARAMS`` and
``overlay.PARAMS``, ``control.rows``, ``link.mavlink.PARAMS``, ``capture.PARAMS``,
``sim.rows.PARAMS``); this module only says which rows make which node, by module name,
and imports a node's rows when they are asked for: a ground-station node never loads the
simulator to read its parameters. The ROS shell (``nodes/parameters.py``) turns each row
into a declared parameter with a ``ParameterDescriptor``; ``config/delfly_avoid.yaml`` is
generated from here (``python -m delfly_avoid.tools.write_config``) and a test checks that
the two agree. No rclpy in this module.
"""

from collections.abc import Mapping
import importlib
import warnings

from .spec import validate  # noqa: F401 (P.validate: the one check of a value)

# node -> the rows that make it, in order: (module, attribute); a callable attribute is
# called (the rudder_controller's rows follow the policy registry as it is)
INDEX = {
    'camera_source': (('delfly_avoid.vision.capture', 'PARAMS'),),
    'texton_entropy': (('delfly_avoid.vision.textons', 'PARAMS'),
                       ('delfly_avoid.vision.images', 'INPUT_PARAMS')),
    'optic_flow': (('delfly_avoid.vision.optic_flow', 'PARAMS'),
                   ('delfly_avoid.vision.images', 'INPUT_PARAMS'),
                   ('delfly_avoid.vision.overlay', 'PARAMS')),
    'rudder_controller': (('delfly_avoid.control.rows', 'rows'),),
    'mavlink_bridge': (('delfly_avoid.link.mavlink', 'PARAMS'),),
    'delfly_sim': (('delfly_avoid.sim.rows', 'PARAMS'),),
}


def rows_of(node):
    """Return a node's rows (a tuple of Param), importing the modules that own them."""
    out = ()
    for module, name in INDEX[node]:
        rows = getattr(importlib.import_module(module), name)
        out += tuple(rows() if callable(rows) else rows)
    return out


class _Nodes(Mapping):
    """Every node's rows by node name, read from their owners when asked for."""

    def __getitem__(self, node):
        return rows_of(node)

    def __iter__(self):
        return iter(INDEX)

    def __len__(self):
        return len(INDEX)


NODES = _Nodes()


def defaults(node):
    """Return {name: default} for one node."""
    return {p.name: p.default for p in NODES[node]}


def spec(node, name, warn=None):
    """
    Return the Param of ``node`` called ``name``, or that had it as its old name.

    An old name is taken for one release: the message goes to ``warn`` (default: a
    FutureWarning). KeyError for a name the node never had.
    """
    rows = NODES[node]
    for p in rows:
        if p.name == name:
            return p
    for p in rows:
        if p.old and p.old == name:
            message = f'{name} is now {p.name}; the old name goes in the next release'
            if warn is None:
                warnings.warn(message, FutureWarning, stacklevel=2)
            else:
                warn(message)
            return p
    raise KeyError(f'{node} has no parameter {name!r}')
