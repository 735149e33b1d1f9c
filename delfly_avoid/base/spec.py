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
A parameter described without ROS: name, typed default, description, range, check.

The cores and the policies describe their parameters with :class:`Param` rows (a policy's
rows live in its own module); ``delfly_avoid.base.params`` gathers them into every node's
table and ``nodes/parameters.py`` turns each row into a declared parameter with a
``ParameterDescriptor``. :func:`validate` is the one check of a value against its row.
No rclpy.
"""

from dataclasses import dataclass, replace
import math
import os
from typing import Callable, Optional

from .configs import quote

RATE = {'lo': 0.1, 'hi': 1000.0, 'unit': 'Hz'}


@dataclass(frozen=True)
class Param:
    """One parameter of one node."""

    name: str
    default: object
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[tuple] = None
    check: Optional[Callable[[object], Optional[str]]] = None
    read_only: bool = False
    unit: str = ''
    max_len: Optional[int] = None      # strings / lists; default MAX_STRING / MAX_LIST
    old: str = ''          # the name it had: a start value under it is taken for one release

    @property
    def kind(self):
        """Return the Python type of the value (bool, int, float, str, list)."""
        return type(self.default)


def _type_ok(spec, value):
    kind = spec.kind
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, float)
    if kind is str:
        return isinstance(value, str)
    if kind in (list, tuple):
        return isinstance(value, (list, tuple))
    return False


MAX_STRING = 4096          # characters of any string parameter (paths, connections)
MAX_LIST = 64              # elements of any list parameter


def validate(spec, value):
    """Return None when ``value`` is acceptable for ``spec``, else the reason."""
    if not _type_ok(spec, value):
        return (f'{spec.name}: expected {spec.kind.__name__}, '
                f'got {type(value).__name__} {quote(value)}')
    limit = spec.max_len or (MAX_STRING if spec.kind is str else MAX_LIST)
    if isinstance(value, (str, list, tuple)) and len(value) > limit:
        what = 'characters' if isinstance(value, str) else 'elements'
        return f'{spec.name}: {len(value)} {what}, more than the {limit} allowed'
    values = list(value) if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            return f'{spec.name}: {v!r} is not a finite number'
        if spec.lo is not None and isinstance(v, (int, float)) and v < spec.lo:
            return f'{spec.name}: {v!r} is below the minimum {spec.lo}'
        if spec.hi is not None and isinstance(v, (int, float)) and v > spec.hi:
            return f'{spec.name}: {v!r} is above the maximum {spec.hi}'
    if spec.choices is not None and value not in spec.choices:
        return f'{spec.name}: {quote(value)} is not one of {list(spec.choices)}'
    if spec.check is not None:
        return spec.check(value)
    return None


def prefixed(prefix, rows):
    """
    Return ``rows`` with their names under ``prefix`` (``'adaptive'`` -> ``adaptive.x``).

    An old name goes under the prefix too (``old`` is relative to the same place).
    """
    return tuple(replace(p, name=f'{prefix}.{p.name}',
                         old=f'{prefix}.{p.old}' if p.old else '') for p in rows)


def path_exists_or_empty(value):
    """Return None for '' or the path of a file, else the reason (a row's ``check``)."""
    if value == '' or os.path.isfile(os.path.expanduser(value)):
        return None
    return f'no such file: {quote(value)}'
