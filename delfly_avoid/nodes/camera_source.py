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
Node camera_source: a camera, a video file or an image folder as camera/image_raw.

For a ground station without a ROS camera driver: the DelFly's video receiver behind a
USB frame grabber (``source:=/dev/video0``), or a recorded flight or approach
(``source:=flight.avi``, ``source:=frames/``). Built on OpenCV's VideoCapture
(:mod:`delfly_avoid.vision.capture`). Frames are read on a thread of their own, so no read ever
holds up a parameter change or a diagnostics report.

* A device is stamped on the node clock when each frame is grabbed; a missing or
  unplugged device is a throttled error and a retry with exponential backoff, up to
  ``reconnect_max_interval``: the node never dies, and meanwhile the pipeline's staleness
  hands the rudder back to the pilot.
* A file or folder is paced at its own frame rate (a folder: 30 Hz), or at ``rate_hz``,
  on the steady clock, and stamped on the node clock (sim time under ``use_sim_time``)
  at its start plus each frame's time in the video, so the stamps are spaced exactly as
  the video's frames. At its end it stops, or starts again with ``loop``. A file or
  folder that cannot be read ends the node at start with the path in a one-line error
  (exit code 1), and a parameter change to one is refused with the reason.
* A file or folder waits (``wait_for_subscriber``) until camera/image_raw has a
  subscriber, up to ``wait_for_subscriber_timeout``, so a replay started before its
  consumers is received whole.
"""

import sys
import threading
import time

from rclpy.node import Node
from sensor_msgs.msg import Image

from .common import run, StartupError
from .diagnostics import Diagnostics, Stats, throttled_error
from .messages import sensor_qos, time_msg
from .parameters import Parameters
from .. import topics as T
from ..vision.capture import Backoff, DEFAULT_FOLDER_RATE, open_source, source_kind, SourceError
from ..vision.images import fill_image_msg


MATCH_SETTLE_S = 0.5    # s from a subscriber's match to a replay's first frame


class Capture(threading.Thread):
    """Read one source and publish its frames until stopped (or the file ends)."""

    def __init__(self, node, values):
        super().__init__(name='capture', daemon=True)
        self.node, self.v = node, dict(values)
        self.kind = source_kind(values['source'])
        self.state = 'opening'
        self._halt = threading.Event()

    def stop(self, timeout=2.0):
        """Ask the thread to end and wait for it (a blocking device read ends it later)."""
        self._halt.set()
        if self.is_alive():
            self.join(timeout)

    def _now(self):
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _publish(self, frame, stamp):
        msg = Image()
        fill_image_msg(msg, frame, self.v['encoding'], stamp=time_msg(stamp),
                       frame_id=self.v['frame_id'])
        try:
            self.node.pub.publish(msg)
        except Exception:
            # SIGINT shuts the context down before on_shutdown() stops this thread: a
            # frame read meanwhile is not published, and the thread ends quietly
            if self._halt.is_set() or not self.node.context.ok():
                self._halt.set()
                return
            raise
        self.node.stats.processed(0.0)
        self.node.stats.count('frames_published')

    def run(self):
        """Open (retrying a device), then read and publish until stopped."""
        v, stats = self.v, self.node.stats
        backoff = Backoff(0.5, v['reconnect_max_interval'])
        while not self._halt.is_set():
            try:
                src = open_source(v['source'], v['width'], v['height'], v['fps'],
                                  v['rate_hz'] or DEFAULT_FOLDER_RATE)
            except SourceError as e:
                if self.kind != 'device':
                    self.state = f'error: {e}'
                    self.node.get_logger().error(f'camera_source: {e}')
                    return
                delay = backoff.next_delay()
                self.state = f'retrying in {delay:.1f} s: {e}'
                stats.count('open_failures')
                throttled_error(self.node, f'camera_source: {e}; retrying in {delay:.1f} s '
                                '(the rudder stays with the pilot meanwhile)')
                self._halt.wait(delay)
                continue
            backoff.reset()
            try:
                if self.kind == 'device':
                    self._device(src)
                else:
                    self._playback(src)
                    return
            finally:
                src.close()
            if not self._halt.is_set():               # the device stopped giving frames
                stats.count('reconnects')
                self._halt.wait(backoff.next_delay())

    def _device(self, src):
        self.state = f'open: {src.name}'
        self.node.get_logger().info(f'camera_source: reading camera {src.name!r}')
        while not self._halt.is_set():
            if not src.grab():
                self.state = f'lost: {src.name}'
                throttled_error(self.node, f'camera_source: camera {src.name!r} gives no '
                                'frames (unplugged?); reopening it')
                return
            stamp = self._now()                        # the capture stamp: when grabbed
            frame = src.retrieve()
            if frame is None:
                self.node.stats.count('frames_dropped')
                continue
            self._publish(frame, stamp)

    def _wait_for_subscriber(self):
        """Hold a file or folder until camera/image_raw has a subscriber (or time out)."""
        if not self.v['wait_for_subscriber'] or self.node.pub.get_subscription_count():
            return
        timeout = self.v['wait_for_subscriber_timeout']
        self.state = 'waiting for a subscriber'
        log = self.node.get_logger()
        log.info(f'camera_source: waiting for a subscriber on {self.node.pub.topic_name}' +
                 (f' (at most {timeout:g} s)' if timeout else ''))
        end = time.monotonic() + timeout
        while not self.node.pub.get_subscription_count():
            if self._halt.wait(0.02):
                return
            if timeout and time.monotonic() > end:
                log.warning(f'camera_source: no subscriber on {self.node.pub.topic_name} '
                            f'after {timeout:g} s: starting anyway')
                return
        # matched here; the subscriber matches this publisher a moment later, and a
        # best-effort frame sent before that is lost
        self._halt.wait(MATCH_SETTLE_S)

    def _playback(self, src):
        v = self.v
        self._wait_for_subscriber()
        rate = v['rate_hz'] or src.rate or DEFAULT_FOLDER_RATE
        own_times = not v['rate_hz']
        self.state = f'playing: {src.name} at {rate:g} Hz'
        self.node.get_logger().info(f'camera_source: playing {src.kind} {src.name!r} at '
                                    f'{rate:g} Hz' + (', looped' if v['loop'] else ''))
        start_wall, start_stamp = time.monotonic(), self._now()
        offset, k, j, last = 0.0, 0, 0, 0.0     # k frames in all, j in this pass
        while not self._halt.is_set():
            frame, t = src.read()
            if frame is None:
                if v['loop'] and j and src.rewind():
                    offset += last + 1.0 / rate         # the next pass follows this one
                    j = 0
                    continue
                self.state = f'ended: {src.name}'
                self.node.get_logger().info(f'camera_source: end of {src.name!r} after '
                                            f'{k} frames')
                return
            # the frame's time in this pass: the video's own, or its index at rate_hz
            media = t if own_times and t is not None else j / rate
            last, j = media, j + 1
            at = offset + media
            wait = start_wall + at - time.monotonic()
            if wait > 0 and self._halt.wait(wait):
                return
            self._publish(frame, start_stamp + at)
            k += 1


class CameraSourceNode(Node):
    """Publish camera/image_raw from the ``source`` parameter; see the module docstring."""

    def __init__(self):
        super().__init__('camera_source')
        self.stats = Stats()
        self.pub = self.create_publisher(Image, T.CAMERA, sensor_qos(5))
        self._started = False
        self.params = Parameters(self, 'camera_source', self._prepare, self._apply)
        source = self.params['source']
        if source_kind(source) != 'device':
            try:                    # a file or folder that cannot be read ends the node
                rate = self.params['rate_hz'] or DEFAULT_FOLDER_RATE
                open_source(source, folder_rate=rate).close()
            except SourceError as e:
                raise StartupError(f'camera_source: {e}') from None
        self._started = True
        self.capture = Capture(self, self.params.values)
        self.capture.start()
        self.diagnostics = Diagnostics(self, self._status)

    def _prepare(self, v):
        """Refuse, once running, a change to a file or folder that cannot be read."""
        if self._started and source_kind(v['source']) != 'device':
            try:
                open_source(v['source'], folder_rate=v['rate_hz'] or DEFAULT_FOLDER_RATE).close()
            except SourceError as e:
                raise ValueError(str(e)) from None
        return dict(v)

    def _apply(self, values, changed):
        self.capture.stop()
        self.capture = Capture(self, values)
        self.capture.start()

    def on_shutdown(self):
        """Stop reading."""
        self.capture.stop()

    def _status(self):
        rate, _, _ = self.stats.take_window()
        c = self.stats.counts
        state = self.capture.state
        level = Diagnostics.OK
        if state.startswith(('retrying', 'lost', 'ended', 'opening')):
            level = Diagnostics.WARN
        elif state.startswith('error'):
            level = Diagnostics.ERROR
        return level, state, {
            'source': self.params['source'], 'kind': self.capture.kind,
            'rate_hz': float(rate), 'frames_published': c.get('frames_published', 0),
            'frames_dropped': c.get('frames_dropped', 0),
            'open_failures': c.get('open_failures', 0), 'reconnects': c.get('reconnects', 0),
        }


def main(args=None):
    """Run the camera_source node."""
    return run(CameraSourceNode, args)


if __name__ == '__main__':
    sys.exit(main())
