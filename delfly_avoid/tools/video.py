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
A video of a recorded flight: the overlay beside a top view of the room, the path and the turns.

``flight_analysis BAG --video out.mp4`` (and ``make demo``, as ``demo_output/flight.mp4``)
writes it with OpenCV's ``VideoWriter`` (mp4v), at the flight's own pace: ``fps`` frames
a second of flight, from the launch to the last pose, each showing the newest overlay
image (``optic_flow/overlay``; the camera image where the bag has no overlay) and the
room seen from above with the path flown so far, the turns (blue: left, orange: right),
the collisions (red) and the MAV.
"""

import math

import cv2
import numpy as np

from .. import topics as T
from ..sim.metrics import JUMP_M     # a longer step is a relaunch: no line drawn
from ..vision.images import to_bgr

LEFT_TURN = (255, 120, 0)        # BGR
RIGHT_TURN = (0, 140, 255)
COLLISION = (0, 0, 255)
PATH = (0, 200, 0)
WALL = (230, 230, 230)
MAV = (0, 255, 255)
BACKGROUND = (30, 30, 30)


class TopView:
    """The room from above, ``size`` px square: walls and boxes, then the flight on it."""

    def __init__(self, room, size):
        seg = room.segments
        xs, ys = seg[:, [0, 2]].ravel(), seg[:, [1, 3]].ravel()
        self.lo = np.array([xs.min(), ys.min()])
        span = max(xs.max() - xs.min(), ys.max() - ys.min(), 1e-6)
        self.margin = 8
        self.scale = (size - 2 * self.margin) / span          # px per m
        self.size = size
        self.base = np.full((size, size, 3), BACKGROUND, np.uint8)
        ends = self.px(seg.reshape(-1, 2)).reshape(-1, 2, 2)
        cv2.polylines(self.base, list(ends), False, WALL, 1, cv2.LINE_AA)

    def px(self, xy):
        """Return room points (m, x right, y up) as image pixels (int32, y down)."""
        xy = np.asarray(xy, np.float64).reshape(-1, 2)
        u = self.margin + (xy[:, 0] - self.lo[0]) * self.scale
        v = self.size - 1 - self.margin - (xy[:, 1] - self.lo[1]) * self.scale
        return np.stack([u, v], axis=1).round().astype(np.int32)

    def draw(self, pose, k, turns, collisions, t, text):
        """Return the view with poses[:k + 1], the turns and collisions up to time t."""
        img = self.base.copy()
        flown = pose[:k + 1, 1:3]
        if len(flown) > 1:
            cut = np.flatnonzero(np.hypot(*np.diff(flown, axis=0).T) > JUMP_M) + 1
            pts = self.px(flown)
            cv2.polylines(img, [p for p in np.split(pts, cut) if len(p) > 1], False, PATH, 1,
                          cv2.LINE_AA)
        for tr in turns:
            if tr['t'] <= t and 'x' in tr:
                colour = LEFT_TURN if tr.get('direction') == 'left' else RIGHT_TURN
                cv2.circle(img, tuple(int(v) for v in self.px((tr['x'], tr['y']))[0]), 3,
                           colour, cv2.FILLED)
        for c in collisions:
            if c['t'] <= t:
                u, v = self.px((c['x'], c['y']))[0]
                cv2.drawMarker(img, (int(u), int(v)), COLLISION, cv2.MARKER_TILTED_CROSS, 9, 2)
        if len(pose):
            _s, x, y, yaw = pose[k]
            tip = self.px((x + 0.3 * math.cos(yaw), y + 0.3 * math.sin(yaw)))[0]
            at = self.px((x, y))[0]
            cv2.arrowedLine(img, (int(at[0]), int(at[1])), (int(tip[0]), int(tip[1])), MAV, 2,
                            tipLength=0.5)
        cv2.putText(img, text, (6, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1,
                    cv2.LINE_AA)
        return img


def _frames(bag_path):
    """Yield (stamp s, raw) of the overlay images, else of the camera's, in the bag's order."""
    from rosbags.rosbag2 import Reader
    with Reader(bag_path) as reader:
        for topic in ('/' + T.OVERLAY, '/' + T.CAMERA):
            conns = [c for c in reader.connections if c.topic == topic]
            if conns and sum(c.msgcount for c in conns):
                for _conn, _t, raw in reader.messages(connections=conns):
                    yield raw
                return


def write_video(bag_path, room, out_path, pose, turns, collisions, t0, fps=10.0,
                progress=True):
    """
    Write the flight's video; return (frames, fps, (width, height)).

    ``pose`` is the flight's (stamp, x, y, yaw) rows; the video runs from ``t0`` (the
    launch) to the last pose at ``fps``: round((end - t0) * fps) frames.
    """
    from rosbags.typesys import get_typestore, Stores
    from tqdm import tqdm
    ts = get_typestore(Stores.ROS2_JAZZY)

    def decoded():
        for raw in _frames(bag_path):
            msg = ts.deserialize_cdr(raw, 'sensor_msgs/msg/Image')
            yield msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, msg
    pose = np.asarray(pose, np.float64).reshape(-1, 4)
    end = float(pose[-1, 0]) if len(pose) else t0
    n = max(int(round((end - t0) * fps)), 1)
    source = decoded()
    pending = next(source, None)
    first = to_bgr(pending[1]) if pending is not None else np.zeros((240, 320, 3), np.uint8)
    h = first.shape[0] + first.shape[0] % 2
    width = first.shape[1] + h + (first.shape[1] + h) % 2
    size = (width, h)
    view = TopView(room, h)
    panel = np.zeros_like(first)
    writer = cv2.VideoWriter(str(out_path), cv2.VideoWriter_fourcc(*'mp4v'), fps, size)
    if not writer.isOpened():
        raise OSError(f'OpenCV cannot write {out_path}')
    try:
        for j in tqdm(range(n), desc='video', unit='frame', disable=None if progress else True):
            t = t0 + j / fps
            while pending is not None and pending[0] <= t + 1e-9:   # the newest image by t
                panel = to_bgr(pending[1])
                pending = next(source, None)
            k = int(np.clip(np.searchsorted(pose[:, 0], t, side='right') - 1, 0,
                            max(len(pose) - 1, 0)))
            frame = np.zeros((h, width, 3), np.uint8)
            shown = panel[:h, :width - h]
            frame[:shown.shape[0], :shown.shape[1]] = shown
            frame[:, width - h:] = view.draw(pose, k, turns, collisions, t,
                                             f't = {t - t0:5.1f} s')
            writer.write(frame)
    finally:
        writer.release()
    return n, fps, size
