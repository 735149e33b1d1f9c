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
The simulated flight as markers: the room, the collisions and the path flown.

``visualization_msgs/MarkerArray`` and ``nav_msgs/Path`` in the fixed frame
(topics.FIXED_FRAME), from :mod:`delfly_avoid.sim.markers`' shapes.
"""

import math

from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from .. import topics as T
from ..sim.markers import COLLISION_COLOUR, COLLISION_SIZE, room_shapes


def _header(stamp):
    return Header(stamp=stamp, frame_id=T.FIXED_FRAME)


def _cube(shape, stamp):
    pose = Pose(position=Point(x=shape.x, y=shape.y, z=shape.z),
                orientation=Quaternion(z=math.sin(shape.yaw / 2), w=math.cos(shape.yaw / 2)))
    return Marker(header=_header(stamp), ns=shape.ns, id=shape.number, type=Marker.CUBE,
                  action=Marker.ADD, pose=pose, frame_locked=True,
                  scale=Vector3(x=shape.size[0], y=shape.size[1], z=shape.size[2]),
                  color=ColorRGBA(r=shape.colour[0], g=shape.colour[1], b=shape.colour[2],
                                  a=shape.colour[3]))


def room_markers(room, stamp):
    """Return the room's walls and boxes as a MarkerArray (namespaces walls, boxes)."""
    clear = Marker(header=_header(stamp), action=Marker.DELETEALL)
    return MarkerArray(markers=[clear] + [_cube(s, stamp) for s in room_shapes(room)])


def collision_markers(points, height, stamp):
    """Return every collision so far, (x, y) m at ``height``, as red spheres (ns collisions)."""
    r, g, b, a = COLLISION_COLOUR
    markers = [Marker(header=_header(stamp), ns='collisions', id=k, type=Marker.SPHERE,
                      action=Marker.ADD,
                      pose=Pose(position=Point(x=float(x), y=float(y), z=float(height)),
                                orientation=Quaternion(w=1.0)),
                      scale=Vector3(x=COLLISION_SIZE, y=COLLISION_SIZE, z=COLLISION_SIZE),
                      color=ColorRGBA(r=r, g=g, b=b, a=a))
               for k, (x, y) in enumerate(points)]
    return MarkerArray(markers=markers)


def path_message(poses, stamp):
    """Return a nav_msgs/Path of PoseStamped messages (the poses flown, oldest first)."""
    return Path(header=_header(stamp), poses=list(poses))
