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
them from here; the cue topics' names, types and fields are the cue table's
(:mod:`delfly_avoid.cues`).
"""

from . import cues as C

CAMERA = 'camera/image_raw'
# the cue topics, from the cue table (cues.py: each one's message, fields and meaning)
FLOW = C.FLOW.topic                        # tau_OF, sigma_OF, yaw rate: one per frame
FLOW_HALVES = C.FLOW_HALVES.topic          # the halves' time-to-impact, the FoE
APPEARANCE = C.APPEARANCE.topic            # the TMG: one per processed frame
APPEARANCE_HALVES = C.APPEARANCE_HALVES.topic   # the halves' TMG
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
# what a person sees (docs/nodes.md, "What the pilot sees"); every marker and path is in
# the fixed frame FIXED_FRAME, the frame of sim/pose
OVERLAY = 'optic_flow/overlay'       # sensor_msgs/Image, bgr8: the camera with the cues drawn
SIM_ROOM = 'sim/room'                # visualization_msgs/MarkerArray: walls and boxes, latched
SIM_PATH = 'sim/path'                # nav_msgs/Path: the poses flown, at 10 Hz, sent at 2 Hz
SIM_COLLISION_MARKERS = 'sim/collision_markers'   # MarkerArray: every collision so far
FIXED_FRAME = 'map'

# published with a history (reliable, transient-local): a recorder or a late subscriber
# that matches seconds after the start (a slow discovery) still gets the whole flight
HISTORY = {SIM_POSE: 1000, SIM_TIME_TO_IMPACT: 1000, SIM_DISTANCE_AHEAD: 1000,
           SIM_COLLISION: 100, SIM_RUDDER: 1000, EVENT: 100,
           # latched: each message holds the whole picture, the newest is what counts
           SIM_ROOM: 1, SIM_PATH: 1, SIM_COLLISION_MARKERS: 1}

TYPES = {
    CAMERA: 'sensor_msgs/msg/Image',
    **{c.topic: c.message for c in C.TABLE.values()},
    RUDDER: 'geometry_msgs/msg/Vector3Stamped',
    EVENT: 'std_msgs/msg/String',
    SIM_POSE: 'geometry_msgs/msg/PoseStamped',
    SIM_TIME_TO_IMPACT: 'std_msgs/msg/Float32',
    SIM_DISTANCE_AHEAD: 'std_msgs/msg/Float32',
    SIM_COLLISION: 'std_msgs/msg/String',
    SIM_RUDDER: 'std_msgs/msg/Float32',
    CLOCK: 'rosgraph_msgs/msg/Clock',
    OVERLAY: 'sensor_msgs/msg/Image',
    SIM_ROOM: 'visualization_msgs/msg/MarkerArray',
    SIM_PATH: 'nav_msgs/msg/Path',
    SIM_COLLISION_MARKERS: 'visualization_msgs/msg/MarkerArray',
}

# What each field of the cue topics and of rudder/command holds, with its unit (the cue
# topics' from the cue table). docs/nodes.md's topic tables and every node's --help read it.
FIELDS = {
    **{c.topic: tuple((f.path, f.meaning) for f in c.fields) for c in C.TABLE.values()},
    RUDDER: (('vector.x', 'rudder command in [-1, 1] (+ = left, REP 103)'),
             ('vector.y', 'unused (0)'), ('vector.z', 'unused (0)')),
}


def fields_text(topic):
    """Return the meaning of a cue topic's fields as one line ('' for other topics)."""
    return '; '.join(f'{name} = {meaning}' for name, meaning in FIELDS.get(topic, ()))


# Every node's topics, for docs/nodes.md (tools/doc_tables.py) and each node's --help:
# (direction, topic, type, what it holds); the cue topics' rows come from the cue table.
F32 = 'std_msgs/Float32'
V3S = 'geometry_msgs/Vector3Stamped'
# what the rudder_controller does with a cue, by how the synchroniser matches it
MATCHED = {C.DECIDED: 'one decision per image',
           C.SAMPLED: 'the newest one stamped at most input_timeout before the image decided'}


def _short(typename):
    return typename.replace('/msg/', '/')


def cue_rows(node):
    """Return the cue topics a node publishes, from the cue table, in the table's order."""
    return [('pub', c.topic, _short(c.message), f'{c.doc}: {c.fields_text()}')
            for c in C.TABLE.values() if c.node == node]


def controller_rows():
    """Return the rudder_controller's subscriptions: every cue of the table."""
    return [('sub', c.topic, _short(c.message), f'{c.per} cue {c.name}: ' + MATCHED.get(
        c.sync, f'of the frame of {c.partner}, matched by its stamp; a decision waits '
        'for it when the policy needs it')) for c in C.TABLE.values()]


NODE_TOPICS = {
    'camera_source': [
        ('pub', CAMERA, 'sensor_msgs/Image', 'mono8 or bgr8, sensor-data QoS; stamped when '
         "grabbed (a camera) or at the start plus the frame's time in the video (a file or "
         'folder), on the node clock'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: source state (open, playing, retrying, lost, ended, error), rate, frames '
         'published and dropped, reconnects'),
    ],
    'texton_entropy': [
        ('sub', CAMERA, 'sensor_msgs/Image', 'camera frames, sensor-data QoS; '
         'mono8, mono16, rgb8, bgr8, rgba8, bgra8, yuv422 (UYVY), yuv422_yuy2 (YUYV)'),
        *cue_rows('texton_entropy'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: rate, processing time, dropped frames'),
    ],
    'optic_flow': [
        ('sub', CAMERA, 'sensor_msgs/Image', 'as texton_entropy; every frame'),
        *cue_rows('optic_flow'),
        ('pub', OVERLAY, 'sensor_msgs/Image', 'overlay_rate_hz > 0 only (off by default): '
         "bgr8, the frame's header, reliable: the camera image with the tracked vectors "
         "(yellow), the FoE (magenta cross), the halves' nearness (orange bars), tau_OF, "
         'sigma_OF, the yaw rate, the TMG and its threshold, the state (border: green '
         'straight, red turning, gray no command), the turn and the rudder command'),
        ('sub', APPEARANCE, V3S, 'overlay on only: the newest TMG, drawn'),
        ('sub', RUDDER, V3S, 'overlay on only: the newest command, drawn'),
        ('sub', EVENT, 'std_msgs/String', 'overlay on only: the turn in progress, drawn'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: rate, processing time, tracked vectors'),
    ],
    'rudder_controller': [
        *controller_rows(),
        ('pub', RUDDER, V3S, fields_text(RUDDER) + '; at once for every '
         'image decided and on every change, at least at rate_hz; header.stamp = the capture '
         'stamp of the image whose decision it carries; nothing while the inputs are stale'),
        ('pub', EVENT, 'std_msgs/String', 'JSON, once per started turn: t (node '
         'clock, never before the image), stamp (of the image that started it), cues that '
         'fired, direction (left or right), tau, tau_sigma, yaw_rate, entropy (adaptive: '
         'also tau_left, tau_right, side_from); transient-local history of 100'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz: state, turns, '
         'gate blocks, staleness'),
    ],
    'mavlink_bridge': [
        ('sub', RUDDER, V3S, 'vector.x forwarded at once, repeated at send_rate_hz while '
         'fresh; its stamp gives the image-to-packet latency in the diagnostics'),
        ('MAVLink out', 'HEARTBEAT, RC_CHANNELS_OVERRIDE or MANUAL_CONTROL', 'MAVLink 2',
         'to connection; release on timeout and on shutdown'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz: link state, '
         'vehicle heartbeat, packets sent, errors'),
    ],
    'delfly_sim': [
        ('pub', CAMERA, 'sensor_msgs/Image', '160 x 120 at camera_rate_hz (lockstep: one '
         'frame per answer, resent until answered)'),
        ('pub', SIM_POSE, 'geometry_msgs/PoseStamped', 'ground-truth pose (frame map); '
         'this and the other sim/ topics keep a transient-local history, so a recorder that '
         'matches late still gets the whole flight'),
        ('pub', SIM_TIME_TO_IMPACT, F32, 'true time-to-impact along the heading (s)'),
        ('pub', SIM_DISTANCE_AHEAD, F32, 'true distance to the wall ahead (m)'),
        ('pub', SIM_COLLISION, 'std_msgs/String', 'JSON per collision: t (sim time), x, y, '
         'count, stamp (of the relaunch frame)'),
        ('pub', SIM_RUDDER, F32, 'rudder in effect (ground station or pilot)'),
        ('pub', SIM_ROOM, 'visualization_msgs/MarkerArray', 'the room for a viewer (frame '
         'map, latched: transient local): each wall of the room file a thin CUBE (ns walls), '
         'each box a floor-to-ceiling CUBE (ns boxes)'),
        ('pub', SIM_PATH, 'nav_msgs/Path', 'the poses flown so far (frame map), one every '
         '0.1 s of flight, the newest 5 min; sent every 0.5 s of sim time and at the end of '
         'the flight; latched'),
        ('pub', SIM_COLLISION_MARKERS, 'visualization_msgs/MarkerArray', 'every collision so '
         'far as a red SPHERE (ns collisions, frame map), on each collision; latched'),
        ('pub', CLOCK, 'rosgraph_msgs/Clock', 'lockstep only: sim time, before each frame '
         '(the first frame at 1.0 s)'),
        ('sub', RUDDER, V3S, 'lockstep only (lockstep_answer rudder): the answer to the '
         'frame in flight, matched by stamp'),
        ('sub', FLOW, V3S, 'lockstep only (lockstep_answer optic_flow): the answer of a '
         'flight without controller'),
        ('MAVLink in', 'RC_CHANNELS_OVERRIDE, MANUAL_CONTROL', 'MAVLink 2',
         'vehicle end on mavlink_connection; sends HEARTBEAT as system 1'),
        ('pub', DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz'),
    ],
}


def message_class(typename):
    """Return the Python class of a 'pkg/msg/Name' type (as in TYPES)."""
    import importlib
    pkg, _, name = typename.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)
