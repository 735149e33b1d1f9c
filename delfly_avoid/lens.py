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
The DelFly's camera geometry, once: its field of view and where the image halves look.

The renderer (``sim/camera.py``), the optic flow (``FlowConfig.fov_horizontal_deg``) and
the heading memory (``control/memory.py``) take it from here. No rclpy.
"""

import math

FOV_HORIZONTAL_DEG = 61.3     # the MO-S588 camera of the DelFly II (paper sec. 4)
FOV_VERTICAL_DEG = 46.0


def half_bearing(fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """Return the bearing (rad) of an image half's centre off the optical axis: fov / 4."""
    return math.radians(fov_horizontal_deg) / 4
