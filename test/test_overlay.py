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

"""The overlay: known scenes drawn, their pixels checked; the optic_flow node's ~/overlay."""

import math

from delfly_avoid import topics as T
from delfly_avoid.control.adaptive import AdaptiveConfig
from delfly_avoid.sim.sequences import wall_approach
from delfly_avoid.vision.optic_flow import FlowConfig, OpticFlow
from delfly_avoid.vision.overlay import (BAND_HEIGHT, draw, FOE, NO_COMMAND, OverlayConfig,
                                         OverlayFrame, state_of, STRAIGHT, TURNING, VECTOR)
from geometry_msgs.msg import Vector3Stamped
from harness import cue_msg, image_msg, NodeProcess, probe_image_nodes
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

W, H = 160, 120


def colour(img, x, y):
    return tuple(int(v) for v in img[int(round(y)), int(round(x))])


def near(img, x, y, want):
    """Return whether a pixel next to (x, y), or it, has the colour (a line's rounding)."""
    x, y = int(round(x)), int(round(y))
    return any(colour(img, x + i, y + j) == want for i in (-1, 0, 1) for j in (-1, 0, 1))


def test_the_overlay_draws_the_shipped_controllers_thresholds():
    # the overlay's defaults are written apart so the optic_flow node loads no control
    assert OverlayConfig.entropy_threshold == AdaptiveConfig.entropy_threshold
    assert OverlayConfig.tau_max == AdaptiveConfig.tau_max


def test_the_foe_and_the_vectors_are_drawn_where_they_are():
    p0 = np.array([[30.0, 40.0], [130.0, 90.0], [100.0, 20.0]])
    p1 = p0 + np.array([[-2.0, -1.0], [3.0, 2.0], [1.5, -2.0]])
    frame = OverlayFrame(gray=np.full((H, W), 90, np.uint8), p0=p0, p1=p1, foe=(70.0, 55.0),
                         command=0.0)
    for scale in (1, 2, 3):
        img = draw(frame, scale=scale)
        assert img.shape == (H * scale + BAND_HEIGHT, W * scale, 3)
        assert colour(img, 70 * scale, 55 * scale) == FOE
        for (x0, y0), (x1, y1) in zip(p0, p1):
            assert colour(img, x0 * scale, y0 * scale) == VECTOR
            # along the vector, drawn VECTOR_GAIN (3) times its length
            mid = (x0 + 1.5 * (x1 - x0), y0 + 1.5 * (y1 - y0))
            assert near(img, mid[0] * scale, mid[1] * scale, VECTOR)
        # away from every vector and the FoE the camera image shows through (gray 90)
        assert colour(img, 10 * scale, 100 * scale) == (90, 90, 90)


def test_no_foe_draws_no_cross():
    img = draw(OverlayFrame(gray=np.full((H, W), 90, np.uint8), foe=(math.nan, math.nan)))
    assert not np.any(np.all(img[:H * 2] == FOE, axis=2))


@pytest.mark.parametrize('command, state, want', [
    (0.0, 'straight', STRAIGHT), (1.0, 'turn left', TURNING), (-0.8, 'turn right', TURNING),
    (math.nan, 'no command', NO_COMMAND), (None, 'no command', NO_COMMAND)])
def test_the_state_colour_follows_the_decision(command, state, want):
    assert state_of(command) == (state, want)
    img = draw(OverlayFrame(gray=np.full((H, W), 90, np.uint8), command=command))
    for x, y in ((0, 0), (W, 1), (2 * W - 1, 2 * H - 1), (1, H)):      # the border
        assert colour(img, x, y) == want
    assert colour(img, W, H) == (90, 90, 90)                             # inside: the image


def test_real_tracked_flow_is_drawn_at_its_points_and_foe():
    s = wall_approach(tau_start=2.0, tau_end=1.5, yaw_rate_deg_s=0.0, degradation=0.0)
    flow = OpticFlow(FlowConfig())
    est = None
    for f, t in zip(s['frames'][:4], s['t'][:4]):
        est = flow.update(f, t)
    assert est.valid and len(est.p0) >= 20
    img = draw(OverlayFrame(gray=flow.frame, p0=est.p0, p1=est.p1, foe=est.foe, tau=est.tau,
                            command=-1.0), scale=2)
    assert colour(img, 2 * est.foe[0], 2 * est.foe[1]) == FOE
    # every point but those under what is drawn on top: the FoE's cross, the state border
    # and the halves' nearness bars along the top
    drawn = [colour(img, 2 * x, 2 * y) for x, y in est.p0
             if math.hypot(x - est.foe[0], y - est.foe[1]) > 8 and 3 <= x <= W - 3
             and 7 <= y <= H - 3]
    assert drawn and all(c == VECTOR for c in drawn)


def test_the_node_publishes_the_overlay_only_when_asked(tester):
    s = wall_approach(tau_start=2.0, tau_end=1.4)
    with NodeProcess('optic_flow') as node:
        cues = tester.collect(T.FLOW, Vector3Stamped)
        overlay = tester.collect('/optic_flow/overlay', Image, qos=10)
        probe_image_nodes(tester, {'optic_flow': lambda: len(cues)})

        def send(frames, t0):
            start = len(cues)
            for k, f in enumerate(frames):
                tester.publish(T.CAMERA, image_msg(f, t0 + k / 30), qos_profile_sensor_data)
                assert tester.wait_for(lambda: len(cues) > start + k, 5), node.output()
        send(s['frames'][:6], 10.0)
        assert len(overlay) == 0                       # off by default
        assert tester.set_parameters('/optic_flow', {'overlay_rate_hz': 30.0}) == [(True, '')]
        assert tester.wait_for_subscribers(T.RUDDER)
        sent = []

        def push():                    # a turn's command, and frames until it is drawn
            tester.publish(T.RUDDER, cue_msg(14.0, -1.0))
            tester.publish(T.APPEARANCE, cue_msg(14.0, 2.1))
            k = len(sent)
            tester.publish(T.CAMERA, image_msg(s['frames'][k % 6], 15.0 + k / 30),
                           qos_profile_sensor_data)
            sent.append(k)

        def last():
            m = overlay.msgs[-1]
            return np.frombuffer(bytes(m.data), np.uint8).reshape(m.height, m.width, 3)
        assert tester.until(push, lambda: len(overlay) and colour(last(), 0, 0) == TURNING,
                            timeout=20.0, period=0.1), node.output()
        t0 = 20.0
        n = len(overlay)
        send(s['frames'][:6], t0)
        want = [image_msg(f, t0 + k / 30).header.stamp for k, f in enumerate(s['frames'][:6])]
        assert tester.wait_for(lambda: overlay.msgs[-1].header.stamp == want[-1], 10), \
            node.output()
        # one overlay per frame, each with its camera image's stamp (a frame of the turn's
        # pushes still on its way when the turn showed comes before them: left out)
        msgs = [m for m in overlay.msgs[n:] if m.header.stamp in want]
        assert [m.header.stamp for m in msgs] == want
        m = msgs[-1]
        assert (m.encoding, m.width, m.height) == ('bgr8', 2 * W, 2 * H + BAND_HEIGHT)
        assert colour(last(), 0, 0) == TURNING          # the newest command: -1, a turn
        # a bad setting is refused, the old one stays; off again: nothing more comes
        (ok, reason), = tester.set_parameters('/optic_flow', {'overlay_scale': 0})
        assert not ok and reason
        assert tester.set_parameters('/optic_flow', {'overlay_rate_hz': 0.0}) == [(True, '')]
        n = len(overlay)
        send(s['frames'][6:12], t0 + 6 / 30)
        # the approach goes on: tracking was not restarted by the overlay's change (a
        # restart gives the next frame no estimate)
        assert all(math.isfinite(v.vector.x) for v in cues.msgs[-6:])
        assert len(overlay) == n
        assert node.alive()
