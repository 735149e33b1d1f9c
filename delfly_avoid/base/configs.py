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
Helpers the cores share: configs from parameter dicts, and quoting inputs.

A config dataclass is built from a parameter dict, a field's default is read back for
the parameter tables, and an input is quoted, cut short, in a log line or a refusal.
No rclpy.

Each core's config dataclass (``textons.TextonConfig``, ``optic_flow.FlowConfig``,
``control.ControlConfig`` and each policy's, ``link.mavlink.LinkConfig``,
``sim.vehicle.VehicleConfig``) holds its own defaults;
``delfly_avoid.base.params`` takes them from there for the nodes' parameter tables.
"""

import dataclasses

QUOTE = 100                # characters of an input quoted in a reason or a log line


def quote(value, limit=QUOTE):
    """Return repr(value), cut to ``limit`` characters (inputs in logs and reasons)."""
    text = repr(value)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def config_from(cls, values, **extra):
    """Build a config dataclass from a parameter dict (unknown keys ignored)."""
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in values.items() if k in names}, **extra)


def field_default(cls, name):
    """Return the default of field ``name`` of dataclass ``cls`` (a tuple as a list)."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            if f.default is not dataclasses.MISSING:
                value = f.default
            elif f.default_factory is not dataclasses.MISSING:
                value = f.default_factory()
            else:
                raise KeyError(f'{cls.__name__}.{name} has no default')
            return list(value) if isinstance(value, tuple) else value
    raise KeyError(f'{cls.__name__} has no field {name!r}')
