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

"""Message plumbing: QoS, stamps, cue messages and the camera input of the image nodes."""

import functools

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3, Vector3Stamped
import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import CompressedImage, Image
from std_msgs.msg import Header

from .diagnostics import throttled_error
from .. import cues as C
from .. import topics as T
from ..vision.images import ImageError, to_gray


def sensor_qos(depth=1):
    """Best-effort keep-last QoS for camera frames: depth 1 keeps only the newest."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


def history_qos(topic):
    """Reliable transient-local QoS of a topic in topics.HISTORY (its depth)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=T.HISTORY[topic],
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def stamp_seconds(stamp):
    """Return a builtin_interfaces/Time as float seconds (0.0 when unset)."""
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(t):
    """Return float seconds as a builtin_interfaces/Time."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def image_header(msg, t):
    """
    Return the std_msgs/Header for the cues of image ``msg`` taken at ``t`` (s).

    Its stamp is the image's own when set (exact), else ``t`` (the node clock at arrival,
    as ImageInput uses), so every cue carries the time of the image it comes from.
    """
    stamp = msg.header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0:
        stamp = time_msg(t)
    return Header(stamp=stamp, frame_id=msg.header.frame_id)


def cue_message(header, x, y, z):
    """Return a geometry_msgs/Vector3Stamped of three floats (rudder/command)."""
    return Vector3Stamped(header=header, vector=Vector3(x=float(x), y=float(y), z=float(z)))


def _float_or_list(value):
    """Return a float, or a column cue's values as a list of floats."""
    return float(value) if np.ndim(value) == 0 else [float(v) for v in np.ravel(value)]


def encode_cue(cue, header, fields):
    """
    Return a cue's message (the cue table's type) with its fields' values set.

    Parameters
    ----------
    cue : delfly_avoid.cues.Cue
        The row: its message type and its fields' paths (``'vector.x'``, ``'ranges'``).
    header : std_msgs.msg.Header
        The frame's header.
    fields : sequence
        The value of every field, in the row's order (``Cue.compute``'s answer).

    """
    msg = T.message_class(cue.message)(header=header)
    for field, value in zip(cue.fields, fields):
        *parents, leaf = field.path.split('.')
        holder = functools.reduce(getattr, parents, msg)
        setattr(holder, leaf, _float_or_list(value))
    return msg


def decode_cue(cue, msg):
    """Return a cue message's cue values (``Cue.values``; a sequence field as an array)."""
    out = []
    for field in cue.fields:
        if field.value:
            value = functools.reduce(getattr, field.path.split('.'), msg)
            out.append(float(value) if np.ndim(value) == 0 else np.asarray(value, float))
    return tuple(out)


def cue_publishers(node, source):
    """Return (cue, publisher) of every cue of the table from ``source``, in sending order."""
    return [(cue, node.create_publisher(T.message_class(cue.message), cue.topic, 10))
            for cue in C.publish_order(source)]


def cue_answers(publishers, header, output):
    """
    Return the (publisher, message) pairs of one frame: every cue it gives, in order.

    A cue nobody subscribes to is neither computed nor encoded nor sent (the controller
    subscribes to what its policy reads; a recorder, to everything).
    """
    answers = []
    for cue, publisher in publishers:
        if publisher.get_subscription_count() == 0:
            continue
        fields = cue.compute(output)
        if fields is not None:
            answers.append((publisher, encode_cue(cue, header, fields)))
    return answers


class ImageInput:
    """
    Subscribe camera/image_raw (sensor-data QoS, newest frame only) and hand on gray frames.

    With ``transport`` 'compressed' it reads image_transport's compressed stream,
    camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or PNG), instead; a
    frame that does not decode is a bad frame like any other.

    ``on_frame(gray, t, msg)`` gets a uint8 gray image and the frame time in seconds (the
    header stamp, or the node clock when the stamp is unset). With a RateGate, frames that
    are not due are skipped before they are converted. Bad frames are counted, logged
    (throttled) and dropped; the node keeps running. The same frame sent again (same stamp,
    same pixels: the lock-step simulator resends a frame nobody answered) is not processed
    twice: the answer the node gave it through :meth:`answer` goes out once more.
    """

    def __init__(self, node, stats, on_frame, gate=None, topic=T.CAMERA, transport='raw'):
        self._node, self._stats, self._on_frame, self.gate = node, stats, on_frame, gate
        self._last = None
        self._answer = None            # ((publisher, message), ...) of the newest frame
        kind = CompressedImage if transport == 'compressed' else Image
        self.topic = f'{topic}/compressed' if transport == 'compressed' else topic
        self.sub = node.create_subscription(kind, self.topic, self._callback, sensor_qos())

    def _repeated(self, msg):
        last, self._last = self._last, msg
        return last is not None and last.header.stamp == msg.header.stamp and \
            msg.header.stamp != Time() and last.data == msg.data

    def _callback(self, msg):
        self._stats.count('frames_received')
        if self._repeated(msg):
            self._stats.count('frames_repeated')
            if self._answer and self._answer[-1][1].header.stamp == msg.header.stamp:
                for publisher, answer in self._answer:     # its first may have been lost
                    publisher.publish(answer)
            return
        t = stamp_seconds(msg.header.stamp)
        if t == 0.0:
            t = self._node.get_clock().now().nanoseconds * 1e-9
        if self.gate is not None and not self.gate.due(t):
            self._stats.count('frames_skipped')
            return
        try:
            gray = to_gray(msg)
        except ImageError as e:
            self._stats.count('frames_bad')
            throttled_error(self._node, f'dropping bad image: {e}')
            return
        self._on_frame(gray, t, msg)

    def answer(self, *answers):
        """
        Publish the answer to the frame in hand: (publisher, message) pairs, in order.

        A resent frame gets the same messages again.
        """
        self._answer = answers
        for publisher, msg in answers:
            publisher.publish(msg)
