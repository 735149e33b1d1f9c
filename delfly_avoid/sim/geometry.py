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
Plane geometry of rooms: the walls of a box, and the distance of points to walls.

Plain functions on arrays, shared by the room (:class:`.world.Room`) and the room
generator (:mod:`.generator`), which must agree on where a box's walls are and on how
far a point is from the nearest of them.
"""

import math

import numpy as np


def box_corners(center, size, yaw_deg=0.0):
    """
    Return the four corners of a box's footprint, counter-clockwise.

    Parameters
    ----------
    center : (float, float)
        The footprint's centre (m, room frame).
    size : (float, float)
        Its sides along the box's own x and y (m).
    yaw_deg : float
        The box's heading (deg, counter-clockwise from +x).

    Returns
    -------
    list of (float, float)

    """
    cx, cy = center
    sx, sy = size
    a = math.radians(yaw_deg)
    c, s = math.cos(a), math.sin(a)
    return [(cx + c * dx - s * dy, cy + s * dx + c * dy)
            for dx, dy in ((-sx / 2, -sy / 2), (sx / 2, -sy / 2),
                           (sx / 2, sy / 2), (-sx / 2, sy / 2))]


def box_walls(center, size, yaw_deg=0.0):
    """Return a box's four walls as rows (x1, y1, x2, y2), m."""
    corners = box_corners(center, size, yaw_deg)
    return [[*corners[i], *corners[(i + 1) % 4]] for i in range(4)]


def distance_to_segments(segments, x, y):
    """
    Return the distance of points to the nearest of the segments.

    Parameters
    ----------
    segments : ndarray, shape (N, 4)
        Rows (x1, y1, x2, y2), m; N >= 1.
    x, y : float or ndarray
        The points (m); arrays of one shape give an array of that shape.

    Returns
    -------
    ndarray
        The distances (m), shape of the points (0-d for one point).

    """
    segments = np.asarray(segments, np.float64).reshape(-1, 4)
    a = segments[:, :2]
    e = segments[:, 2:] - a
    px = np.asarray(x, np.float64)[..., None] - a[:, 0]
    py = np.asarray(y, np.float64)[..., None] - a[:, 1]
    s = np.clip((px * e[:, 0] + py * e[:, 1]) / np.maximum(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1],
                                                           1e-12), 0, 1)
    return np.hypot(px - s * e[:, 0], py - s * e[:, 1]).min(-1)
