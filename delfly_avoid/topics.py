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
The topics of the pipeline and the simulator, once: names and message types.

Names are relative, so they follow the node's namespace. Nodes, tools and tests import
them from here.
"""

CAMERA = 'camera/image_raw'
# geometry_msgs/Vector3Stamped, one per camera frame, stamped with that frame's capture
# stamp: x = tau_OF (s, negative = receding), y = sigma_OF (s), z = yaw rate (rad/s,
# REP 103); NaN = no estimate. One message, so the three values of a frame stay together.
FLOW = 'optic_flow/cues'
# geometry_msgs/Vector3Stamped, one per camera frame, sent just before its optic_flow/cues
# and with the same header: x = time-to-impact of the left image half (s), y = of the right
# half (s; negative = receding, NaN = too few vectors there), z = horizontal position of
# the Focus of Expansion, -1 (left edge) .. +1 (right edge), NaN = none. The adaptive
# controller detects a near half with it, and with turn_direction away turns from it.
FLOW_SIDES = 'optic_flow/sides'
# geometry_msgs/Vector3Stamped, one per processed frame (rate_hz), stamped with that
# frame's capture stamp: x = TMG entropy (bit), y = samples (0 = all positions),
# z = log2(textons), the largest entropy the dictionary allows.
APPEARANCE = 'appearance/cues'
# geometry_msgs/Vector3Stamped, one per processed frame, sent just before its
# appearance/cues and with the same header: x = TMG entropy of the left image half, y = of
# the right half (bit), z = samples per half. A surface close up on one side is plain there.
APPEARANCE_SIDES = 'appearance/sides'
# geometry_msgs/Vector3Stamped: x = rudder command in [-1, 1] (y, z unused), stamped with
# the capture stamp of the image whose decision it carries
RUDDER = 'rudder/command'
EVENT = 'avoidance/event'            # std_msgs/String, JSON of a started turn
DIAGNOSTICS = '/diagnostics'
CLOCK = '/clock'                     # rosgraph_msgs/Clock: the lock-step simulator's time
SIM_POSE = 'sim/pose'
SIM_TIME_TO_IMPACT = 'sim/time_to_impact'
SIM_DISTANCE_AHEAD = 'sim/distance_ahead'
SIM_COLLISION = 'sim/collision'
SIM_RUDDER = 'sim/rudder'

# published with a history (reliable, transient-local): a recorder or a late subscriber
# that matches seconds after the start (a slow discovery) still gets the whole flight
HISTORY = {SIM_POSE: 1000, SIM_TIME_TO_IMPACT: 1000, SIM_DISTANCE_AHEAD: 1000,
           SIM_COLLISION: 100, SIM_RUDDER: 1000, EVENT: 100}

TYPES = {
    CAMERA: 'sensor_msgs/msg/Image',
    FLOW: 'geometry_msgs/msg/Vector3Stamped',
    FLOW_SIDES: 'geometry_msgs/msg/Vector3Stamped',
    APPEARANCE: 'geometry_msgs/msg/Vector3Stamped',
    APPEARANCE_SIDES: 'geometry_msgs/msg/Vector3Stamped',
    RUDDER: 'geometry_msgs/msg/Vector3Stamped',
    EVENT: 'std_msgs/msg/String',
    SIM_POSE: 'geometry_msgs/msg/PoseStamped',
    SIM_TIME_TO_IMPACT: 'std_msgs/msg/Float32',
    SIM_DISTANCE_AHEAD: 'std_msgs/msg/Float32',
    SIM_COLLISION: 'std_msgs/msg/String',
    SIM_RUDDER: 'std_msgs/msg/Float32',
    CLOCK: 'rosgraph_msgs/msg/Clock',
}


def message_class(typename):
    """Return the Python class of a 'pkg/msg/Name' type (as in TYPES)."""
    import importlib
    pkg, _, name = typename.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)
