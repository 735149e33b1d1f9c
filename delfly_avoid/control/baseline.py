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
Appearance relative to the room: the flight's own recent TMG, as a baseline.

The paper's cue is the *variation* of appearance as the MAV approaches a wall; an
absolute threshold sets a detection distance that depends on the walls (plain paint
fires metres out, bookshelves never). :class:`EntropyBaseline` keeps the TMG of the
images of the last ``window_s`` (capture stamps) and gives a high quantile of it: what
this room looks like in the open. A detection relative to it (``adaptive.entropy_drop``
below the baseline) fires at a distance that depends on the fall, not on the walls.
No rclpy.
"""

from collections import deque
import math

import numpy as np

MIN_SAMPLES = 10           # fewer TMG samples in the window: no baseline (NaN)


class EntropyBaseline:
    """
    A running quantile of the TMG over the last ``window_s`` s of images.

    Parameters
    ----------
    window_s : float
        How far back the samples reach (s, capture stamps).
    quantile : float
        The quantile (0-1) that is the baseline: high, the room's open view.

    """

    def __init__(self, window_s=10.0, quantile=0.9):
        self.window_s, self.quantile = float(window_s), float(quantile)
        self.samples = deque()       # (stamp, entropy)

    def reset(self):
        """Forget the samples (stale inputs, time running backwards)."""
        self.samples.clear()

    def add(self, stamp, entropy):
        """
        Keep one image's TMG (NaN and images older than the newest are left out).

        Parameters
        ----------
        stamp : float
            The image's capture stamp (s).
        entropy : float
            Its TMG entropy (bit).

        """
        if not math.isfinite(entropy) or (self.samples and stamp <= self.samples[-1][0]):
            return
        self.samples.append((stamp, float(entropy)))
        while self.samples and self.samples[0][0] < stamp - self.window_s:
            self.samples.popleft()

    def value(self):
        """Return the baseline (bit), NaN with fewer than MIN_SAMPLES samples."""
        if len(self.samples) < MIN_SAMPLES:
            return math.nan
        return float(np.quantile([h for _, h in self.samples], self.quantile))
