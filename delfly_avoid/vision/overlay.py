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
What the pilot sees: the camera image with the cues and the decision drawn on it.

:func:`draw` takes one frame (the gray image the optic flow tracked, W x H) and what is
known of it: the tracked flow vectors, the Focus of Expansion, tau_OF and sigma_OF, the
image halves' time-to-impact, the TMG with its threshold, and the newest rudder command
and turn. It returns a bgr8 image ``scale`` times the frame's size, with a text band
below it. No rclpy: the optic_flow node publishes it as ``optic_flow/overlay``, and
``flight_analysis --video`` puts it beside a top view of the room.

Colours (BGR) are the module's constants, so that a test and a reader know them:
the vectors :data:`VECTOR`, the FoE :data:`FOE`, the frame's border the state colour
(:data:`STRAIGHT`, :data:`TURNING`, or :data:`NO_COMMAND` while no command is known).
"""

from dataclasses import dataclass
import math

import cv2
import numpy as np

from ..base.spec import Param
from ..cues import nearness

NAN = float('nan')

VECTOR = (0, 255, 255)          # yellow: a tracked vector, from its point in the earlier frame
FOE = (255, 0, 255)             # magenta: the Focus of Expansion
STRAIGHT = (0, 200, 0)          # green border: flying straight (command 0)
TURNING = (0, 0, 255)           # red border: a turn (command not 0)
NO_COMMAND = (128, 128, 128)    # gray border: no command known (inputs stale, starting)
NEAR = (0, 140, 255)            # orange: a cue beyond its threshold, a half's nearness bar
TEXT = (255, 255, 255)
BAND = (40, 40, 40)

BORDER = 3                      # px of the state border, inside the image
BAND_HEIGHT = 52                # px of the text band below the image
VECTOR_GAIN = 3.0               # a vector is drawn this many times its length
NEARNESS_MAX = 4.0              # 1/s: a half's bar is full at this nearness (1 / tau)


@dataclass
class OverlayConfig:
    """The overlay's settings (the optic_flow node's ``overlay_*`` parameters)."""

    rate_hz: float = 0.0                    # Hz; 0 = off: nothing drawn, nothing subscribed
    scale: int = 2
    # drawn beside the TMG and tau_OF: the shipped controller's own thresholds (its
    # AdaptiveConfig's, as a test holds them); the optic_flow node loads nothing of control
    entropy_threshold: float = 2.557    # bit
    tau_max: float = 2.775              # s


PARAMS = (
    Param('overlay_rate_hz', OverlayConfig.rate_hz, 'Rate of ~/overlay (optic_flow/overlay, '
          'bgr8): the camera image with the flow vectors, the FoE, tau_OF, sigma_OF, the '
          'halves, the TMG and its threshold, the state, the turn and the rudder command; '
          '0 = off (nothing drawn and nothing subscribed for it).', lo=0.0, hi=100.0,
          unit='Hz'),
    Param('overlay_scale', OverlayConfig.scale, 'The overlay is this many times the '
          "flow's W x H, with a 52 px text band below.", lo=1, hi=8),
    Param('overlay_entropy_threshold', OverlayConfig.entropy_threshold, 'The TMG '
          "threshold the overlay draws (the shipped controller's by default; set it to "
          'the one your controller flies).', lo=0.0, hi=20.0, unit='bit'),
    Param('overlay_tau_max', OverlayConfig.tau_max, 'The tau_OF threshold the overlay '
          'draws (as overlay_entropy_threshold).', lo=0.0, hi=100.0, unit='s'),
)


def config_of(values):
    """
    Return the OverlayConfig of a node's parameter values (its ``overlay_*`` ones).

    Parameters
    ----------
    values : dict
        optic_flow's parameter values by name.

    Returns
    -------
    OverlayConfig
        The overlay's rate (Hz), scale and thresholds (bit, s).

    """
    return OverlayConfig(rate_hz=values['overlay_rate_hz'], scale=values['overlay_scale'],
                         entropy_threshold=values['overlay_entropy_threshold'],
                         tau_max=values['overlay_tau_max'])


@dataclass
class OverlayFrame:
    """One frame and what is known of it (NaN = not known)."""

    gray: np.ndarray                          # H x W uint8, the frame the flow tracked
    p0: np.ndarray = None                     # (k, 2) px: the vectors' points, earlier frame
    p1: np.ndarray = None                     # (k, 2) px: the same points in this frame
    foe: tuple = (NAN, NAN)                   # px
    tau: float = NAN                          # s
    tau_sigma: float = NAN                    # s
    yaw_rate: float = NAN                     # rad/s
    tau_left: float = NAN                     # s
    tau_right: float = NAN                    # s
    entropy: float = NAN                      # bit: the newest TMG
    entropy_threshold: float = NAN            # bit
    tau_max: float = NAN                      # s
    command: float = NAN                      # the newest rudder command, [-1, 1]
    turn: dict = None                         # the newest avoidance/event, while turning


def state_of(command):
    """
    Return the decision's state and its colour: straight, turn left/right, or none.

    Parameters
    ----------
    command : float or None
        The newest rudder command in [-1, 1] (positive = left), None or NaN for none.

    Returns
    -------
    tuple
        (state text, BGR colour).

    """
    if command is None or not math.isfinite(command):
        return 'no command', NO_COMMAND
    if command == 0.0:
        return 'straight', STRAIGHT
    return ('turn left' if command > 0 else 'turn right'), TURNING


def _number(value, fmt='{:.2f}'):
    return fmt.format(value) if value is not None and math.isfinite(value) else '--'


def _text(img, text, org, colour=TEXT):
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, 0.38, colour, 1, cv2.LINE_AA)


def _nearness_bar(img, x0, x1, tau):
    """Draw a half's nearness (1 / tau, clipped to [0, NEARNESS_MAX]) at the image's top."""
    near = nearness(NAN if tau is None else tau)
    if not near > 0:                     # unknown or receding: no bar
        return
    frac = min(near, NEARNESS_MAX) / NEARNESS_MAX
    width = int(round((x1 - x0) * frac))
    top = BORDER + 2
    cv2.rectangle(img, (x0, top), (x0 + width, top + 5), NEAR, cv2.FILLED)


def _vectors(img, p0, p1, scale):
    if p0 is None or p1 is None or len(p0) == 0:
        return
    a = np.asarray(p0, np.float64) * scale
    b = a + (np.asarray(p1, np.float64) - np.asarray(p0, np.float64)) * scale * VECTOR_GAIN
    lines = np.stack([a, b], axis=1).round().astype(np.int32)
    cv2.polylines(img, list(lines), False, VECTOR, 1, cv2.LINE_8)
    for x, y in a.round().astype(np.int32):
        cv2.circle(img, (int(x), int(y)), 1, VECTOR, cv2.FILLED)


def _foe(img, foe, scale):
    x, y = foe
    if not (math.isfinite(x) and math.isfinite(y)):
        return
    c = (int(round(x * scale)), int(round(y * scale)))
    cv2.drawMarker(img, c, FOE, cv2.MARKER_CROSS, 14, 2)


def _band(f, width, state):
    band = np.full((BAND_HEIGHT, width, 3), BAND, np.uint8)
    near = (math.isfinite(f.tau) and math.isfinite(f.tau_max) and 0 <= f.tau < f.tau_max)
    _text(band, f'tau_OF {_number(f.tau)} s  sigma_OF {_number(f.tau_sigma)} s  yaw '
          f'{_number(math.degrees(f.yaw_rate) if math.isfinite(f.yaw_rate) else NAN, "{:+.0f}")}'
          ' deg/s', (4, 13), NEAR if near else TEXT)
    plain = (math.isfinite(f.entropy) and math.isfinite(f.entropy_threshold)
             and f.entropy < f.entropy_threshold)
    _text(band, f'TMG {_number(f.entropy)} bit (threshold {_number(f.entropy_threshold)})'
          f'  halves {_number(f.tau_left, "{:.1f}")} | {_number(f.tau_right, "{:.1f}")} s',
          (4, 29), NEAR if plain else TEXT)
    name, colour = state
    line = f'{name.upper()}  rudder {_number(f.command, "{:+.2f}")}'
    if f.turn and name.startswith('turn'):
        line += f'  by {"+".join(f.turn.get("cues", []))}'
        if f.turn.get('side_from'):
            line += f' ({f.turn["side_from"]})'
    _text(band, line, (4, 45), colour)
    return band


def draw(frame, scale=2):
    """
    Draw one frame's cues and decision.

    Parameters
    ----------
    frame : OverlayFrame
        The gray frame (W x H px) and its cues; the points and the FoE in its pixels.
    scale : int
        The image is drawn ``scale`` times the frame's size (text needs the room).

    Returns
    -------
    ndarray
        bgr8, (H * scale + BAND_HEIGHT) x (W * scale) x 3.

    """
    gray = np.asarray(frame.gray, np.uint8)
    h, w = gray.shape[:2]
    img = cv2.cvtColor(cv2.resize(gray, (w * scale, h * scale),
                                  interpolation=cv2.INTER_NEAREST), cv2.COLOR_GRAY2BGR)
    _nearness_bar(img, BORDER + 2, w * scale // 2 - 2, frame.tau_left)
    _nearness_bar(img, w * scale // 2 + 2, w * scale - BORDER - 2, frame.tau_right)
    _vectors(img, frame.p0, frame.p1, scale)
    _foe(img, frame.foe, scale)
    state = state_of(frame.command)
    cv2.rectangle(img, (0, 0), (w * scale - 1, h * scale - 1), state[1], BORDER * 2 - 1)
    return np.vstack([img, _band(frame, w * scale, state)])
