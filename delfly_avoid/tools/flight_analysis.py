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
A recorded flight, from its bag to a summary and a figure like the paper's fig. 7.

    ros2 run delfly_avoid flight_analysis BAG [--room office] [--output DIR]
        [--video flight.mp4] [--video-fps 10]

Reads the bag with rosbags (no ROS needed): the ground-truth pose, the cues at their
images' capture stamps, the turns at the stamps of the images that started them, and the
collisions at the stamps of their relaunch frames. ``make demo`` ends with it. With
``--video`` it also writes the flight's video (:mod:`delfly_avoid.tools.video`): the
overlay beside a top view of the room, the path and the turns, at the flight's own pace.
"""

import json
import os
import sys

import numpy as np

from . import cli
from .plot import plot_flight, thresholds_of
from .. import topics as T
from ..sim.metrics import FreeFloor, turning_fraction
from ..sim.world import load_room
from ..vision.images import IMAGE_MSGTYPES


def read_flight(bag_path):
    """Read the recorded topics into series, turns and collisions (with rosbags)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    from ..nodes.messages import stamp_seconds
    ts = get_typestore(Stores.ROS2_JAZZY)
    data = {}
    turns, collisions = [], []
    counts = {}
    with Reader(bag_path) as reader:
        for conn, t_ns, raw in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
            if conn.msgtype in IMAGE_MSGTYPES or conn.topic == T.DIAGNOSTICS:
                continue
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            t = t_ns * 1e-9
            if conn.topic == '/' + T.SIM_POSE:
                p = msg.pose.position
                q = msg.pose.orientation
                s = stamp_seconds(msg.header.stamp)
                data.setdefault('pose', []).append((s, p.x, p.y, 2 * np.arctan2(q.z, q.w)))
            elif conn.topic == '/' + T.EVENT:
                ev = json.loads(msg.data)
                # a turn is placed at the capture stamp of the image that started it
                if ev.get('stamp') is not None:
                    ev['t'] = ev['stamp']
                turns.append(ev)
            elif conn.topic == '/' + T.SIM_COLLISION:
                c = json.loads(msg.data)
                # at the stamp of the relaunch frame: the figure cuts the track there
                collisions.append({**c, 't': c.get('stamp', t)})
            elif conn.topic in ('/' + T.FLOW, '/' + T.APPEARANCE):
                # the cues at their image's capture stamp, not at the recording time
                s = stamp_seconds(msg.header.stamp)
                v = msg.vector
                if conn.topic == '/' + T.FLOW:
                    for key, value in (('tau', v.x), ('tau_sigma', v.y), ('yaw_rate', v.z)):
                        data.setdefault(key, []).append((s, value))
                else:
                    data.setdefault('entropy', []).append((s, v.x))
            elif conn.msgtype == 'std_msgs/msg/Float32':
                data.setdefault(conn.topic.strip('/'), []).append((t, msg.data))
    return data, turns, collisions, counts


def summarise(room, data, turns, collisions, counts, cues='', seed=None, degradation=None,
              start_delay=0.0):
    """Build the summary dict and the plotting series (flight time after start_delay)."""
    pose = np.array(data.get('pose', []), float).reshape(-1, 4)
    series = {'pose': (pose[:, 0], pose[:, 1], pose[:, 2], pose[:, 3])}
    for key, topic in (('tau', 'tau'), ('tau_sigma', 'tau_sigma'), ('entropy', 'entropy'),
                       ('yaw_rate', 'yaw_rate'), ('command', T.SIM_RUDDER)):
        arr = np.array(data.get(topic, []), float).reshape(-1, 2)
        series[key] = (arr[:, 0], arr[:, 1])
    # place each turn at the vehicle's pose at that moment
    for tr in turns:
        k = int(np.clip(np.searchsorted(pose[:, 0], tr['t']), 0, max(len(pose) - 1, 0)))
        if len(pose):
            tr['x'], tr['y'] = float(pose[k, 1]), float(pose[k, 2])
    clearance = [room.clearance(x, y) for x, y in pose[:, 1:3]] if len(pose) else [np.nan]
    by_cue = {}
    for tr in turns:
        key = '+'.join(tr['cues'])
        by_cue[key] = by_cue.get(key, 0) + 1
    # the flight starts when the pilot lets go (start_delay after the first pose)
    flight_time = max(float(pose[-1, 0] - pose[0, 0]) - start_delay, 0.0) \
        if len(pose) > 1 else 0.0
    summary = {
        'room': room.name, 'cues': cues, 'seed': seed,
        'degradation': degradation, 'flight_time_s': round(flight_time, 2),
        'collisions': len(collisions), 'turns': len(turns), 'turns_by_cue': by_cue,
        'closest_approach_m': round(float(np.nanmin(clearance)), 3),
        'turning_fraction': round(turning_fraction(series['command'][1]), 4),
        'coverage': round(FreeFloor(room).coverage(pose[:, 1], pose[:, 2]), 4),
        'messages': counts,
        'events': turns,             # the started turns, as avoidance/event said them
    }
    return summary, series


def print_summary(s, turns, t0):
    """Print the flight summary."""
    print(f'\nflight in the {s["room"]} room, {s.get("controller", "")} controller, cues '
          f'{s["cues"]}, seed {s["seed"]}, degradation {s["degradation"]}')
    print(f'  flight time        {s["flight_time_s"]:.1f} s')
    print(f'  collisions         {s["collisions"]}')
    print(f'  turns              {s["turns"]}  ' +
          ', '.join(f'{k}: {v}' for k, v in s['turns_by_cue'].items()))
    print(f'  closest approach   {s["closest_approach_m"]:.2f} m to a wall '
          f'(collision at < 0.14 m, the half-span)')
    print(f'  turning            {100 * s["turning_fraction"]:.1f} % of the flight; room '
          f'covered {100 * s["coverage"]:.1f} % (0.5 m cells of free floor)')
    for tr in turns:
        print(f'    turn at t = {tr["t"] - t0:5.1f} s {tr.get("direction", ""):<5} by '
              f'{"+".join(tr["cues"]):<22} tau_OF {_value(tr.get("tau"))}, '
              f'sigma_OF {_value(tr.get("tau_sigma"))}, TMG {_value(tr.get("entropy"))}')


def _value(v):
    """Return a cue value as printed: 'no estimate' for None (NaN in the event)."""
    return 'no estimate' if v is None else f'{v:g}'


def analyse(bag, room, out_dir, cues='', seed=None, degradation=None, controls=None,
            start_delay=0.0, video=None, video_fps=10.0):
    """
    Read ``bag``, print the summary, write flight.png into ``out_dir``; return it.

    ``controls`` are the flight's rudder_controller parameters besides the package's
    defaults (the figure draws its thresholds); the flight time is counted from
    ``start_delay`` after the first pose (the pilot holds the DelFly at launch until then).
    ``video``: also write the flight's video there (``summary['video']``).
    """
    data, turns, collisions, counts = read_flight(bag)
    summary, series = summarise(room, data, turns, collisions, counts, cues, seed,
                                degradation, start_delay)
    summary['controller'] = thresholds_of(controls)['controller']
    # times from the launch: the first pose, plus the pilot's hold
    t0 = (float(series['pose'][0][0]) if len(series['pose'][0]) else 0.0) + start_delay
    print_summary(summary, turns, t0)
    summary['figure'] = plot_flight(
        room, series, turns, collisions, os.path.join(out_dir, 'flight.png'),
        title=f'{room.name} room, {summary["controller"]} controller, cues '
              f'{cues or "recorded"}, seed {seed}: {summary["turns"]} turns, '
              f'{summary["collisions"]} collisions', thresholds=controls, t0=t0)
    if video:
        from .video import write_video
        pose = np.column_stack(series['pose'])
        frames, fps, size = write_video(bag, room, video, pose, turns, collisions, t0,
                                        fps=video_fps)
        summary['video'] = {'path': os.path.abspath(video), 'frames': frames, 'fps': fps,
                            'size': list(size)}
        print(f'  video              {video}: {frames} frames at {fps:g} fps, '
              f'{size[0]} x {size[1]}')
    return summary


@cli.entry_point('flight_analysis')
def main(argv=None):
    """Command-line entry point."""
    ap = cli.ArgumentParser('flight_analysis', description=__doc__)
    ap.add_argument('bag', type=cli.existing_path,
                    help='a rosbag2 folder recorded by bag_recorder or the demo')
    ap.add_argument('--room', type=cli.room, default='office',
                    help='built-in room or a room JSON file')
    ap.add_argument('--output', default='.', help='folder for flight.png and summary.json')
    ap.add_argument('--video', metavar='PATH', help='also write the flight as a video '
                    '(mp4): the overlay beside a top view of the room, the path, the turns')
    ap.add_argument('--video-fps', type=cli.positive_float, default=10.0,
                    help='frames per second of flight in the video (default 10)')
    args = ap.parse_args(argv)
    if not os.path.isfile(os.path.join(args.bag, 'metadata.yaml')):
        from ..base.bagfiles import needs_recovery
        hint = (': its recorder was stopped hard; `bag_recorder --recover '
                f'{args.bag}` makes it readable') if needs_recovery(args.bag) else ''
        raise cli.UsageError(f'{args.bag!r} is not a rosbag2 bag (a folder with '
                             f'metadata.yaml, as bag_recorder and the demo write){hint}')
    os.makedirs(args.output, exist_ok=True)
    summary = analyse(args.bag, load_room(args.room), args.output, video=args.video,
                      video_fps=args.video_fps)
    with open(os.path.join(args.output, 'summary.json'), 'w') as f:
        json.dump({k: v for k, v in summary.items() if k != 'figure'}, f, indent=1)
    return 0


if __name__ == '__main__':
    sys.exit(main())
