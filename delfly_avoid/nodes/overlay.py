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
The overlay publisher of the optic_flow node: ``~/overlay``, the cues drawn on the image.

Off (``overlay_rate_hz`` 0) it subscribes to nothing and draws nothing: the node's work
per frame is one comparison. On, it subscribes to the newest TMG, rudder command and turn
(appearance/cues, rudder/command, avoidance/event) and draws at most ``overlay_rate_hz``
frames a second (a rate gate on the frames' stamps, as texton_entropy's), after the
frame's cues have gone out, so the cues are never late for it. The image carries the
camera frame's header; reliable QoS, so rqt_image_view, RViz and Foxglove all match it.
"""

import json

from geometry_msgs.msg import Vector3Stamped
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Image
from std_msgs.msg import String

from .diagnostics import throttled_error
from .messages import history_qos
from .. import topics as T
from ..base.timing import RateGate
from ..vision.images import fill_image_msg
from ..vision.overlay import draw, OverlayFrame

NAN = float('nan')


class CueOverlay:
    """Draw a node's frames with their cues and publish them on ``~/overlay``."""

    def __init__(self, node, config):
        self._node = node
        self.config = None
        self._subs = []
        self._gate = None
        self.entropy = NAN
        self.command = NAN
        self.turn = None
        self.published = 0
        # reliable, so that every viewer matches; a history of 10, so that a recorder or a
        # viewer that is a moment late loses none (depth 2 lost one of 6 on a loaded CI run)
        self.pub = node.create_publisher(Image, '~/overlay', QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.configure(config)

    @property
    def on(self):
        """Return True while the overlay is drawn."""
        return self._gate is not None

    def configure(self, config):
        """Take new settings: subscribe when it turns on, unsubscribe when it turns off."""
        self.config = config
        if config.rate_hz <= 0:
            for sub in self._subs:
                self._node.destroy_subscription(sub)
            self._subs, self._gate = [], None
            return
        if self._gate is None:
            node = self._node
            self._subs = [
                node.create_subscription(Vector3Stamped, T.APPEARANCE, self._on_entropy, 10),
                node.create_subscription(Vector3Stamped, T.RUDDER, self._on_command, 10),
                node.create_subscription(String, T.EVENT, self._on_event,
                                         history_qos(T.EVENT))]
            self._gate = RateGate(config.rate_hz)
        else:
            self._gate.set_rate(config.rate_hz)

    def _on_entropy(self, msg):
        self.entropy = msg.vector.x

    def _on_command(self, msg):
        self.command = msg.vector.x
        if msg.vector.x == 0.0:
            self.turn = None

    def _on_event(self, msg):
        try:
            self.turn = json.loads(msg.data)
        except ValueError:
            self.turn = None

    def frame(self, gray, est, header, t):
        """Draw and publish the frame of time ``t`` (s) when the overlay is on and due."""
        if self._gate is None or gray is None or not self._gate.due(t):
            return
        c = self.config
        try:
            img = draw(OverlayFrame(
                gray=gray, p0=est.p0, p1=est.p1, foe=est.foe, tau=est.tau,
                tau_sigma=est.tau_sigma, yaw_rate=est.yaw_rate, tau_left=est.tau_left,
                tau_right=est.tau_right, entropy=self.entropy,
                entropy_threshold=c.entropy_threshold, tau_max=c.tau_max,
                command=self.command, turn=self.turn), scale=c.scale)
        except (ValueError, TypeError) as e:     # never let a drawing stop the cues
            throttled_error(self._node, f'overlay not drawn: {e}')
            return
        msg = fill_image_msg(Image(), img, 'bgr8', header.stamp, header.frame_id)
        self.pub.publish(msg)
        self.published += 1
