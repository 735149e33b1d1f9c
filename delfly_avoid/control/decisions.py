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

from dataclasses import dataclass, field
import math
from typing import Optional

CUES = ('tau', 'tau_sigma', 'yaw_rate', 'entropy')
NAN = math.nan


@dataclass(frozen=True)
class Image:
    """
    The cues of one image, to be decided once.

    tau, tau_sigma (s) and yaw_rate (rad/s, REP 103) are the image's optic flow, entropy
    (bit) the newest TMG stamped at most input_timeout before it; tau_left and tau_right
    (s) are the optic-flow time-to-impact of the image's left and right halves, and
    entropy_left and entropy_right (bit) the TMG of the halves of the entropy's image.
    NaN = no estimate.
    """

    stamp: float
    tau: float = NAN
    tau_sigma: float = NAN
    yaw_rate: float = NAN
    entropy: float = NAN
    tau_left: float = NAN
    tau_right: float = NAN
    entropy_left: float = NAN
    entropy_right: float = NAN

    @property
    def values(self):
        """Return the cues an event reports, by name (CUES)."""
        return {k: getattr(self, k) for k in CUES}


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
    """Return 'left' for a positive command (REP 103), 'right' for a negative one."""
    return 'left' if command > 0 else 'right' if command < 0 else ''
