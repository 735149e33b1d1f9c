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
Parameter binding: declare a node's parameters from delfly_avoid.base.params, check changes.

A change is validated in the on-set callback and applied in the post-set callback, as in
ros2/demos ``demo_nodes_py/parameters``. The node gives two functions:

- ``prepare(values)`` gets the complete proposed set of values and builds what the node
  would run with (a core config, an engine, a loaded file), without touching the node.
  Raising ValueError refuses the change with that reason; the old values stay.
- ``apply(prepared, changed)`` runs after rclpy has taken the change, with what
  ``prepare`` built and the names of the parameters that changed.

The start values are prepared the same way; the node builds itself from
:attr:`Parameters.prepared`.
"""

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from ..base import params as P
from ..base.configs import QUOTE


def descriptor(spec):
    """Build a ParameterDescriptor (description, ranges) from a Param spec."""
    text = spec.description + (f' [{spec.unit}]' if spec.unit else '')
    if spec.choices:
        text += f' One of: {", ".join(map(str, spec.choices))}.'
    d = ParameterDescriptor(description=text, read_only=spec.read_only)
    if spec.kind is float and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    elif spec.kind is int and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                        step=1)]
    else:
        lim = [f'{k} {v}' for k, v in (('min', spec.lo), ('max', spec.hi)) if v is not None]
        if lim:
            d.additional_constraints = 'each element: ' + ', '.join(lim)
    return d


def _plain(value):
    """Turn rclpy's array values into Python lists."""
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return value


class Parameters:
    """Declare a node's parameters from its specs; validate on set, apply after set."""

    def __init__(self, node, node_name, prepare=None, apply=None):
        self._node = node
        self._specs = {s.name: s for s in P.NODES[node_name]}
        self._prepare = prepare or (lambda values: None)
        self._apply = apply
        self._pending = None           # (values, prepared) of the change being set
        self.values = {s.name: self._declare(s) for s in self._specs.values()}
        self._old = {s.old: s for s in self._specs.values() if s.old}
        for old, s in self._old.items():
            self._take_old(old, s)
        try:
            self.prepared = self._prepare(dict(self.values))
        except ValueError as e:
            # start values that do not go together: all back to the defaults, logged
            node.get_logger().error(f'invalid start values, using the defaults: '
                                    f'{str(e)[:QUOTE * 2]}')
            self.values = {name: s.default for name, s in self._specs.items()}
            node.set_parameters([rclpy.parameter.Parameter(n, value=v)
                                 for n, v in self.values.items()])
            self.prepared = self._prepare(dict(self.values))
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _declare(self, s):
        node = self._node
        try:
            value = _plain(node.declare_parameter(s.name, s.default, descriptor(s)).value)
        except (InvalidParameterTypeException, InvalidParameterValueException) as e:
            # a start value of the wrong type or out of range: refuse it, keep running
            node.get_logger().error(f'invalid start value of {s.name}, using the default '
                                    f'{s.default!r}: {str(e)[:QUOTE * 2]}')
            value = _plain(node.declare_parameter(s.name, s.default, descriptor(s),
                                                  ignore_override=True).value)
        reason = P.validate(s, value)
        if reason:
            node.get_logger().error(f'invalid start value, using the default '
                                    f'{s.default!r}: {reason}')
            node.set_parameters([rclpy.parameter.Parameter(s.name, value=s.default)])
            value = s.default
        return value

    def _take_old(self, old, spec):
        """
        Declare a renamed parameter's old name; take a start value given under it.

        For one release, with a warning: launch files and YAML files that set the old name
        keep working; setting it while the node runs is refused with the new name.
        """
        node = self._node
        text = f'The old name of {spec.name}: a start value is taken, with a warning.'
        try:
            given = _plain(node.declare_parameter(
                old, spec.default, ParameterDescriptor(description=text)).value)
        except (InvalidParameterTypeException, InvalidParameterValueException):
            given = spec.default
        if given == spec.default:
            return
        if self.values[spec.name] != spec.default:
            node.get_logger().warning(f'{old} is now {spec.name}: both given, {spec.name} '
                                      f'= {self.values[spec.name]!r} taken')
            return
        reason = P.validate(spec, given)
        if reason:
            node.get_logger().error(f'invalid start value of {old} (now {spec.name}), '
                                    f'using the default {spec.default!r}: {reason}')
            return
        node.get_logger().warning(f'{old} is now {spec.name}: taken as {spec.name} = '
                                  f'{given!r}; the old name goes in the next release')
        node.set_parameters([rclpy.parameter.Parameter(spec.name, value=given)])
        self.values[spec.name] = given

    def __getitem__(self, name):
        return self.values[name]

    def _proposed(self, changes):
        """Return the complete proposed set of values (the spec checks raise ValueError)."""
        new = dict(self.values)
        for p in changes:
            if p.name in self._old:
                raise ValueError(f'{p.name} is now {self._old[p.name].name}: set that')
            spec = self._specs.get(p.name)
            if spec is None:          # e.g. use_sim_time: not ours
                continue
            value = _plain(p.value)
            if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            reason = P.validate(spec, value)
            if reason:
                raise ValueError(reason)
            new[p.name] = value
        return new

    def _on_set(self, changes):
        """Validate (on-set callback): nothing of the node changes here."""
        self._pending = None
        try:
            new = self._proposed(changes)
            if new != self.values:
                self._pending = (new, self._prepare(dict(new)))
        except ValueError as e:
            reason = str(e)
            self._node.get_logger().warning(f'parameter change refused: {reason}')
            return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _post_set(self, changes):
        """Apply (post-set callback): the change has been taken."""
        pending, self._pending = self._pending, None
        if pending is None:
            return
        new, prepared = pending
        changed = {k for k, v in new.items() if self.values[k] != v}
        self.values, self.prepared = new, prepared
        if self._apply is not None:
            self._apply(prepared, changed)
