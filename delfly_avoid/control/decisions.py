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

"""What flows between the synchroniser and a policy: an image's cues, a decision, an event."""

from collections.abc import Mapping
from dataclasses import dataclass, field
import math
from typing import Optional

from .. import cues as C
from ..vision.lens import FOV_HORIZONTAL_DEG, half_bearing

# the cues an avoidance/event reports of every turn, by name
REPORTED = ('tau', 'tau_sigma', 'yaw_rate', 'entropy')
NAN = math.nan


class Image(Mapping):
    """
    The cues of one image, to be decided once: a mapping from cue value name to value.

    Every value of the cue table (:mod:`delfly_avoid.cues`) is there, NaN when its cue
    has not come (or an array per column, for a column cue): tau, tau_sigma (s) and
    yaw_rate (rad/s, REP 103) of the image's optic flow, entropy (bit) the newest TMG
    stamped at most input_timeout before it; tau_left and tau_right (s), the optic-flow
    time-to-impact of the image's halves, and entropy_left and entropy_right (bit) the TMG
    of the halves of the entropy's image. They read as ``image['tau']`` or ``image.tau``.
    ``fov_horizontal_deg`` is the camera's field of view: the halves look along
    :attr:`half_bearing` off the axis.
    """

    __slots__ = ('stamp', 'fov_horizontal_deg', '_values')

    def __init__(self, stamp, fov_horizontal_deg=FOV_HORIZONTAL_DEG, **values):
        self.stamp = float(stamp)
        self.fov_horizontal_deg = float(fov_horizontal_deg)
        known = dict.fromkeys(C.value_names(), NAN)
        known.update(values)
        self._values = known

    def __getitem__(self, name):
        return self._values[name]

    def __iter__(self):
        return iter(self._values)

    def __len__(self):
        return len(self._values)

    def __getattr__(self, name):
        if name.startswith('_'):
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f'an Image has no cue value {name!r}') from None

    def __repr__(self):
        inner = ', '.join(f'{k}={v!r}' for k, v in self._values.items())
        return f'Image(stamp={self.stamp!r}, {inner})'

    @property
    def half_bearing(self):
        """Return the bearing (rad) of an image half's centre off the axis (lens.py)."""
        return half_bearing(self.fov_horizontal_deg)

    @property
    def reported(self):
        """Return the cues an event reports, by name (REPORTED)."""
        return {k: self._values[k] for k in REPORTED}


@dataclass
class Event:
    """A started turn: when, the stamp of the image that fired, which cue(s), the values."""

    t: float
    cues: list
    values: dict
    stamp: float = NAN             # capture stamp of the image that triggered the turn
    direction: str = ''            # 'left' or 'right'
    side_from: str = ''            # what chose the side (the adaptive policy)

    def as_dict(self):
        """Return a JSON-friendly dict (NaN -> None)."""
        vals = {k: (None if v is None or not math.isfinite(v) else round(v, 4))
                for k, v in self.values.items()}
        stamp = round(self.stamp, 6) if math.isfinite(self.stamp) else None
        extra = {'direction': self.direction} if self.direction else {}
        if self.side_from:
            extra['side_from'] = self.side_from
        return {'t': round(self.t, 4), 'stamp': stamp, 'cues': list(self.cues), **extra,
                **vals}


@dataclass
class Decision:
    """What the controller says at one instant; command None = stale, send nothing."""

    command: Optional[float]
    state: str
    event: Optional[Event] = None
    detections: list = field(default_factory=list)
    blocked_by_gate: bool = False
    stale: list = field(default_factory=list)
    note: str = ''                     # e.g. why a turn ended early (a jump back in time)
    stamp: Optional[float] = None      # capture stamp of the newest image decided


def direction_of(command):
    """
    Return 'left' for a positive command (REP 103), 'right' for a negative one.

    Parameters
    ----------
    command : float
        A rudder command in [-1, 1].

    Returns
    -------
    str
        'left', 'right', or '' for 0.

    """
    return 'left' if command > 0 else 'right' if command < 0 else ''
