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
Named plug-ins, one way: the policies, the adaptive policy's side rules and detections.

A :class:`Registry` is a dict from name to plug-in, in the order added. :meth:`~Registry.add`
refuses a name that is taken, :meth:`~Registry.remove` refuses the shipped ones (those
added before :meth:`~Registry.ship`). A plug-in that owns parameters describes them with
its own rows (``params``, names local to it); :func:`settings` gives their values as one
object, the defaults from the rows and the values given over them (nav2's pattern: the
rows appear under the plug-in's name, ``<policy>.<plug-in>.<parameter>``). No rclpy.
"""

from types import SimpleNamespace


def settings(rows, values=None):
    """
    Return a plug-in's parameter values: ``rows``' defaults, with ``values`` over them.

    Attribute access by the rows' names (``own.keep_s``); a name of ``values`` that no
    row has is a KeyError.
    """
    own = {p.name: p.default for p in rows}
    unknown = set(values or {}) - set(own)
    if unknown:
        raise KeyError(f'no parameter {sorted(unknown)[0]!r}; the parameters: {list(own)}')
    own.update(values or {})
    return SimpleNamespace(**own)


class Registry(dict):
    """Plug-ins by name, in the order added; the shipped ones cannot be removed."""

    def __init__(self, kind):
        super().__init__()
        self.kind = kind              # what a plug-in is, for the messages ('policy' ...)
        self.shipped = ()

    def add(self, name, item):
        """Add ``item`` under ``name``, which must be new (ValueError); return the item."""
        if name in self:
            raise ValueError(f'a {self.kind} called {name!r} is registered already')
        self[name] = item
        return item

    def remove(self, name):
        """Remove a plug-in added after the shipped ones (ValueError for a shipped one)."""
        if name in self.shipped:
            raise ValueError(f'{name!r} is a shipped {self.kind}')
        self.pop(name, None)

    def ship(self):
        """Mark every plug-in there is now as shipped."""
        self.shipped = tuple(self)
