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
Print the README's topic and parameter tables of every node (from the code).

    python -m delfly_avoid.tools.doc_tables

test/test_readme.py checks that README.md holds exactly these tables.
"""

import json
import sys

from .. import params as P
from .. import topics as T

F32 = 'std_msgs/Float32'
V3S = 'geometry_msgs/Vector3Stamped'
TOPICS = {
    'camera_source': [
        ('pub', T.CAMERA, 'sensor_msgs/Image', 'mono8 or bgr8, sensor-data QoS; stamped when '
         "grabbed (a camera) or at the start plus the frame's time in the video (a file or "
         'folder), on the node clock'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: source state (open, playing, retrying, lost, ended, error), rate, frames '
         'published and dropped, reconnects'),
    ],
    'texton_entropy': [
        ('sub', T.CAMERA, 'sensor_msgs/Image', 'camera frames, sensor-data QoS; '
         'mono8, mono16, rgb8, bgr8, rgba8, bgra8, yuv422 (UYVY), yuv422_yuy2 (YUYV)'),
        ('pub', T.APPEARANCE, V3S, "one per processed frame, header = the frame's (stamp, "
         'frame_id): vector.x = TMG, the texton-histogram entropy (bit); vector.y = samples '
         '(0 = all positions); vector.z = log2(textons), the largest possible entropy'),
        ('pub', T.APPEARANCE_SIDES, V3S, 'one per processed frame, just before its '
         'appearance/cues, same header: vector.x, vector.y = TMG of the left and right image '
         'half (bit, side_samples each); vector.z = side_samples'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: rate, processing time, dropped frames'),
    ],
    'optic_flow': [
        ('sub', T.CAMERA, 'sensor_msgs/Image', 'as texton_entropy; every frame'),
        ('pub', T.FLOW, V3S, "one per frame, header = the frame's (stamp, frame_id): "
         'vector.x = tau_OF, median time-to-impact (s; negative = receding); vector.y = '
         'sigma_OF, standard deviation of tau_hat (s); vector.z = yaw rate (rad/s, REP 103: '
         '+ = left); NaN = no estimate'),
        ('pub', T.FLOW_SIDES, V3S, 'one per frame, just before its optic_flow/cues, same '
         'header: vector.x, vector.y = time-to-impact of the left and right image half (s; '
         'negative = receding, NaN = too few vectors); vector.z = FoE column, -1 (left edge) '
         '.. +1 (right edge)'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray',
         '1 Hz: rate, processing time, tracked vectors'),
    ],
    'rudder_controller': [
        ('sub', T.FLOW, V3S, 'the optic-flow cues of one image: one decision per image'),
        ('sub', T.FLOW_SIDES, V3S, 'the image halves of the same image (adaptive '
         'controller, turn_direction away: its decision waits for them)'),
        ('sub', T.APPEARANCE_SIDES, V3S, 'the appearance halves of the entropy used '
         '(adaptive controller: waited for as the halves above)'),
        ('sub', T.APPEARANCE, V3S, 'the appearance cue: the newest one stamped at most '
         'input_timeout before the image decided'),
        ('pub', T.RUDDER, V3S, 'vector.x = rudder command in [-1, 1], at once for every '
         'image decided and on every change, at least at rate_hz; header.stamp = the capture '
         'stamp of the image whose decision it carries; nothing while the inputs are stale'),
        ('pub', T.EVENT, 'std_msgs/String', 'JSON, once per started turn: t (node '
         'clock, never before the image), stamp (of the image that started it), cues that '
         'fired, direction (left or right), tau, tau_sigma, yaw_rate, entropy (adaptive: '
         'also tau_left, tau_right, side_from); transient-local history of 100'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz: state, turns, '
         'gate blocks, staleness'),
    ],
    'mavlink_bridge': [
        ('sub', T.RUDDER, V3S, 'vector.x forwarded at once, repeated at send_rate_hz while '
         'fresh; its stamp gives the image-to-packet latency in the diagnostics'),
        ('MAVLink out', 'HEARTBEAT, RC_CHANNELS_OVERRIDE or MANUAL_CONTROL', 'MAVLink 2',
         'to connection; release on timeout and on shutdown'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz: link state, '
         'vehicle heartbeat, packets sent, errors'),
    ],
    'delfly_sim': [
        ('pub', T.CAMERA, 'sensor_msgs/Image', '160 x 120 at camera_rate_hz (lockstep: one '
         'frame per answer, resent until answered)'),
        ('pub', T.SIM_POSE, 'geometry_msgs/PoseStamped', 'ground-truth pose (frame map); '
         'this and the other sim/ topics keep a transient-local history, so a recorder that '
         'matches late still gets the whole flight'),
        ('pub', T.SIM_TIME_TO_IMPACT, F32, 'true time-to-impact along the heading (s)'),
        ('pub', T.SIM_DISTANCE_AHEAD, F32, 'true distance to the wall ahead (m)'),
        ('pub', T.SIM_COLLISION, 'std_msgs/String', 'JSON per collision: t (sim time), x, y, '
         'count, stamp (of the relaunch frame)'),
        ('pub', T.SIM_RUDDER, F32, 'rudder in effect (ground station or pilot)'),
        ('pub', T.CLOCK, 'rosgraph_msgs/Clock', 'lockstep only: sim time, before each frame '
         '(the first frame at 1.0 s)'),
        ('sub', T.RUDDER, V3S, 'lockstep only (lockstep_answer rudder): the answer to the '
         'frame in flight, matched by stamp'),
        ('sub', T.FLOW, V3S, 'lockstep only (lockstep_answer optic_flow): the answer of a '
         'flight without controller'),
        ('MAVLink in', 'RC_CHANNELS_OVERRIDE, MANUAL_CONTROL', 'MAVLink 2',
         'vehicle end on mavlink_connection; sends HEARTBEAT as system 1'),
        ('pub', T.DIAGNOSTICS, 'diagnostic_msgs/DiagnosticArray', '1 Hz'),
    ],
}


def _value(v):
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return '[' + ', '.join(_value(x) for x in v) + ']'
    return repr(v)


def _num(x):
    return str(int(x)) if float(x).is_integer() else f'{x:g}'


def _cell(text):
    return str(text).replace('|', '\\|')


def tables(node):
    """Return the Markdown topic and parameter tables of one node."""
    lines = ['| direction | topic | type | meaning |', '|---|---|---|---|']
    for d, topic, kind, text in TOPICS[node]:
        lines.append(f'| {d} | `{topic}` | {kind} | {_cell(text)} |')
    lines += ['', '| parameter | default | range | meaning |', '|---|---|---|---|']
    for s in P.NODES[node]:
        if s.choices:
            rng = ', '.join(map(str, s.choices))
        elif s.lo is not None or s.hi is not None:
            rng = f'{_num(s.lo)} .. {_num(s.hi)}' + (f' {s.unit}' if s.unit else '')
        else:
            rng = s.unit
        lines.append(f'| `{s.name}` | `{_value(s.default)}` | {_cell(rng)} | '
                     f'{_cell(s.description)} |')
    return '\n'.join(lines)


def main(argv=None):
    """Print every node's tables."""
    for node in P.NODES:
        print(f'### `{node}`\n')
        print(tables(node))
        print()
    return 0


if __name__ == '__main__':
    sys.exit(main())
