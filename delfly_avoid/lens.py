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
The DelFly's camera geometry, once: its field of view, where image halves and columns look.

The renderer (``sim/camera.py``), the optic flow (``FlowConfig.fov_horizontal_deg``) and
the controller (``ControlConfig.fov_horizontal_deg``: the heading memory keeps each half
at :func:`half_bearing` of the lens it is given) take it from here. No rclpy.
"""

import math

import numpy as np

FOV_HORIZONTAL_DEG = 61.3     # the MO-S588 camera of the DelFly II (paper sec. 4)
FOV_VERTICAL_DEG = 46.0


def half_bearing(fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """Return the bearing (rad) of an image half's centre off the optical axis: fov / 4."""
    return math.radians(fov_horizontal_deg) / 4


def column_bearings(n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the bearings (rad) of the centres of ``n`` equal-angle image columns, right to left.

    The field of view cut into ``n`` sectors of fov / n; in increasing order (REP 103: + =
    left), as a sensor_msgs/LaserScan lists its ranges from angle_min. For ``n`` = 2 the
    centres are :func:`half_bearing`'s.
    """
    fov = math.radians(fov_horizontal_deg)
    return -fov / 2 + (np.arange(n) + 0.5) * fov / n


def column_of(x, width, n, fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return the equal-angle column (0 = left .. n - 1) of image columns ``x`` (px), a pinhole.

    A pixel at normalised position u (-1 = left edge, +1 = right edge) looks along
    atan(u tan(fov / 2)) to the right of the axis.
    """
    half = math.radians(fov_horizontal_deg) / 2
    u = (np.asarray(x, float) - width / 2) / (width / 2)
    right = np.arctan(u * math.tan(half))
    return np.clip(((right + half) * n / (2 * half)).astype(int), 0, n - 1)
