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
What the image halves say, and the side they give a turn where no side rule chooses.

The nearer optic-flow half (:func:`nearer_half`), the plainer appearance half
(:func:`plain_half`) and the fall-back side (:func:`fall_back`). No rclpy.
"""

import math

from .memory import nearness


def nearer_half(image):
    """
    Return the smaller non-negative time-to-impact of the two halves (s), else NaN.

    Parameters
    ----------
    image : Image
        One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

    Returns
    -------
    float
        The time-to-impact (s).

    """
    taus = [t for t in (image.tau_left, image.tau_right) if t >= 0]
    return min(taus) if taus else math.nan


def plain_half(image, margin):
    """
    Return the TMG entropy (bits) of a half plainer than the other by more than margin.

    One side plain and the other not is a surface close up on that side; both plain is a
    plain wall that fills the view, which the paper's rule judges. NaN when neither.

    Parameters
    ----------
    image : Image
        One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).
    margin : float
        The least TMG difference of the halves (bit).

    Returns
    -------
    float
        The plainer half's TMG entropy (bit), or NaN.

    """
    h_left, h_right = image.entropy_left, image.entropy_right
    if not (math.isfinite(h_left) and math.isfinite(h_right)):
        return math.nan
    return min(h_left, h_right) if abs(h_left - h_right) > margin else math.nan


def fall_back(cfg, image, fired, last_sign):
    """
    Return the side (sign, why) where the side rule chose none: halves, appearance, tie.

    The nearer optic-flow half ('halves': nearness differs by more than
    ``cfg.side_margin`` 1/s with the nearer below ``cfg.side_tau_max`` s), the plainer
    appearance half ('appearance halves': the ``half_appearance`` detection fired, or the
    halves' TMG differs by more than ``cfg.side_entropy_margin`` bit), else the last side
    ('tie'; right at first).

    Parameters
    ----------
    cfg : AdaptiveConfig
        The policy's config.
    image : Image
        One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).
    fired : sequence of str
        The cues that fired.
    last_sign : int
        The last turn's side: -1 right, +1 left, 0 none yet.

    Returns
    -------
    tuple
        (sign, why).

    """
    left, right = nearness(image.tau_left), nearness(image.tau_right)
    if math.isfinite(left) and math.isfinite(right) and \
            abs(left - right) > cfg.side_margin and nearer_half(image) < cfg.side_tau_max:
        return (-1 if left > right else 1), 'halves'
    # the appearance halves: a plain surface close up on one side, whatever the flow
    h_left, h_right = image.entropy_left, image.entropy_right
    if math.isfinite(h_left) and math.isfinite(h_right) and (
            'half_appearance' in fired or abs(h_left - h_right) > cfg.side_entropy_margin):
        if h_left != h_right:
            return (-1 if h_left < h_right else 1), 'appearance halves'
    return (last_sign or -1), 'tie'
