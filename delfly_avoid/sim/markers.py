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
The simulated room as solid shapes for a viewer (RViz, Foxglove): walls and boxes.

:func:`room_shapes` turns a :class:`~delfly_avoid.sim.world.Room` into boxes (centre,
yaw, size, colour) in the room's frame, metres: each wall of the room file a thin box
from its ``from`` to its ``to`` point, each box of the room file a box from the floor to
the ceiling (boxes are floor-to-ceiling obstacles). delfly_sim publishes them as a
``visualization_msgs/MarkerArray`` (``sim/room``); no ROS here.
"""

from dataclasses import dataclass
import math

WALL_THICKNESS = 0.04        # m, drawn; the simulator's walls have none
WALL_COLOUR = (0.80, 0.80, 0.75, 0.6)       # RGBA: walls see-through, so the MAV shows
BOX_COLOUR = (0.55, 0.40, 0.25, 0.9)
COLLISION_COLOUR = (1.0, 0.1, 0.1, 1.0)
COLLISION_SIZE = 0.25        # m: a collision's sphere


@dataclass(frozen=True)
class Shape:
    """A solid box: ``ns`` and ``number`` name it (walls, boxes), the rest places it."""

    ns: str
    number: int       # the marker id within its namespace
    x: float          # m, centre
    y: float
    z: float
    yaw: float        # rad, about z
    size: tuple       # m: along its yaw, across, up
    colour: tuple     # RGBA in [0, 1]


def wall_shape(k, start, end, height):
    """Return wall ``k`` from ``start`` to ``end`` (x, y, m) as a thin box of ``height``."""
    (x1, y1), (x2, y2) = start, end
    return Shape('walls', k, (x1 + x2) / 2, (y1 + y2) / 2, height / 2,
                 math.atan2(y2 - y1, x2 - x1),
                 (math.hypot(x2 - x1, y2 - y1), WALL_THICKNESS, height), WALL_COLOUR)


def room_shapes(room):
    """Return the room's walls and boxes as :class:`Shape` s, in the room file's order."""
    doc, h = room.doc, room.height
    shapes = [wall_shape(k, w['from'], w['to'], h) for k, w in enumerate(doc.get('walls', []))]
    for k, b in enumerate(doc.get('boxes', [])):
        (cx, cy), (sx, sy) = b['center'], b['size']
        shapes.append(Shape('boxes', k, float(cx), float(cy), h / 2,
                            math.radians(b.get('yaw_deg', 0.0)), (float(sx), float(sy), h),
                            BOX_COLOUR))
    return shapes
