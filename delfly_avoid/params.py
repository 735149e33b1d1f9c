# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""
Every node's parameters: names, typed defaults, descriptions, ranges, checks.

This is the one place where the paper's defaults live. The ROS shell
(``nodes/common.py``) turns each :class:`Param` into a declared parameter with
a ``ParameterDescriptor``; ``config/delfly_avoid.yaml`` is generated from here
(``python -m delfly_avoid.tools.write_config``) and a test checks that the two
agree. No rclpy in this module.
"""

from dataclasses import dataclass
import math
import os
from typing import Callable, Optional


@dataclass(frozen=True)
class Param:
    """One parameter of one node."""

    name: str
    default: object
    description: str
    lo: Optional[float] = None
    hi: Optional[float] = None
    choices: Optional[tuple] = None
    check: Optional[Callable[[object], Optional[str]]] = None
    read_only: bool = False
    unit: str = ''
    max_len: Optional[int] = None      # strings / lists; default MAX_STRING / MAX_LIST

    @property
    def kind(self):
        """Return the Python type of the value (bool, int, float, str, list)."""
        return type(self.default)


def _type_ok(spec, value):
    kind = spec.kind
    if kind is bool:
        return isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if kind is float:
        return isinstance(value, float)
    if kind is str:
        return isinstance(value, str)
    if kind in (list, tuple):
        return isinstance(value, (list, tuple))
    return False


MAX_STRING = 4096          # characters of any string parameter (paths, connections)
MAX_LIST = 64              # elements of any list parameter
QUOTE = 100                # characters of an input quoted in a reason or a log line


def quote(value, limit=QUOTE):
    """Return repr(value), cut to ``limit`` characters (inputs in logs and reasons)."""
    text = repr(value)
    return text if len(text) <= limit else f'{text[:limit]}... ({len(text)} characters)'


def validate(spec, value):
    """Return None when ``value`` is acceptable for ``spec``, else the reason."""
    if not _type_ok(spec, value):
        return (f'{spec.name}: expected {spec.kind.__name__}, '
                f'got {type(value).__name__} {quote(value)}')
    limit = spec.max_len or (MAX_STRING if spec.kind is str else MAX_LIST)
    if isinstance(value, (str, list, tuple)) and len(value) > limit:
        what = 'characters' if isinstance(value, str) else 'elements'
        return f'{spec.name}: {len(value)} {what}, more than the {limit} allowed'
    values = list(value) if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if isinstance(v, float) and not math.isfinite(v):
            return f'{spec.name}: {v!r} is not a finite number'
        if spec.lo is not None and isinstance(v, (int, float)) and v < spec.lo:
            return f'{spec.name}: {v!r} is below the minimum {spec.lo}'
        if spec.hi is not None and isinstance(v, (int, float)) and v > spec.hi:
            return f'{spec.name}: {v!r} is above the maximum {spec.hi}'
    if spec.choices is not None and value not in spec.choices:
        return f'{spec.name}: {quote(value)} is not one of {list(spec.choices)}'
    if spec.check is not None:
        return spec.check(value)
    return None


def _odd(value):
    return None if value % 2 == 1 else f'window_size must be odd, got {value}'


def _nonempty_list(value):
    return None if len(value) > 0 else 'the list must not be empty'


TURN_MAX_STEPS = 16        # a turn is at most 16 (command, duration) steps ...
TURN_MAX_STEP_S = 10.0     # ... of at most 10 s each: no turn can run away


def _turn_sequence(value):
    if len(value) == 0 or len(value) % 2:
        return 'turn_sequence needs (command, duration) pairs: an even, non-zero length'
    if len(value) > 2 * TURN_MAX_STEPS:
        return f'turn_sequence has {len(value) // 2} steps; at most {TURN_MAX_STEPS}'
    commands, durations = value[0::2], value[1::2]
    if any(abs(c) > 1 for c in commands):
        return 'turn_sequence commands must lie in [-1, 1]'
    if any(d < 0 for d in durations) or sum(durations) <= 0:
        return 'turn_sequence durations must be >= 0 s with a positive total'
    if any(d > TURN_MAX_STEP_S for d in durations):
        return f'turn_sequence: a step lasts at most {TURN_MAX_STEP_S} s'
    return None


def _path_exists_or_empty(value):
    if value == '' or os.path.isfile(os.path.expanduser(value)):
        return None
    return f'no such file: {quote(value)}'


def _connection(value):
    value = value.strip()
    if not value:
        return 'connection must not be empty'
    if value.startswith(('udpout:', 'udpin:', 'udp:', 'tcp:', 'tcpin:')):
        parts = value.split(':')
        if len(parts) != 3 or not parts[2].isdigit() or not 0 < int(parts[2]) < 65536:
            return f'connection {quote(value)} is not PROTOCOL:HOST:PORT'
        return None
    if value.startswith('/') or value.upper().startswith('COM'):
        return None
    return (f'connection {quote(value)}: use udpout:HOST:PORT, udpin:HOST:PORT, '
            'tcp:HOST:PORT or a serial device path')


# The paper's literal detection thresholds (sec. 4): meaningful only with its dictionary
# and camera; config/paper.yaml holds them in params-file form.
PAPER_THRESHOLDS = {'tau_max': 2.0, 'tau_sigma_max': 2.0, 'entropy_threshold': 2.2}

RATE = {'lo': 0.1, 'hi': 1000.0, 'unit': 'Hz'}

TEXTON_ENTROPY = (
    Param('rate_hz', 13.0, 'Processing rate of the appearance cue (paper: 13 Hz); the newest '
          'frame is used, older ones are dropped.', **RATE),
    Param('samples', 100, 'Number of random 5x5 samples per frame (paper: 100 in flight); '
          '0 = every position, (W-w+1)(H-h+1).', lo=0, hi=1000000),
    Param('dictionary', '', 'Path of a texton dictionary file (JSON); empty = the packaged '
          'default. A bad file is refused and the old dictionary stays.',
          check=_path_exists_or_empty),
    Param('image_width', 160, 'Width W the frame is resized to before sampling (paper: 160).',
          lo=8, hi=4096, unit='px'),
    Param('image_height', 120, 'Height H the frame is resized to before sampling (paper: 120).',
          lo=8, hi=4096, unit='px'),
    Param('random_seed', 0, 'Seed of the sample-position generator; -1 = seeded from the OS.',
          lo=-1, hi=2 ** 31 - 1),
)

OPTIC_FLOW = (
    Param('max_features', 100, 'Shi-Tomasi corners detected when tracking is (re)started.',
          lo=4, hi=5000),
    Param('min_features', 40, 'Re-detect corners when fewer tracked points survive.',
          lo=3, hi=5000),
    Param('quality_level', 0.01, 'Shi-Tomasi quality level (relative to the best corner).',
          lo=1e-6, hi=1.0),
    Param('min_distance', 5.0, 'Minimum distance between detected corners.', lo=0.0,
          hi=100.0, unit='px'),
    Param('window_size', 21, 'Lucas-Kanade search window (odd).', lo=3, hi=101, check=_odd,
          unit='px'),
    Param('pyramid_levels', 3, 'Lucas-Kanade pyramid levels above the base image.', lo=0,
          hi=8),
    Param('fb_threshold', 1.0, 'Forward-backward tracking error above which a vector is '
          'rejected.', lo=0.01, hi=100.0, unit='px'),
    Param('min_vectors', 8, 'Fewest valid flow vectors for an estimate (else NaN).', lo=3,
          hi=5000),
    Param('fov_horizontal_deg', 61.3, 'Horizontal field of view of the camera (MO-S588: '
          '61.3 deg).', lo=1.0, hi=179.0, unit='deg'),
    Param('image_width', 160, 'Width W the frame is resized to (paper: 160).', lo=16,
          hi=4096, unit='px'),
    Param('image_height', 120, 'Height H the frame is resized to (paper: 120).', lo=16,
          hi=4096, unit='px'),
    Param('flow_model', 'row_corrected', 'row_corrected: remove yaw and the row shifts of '
          'the line-by-line read-out (a smooth fit per row) before the FoE fit; paper: '
          "the paper's plain FoE fit on the raw vectors.", choices=('row_corrected', 'paper')),
    Param('yaw_window', 5, 'Frames averaged into the published yaw rate: the wing-beat '
          'wobble of the read-out adds per-frame apparent yaw (1 = the paper, per frame).',
          lo=1, hi=100),
    Param('nominal_rate_hz', 30.0, 'Frame rate assumed when header stamps are missing or '
          'equal.', **RATE),
    Param('brightness_compensation', True, "Match each frame's mean brightness to the "
          "previous frame's before tracking: a flickering gain otherwise reads as an "
          'expansion on low-texture walls (false: the plain Lucas-Kanade of the paper).'),
)

RUDDER_CONTROLLER = (
    Param('tau_max', 2.0, 'Detection when 0 <= tau_OF < tau_max ... (paper: 2 s).', lo=0.0,
          hi=100.0, unit='s'),
    Param('tau_sigma_max', 2.0, '... and sigma_OF < tau_sigma_max (paper: 2 s).', lo=0.0,
          hi=100.0, unit='s'),
    Param('entropy_threshold', 1.023, 'Detection when TMG entropy < entropy_threshold. '
          'The default is calibrated for the packaged dictionary (its calibration record: '
          "tau* = 2 s, FPR <= 0.25 on simulated approaches); the paper's 2.2 bits holds for "
          'its own dictionary only (config/paper.yaml).', lo=0.0, hi=32.0, unit='bit'),
    Param('yaw_rate_gate_deg_s', 12.0, 'A detection starts a turn only when |yaw rate| is '
          'below this (paper: 12 deg/s).', lo=0.0, hi=1000.0, unit='deg/s'),
    Param('turn_sequence', [-0.8, 1.5], 'Open-loop turn as (command, duration) pairs: '
          '[c1, d1, c2, d2, ...], commands in [-1, 1], durations in s (paper: -0.8 for '
          '~1.5 s). One parameter, so `ros2 param set` changes it in one step.',
          check=_turn_sequence),
    Param('use_optic_flow', True, 'Use the optic-flow rule (tau_OF and sigma_OF).'),
    Param('use_appearance', True, 'Use the appearance-variation rule (TMG entropy).'),
    Param('rate_hz', 30.0, 'Least rate of rudder/command while the inputs are fresh: a '
          'command also goes out at once for every image decided and on every change.',
          **RATE),
    Param('input_timeout', 0.5, 'Inputs older than this are stale: commands stop so the '
          'bridge hands the rudder back to the pilot.', lo=0.01, hi=60.0, unit='s'),
)

MAVLINK_BRIDGE = (
    Param('connection', 'udpout:127.0.0.1:14550', 'pymavlink connection: udpout:HOST:PORT, '
          'udpin:HOST:PORT, tcp:HOST:PORT or a serial device such as /dev/ttyUSB0.',
          check=_connection, max_len=256),
    Param('baudrate', 57600, 'Serial baud rate (57600 = the usual telemetry radio).',
          lo=1200, hi=4000000),
    Param('source_system', 255, 'Our MAVLink system id (255 = GCS; ArduPilot takes RC '
          'overrides only from its GCS id).', lo=1, hi=255),
    Param('source_component', 190, 'Our MAVLink component id (190 = MISSIONPLANNER/GCS).',
          lo=0, hi=255),
    Param('target_system', 1, 'System id of the vehicle.', lo=0, hi=255),
    Param('target_component', 1, 'Component id of the autopilot.', lo=0, hi=255),
    Param('output', 'rc_override', 'rc_override (RC_CHANNELS_OVERRIDE) or manual_control '
          '(MANUAL_CONTROL, r axis).', choices=('rc_override', 'manual_control')),
    Param('rc_channel', 4, 'RC channel of the rudder (1-18).', lo=1, hi=18),
    Param('pwm_center', 1500, 'PWM for command 0.', lo=800, hi=2200, unit='us'),
    Param('pwm_half_range', 500, 'PWM change for command +-1.', lo=0, hi=1000, unit='us'),
    Param('reverse', False, 'Reverse the rudder direction.'),
    Param('send_rate_hz', 20.0, 'Rate at which the last fresh command is repeated.', **RATE),
    Param('heartbeat_rate_hz', 1.0, 'GCS HEARTBEAT rate.', lo=0.1, hi=50.0, unit='Hz'),
    Param('command_timeout', 0.5, 'rudder/command older than this (steady clock) releases '
          'the rudder to the pilot.', lo=0.01, hi=60.0, unit='s'),
    Param('heartbeat_timeout', 5.0, 'Vehicle counted as lost after this long without its '
          'HEARTBEAT.', lo=0.5, hi=600.0, unit='s'),
    Param('reconnect_max_interval', 5.0, 'Upper bound of the reconnect backoff.', lo=0.1,
          hi=600.0, unit='s'),
    Param('signing_key_file', '', 'File with a 32-byte MAVLink 2 signing key or a passphrase '
          '(SHA-256 of it); empty = no signing. The key is never logged.',
          check=_path_exists_or_empty),
)

DELFLY_SIM = (
    Param('room', 'office', 'Built-in room name or path of a room JSON file.'),
    Param('speed', 0.6, 'Forward speed of the DelFly (indoor cruise ~0.5-1 m/s).', lo=0.0,
          hi=10.0, unit='m/s'),
    Param('camera_rate_hz', 30.0, 'Camera frame rate.', **RATE),
    Param('degradation', 0.5, 'Strength of the DelFly image degradations (0 = clean).',
          lo=0.0, hi=3.0),
    Param('seed', 1, 'Random seed of drafts, noise and start pose.', lo=0, hi=2 ** 31 - 1),
    Param('yaw_time_constant', 0.3, 'First-order time constant of the yaw response.',
          lo=0.01, hi=10.0, unit='s'),
    Param('max_yaw_rate_deg_s', 90.0, 'Yaw rate for a full rudder command.', lo=0.0,
          hi=1000.0, unit='deg/s'),
    Param('draft_deg_s', 4.0, 'Standard deviation of the random draft yaw disturbance.',
          lo=0.0, hi=200.0, unit='deg/s'),
    Param('mavlink_connection', 'udpin:127.0.0.1:14550', 'Vehicle end of the MAVLink link '
          '(udpin on 127.0.0.1 only: the bridge connects with udpout).', max_len=256,
          check=lambda v: None if v.startswith(('udpin:127.0.0.1:', 'udpin:localhost:'))
          else 'the simulated vehicle listens on udpin:127.0.0.1:PORT only'),
    Param('override_timeout', 1.0, 'Pilot takes the rudder back after this long without '
          'overrides.', lo=0.05, hi=60.0, unit='s'),
    Param('start_delay', 0.0, 'The pilot holds the DelFly at its launch pose this long '
          'before it flies (camera frames are published meanwhile).', lo=0.0, hi=60.0,
          unit='s'),
    Param('height', 1.2, 'Flight height held by the pilot.', lo=0.2, hi=2.4, unit='m'),
    Param('encoding', 'mono8', 'Encoding of camera/image_raw.',
          choices=('mono8', 'rgb8', 'bgr8', 'yuv422', 'yuv422_yuy2')),
)

NODES = {
    'texton_entropy': TEXTON_ENTROPY,
    'optic_flow': OPTIC_FLOW,
    'rudder_controller': RUDDER_CONTROLLER,
    'mavlink_bridge': MAVLINK_BRIDGE,
    'delfly_sim': DELFLY_SIM,
}


def default(node, name):
    """Return the default of one parameter (the one definition the cores' configs use)."""
    value = spec(node, name).default
    return list(value) if isinstance(value, list) else value


def config_from(cls, values, **extra):
    """Build a core's config dataclass from a parameter dict (unknown keys ignored)."""
    names = cls.__dataclass_fields__
    return cls(**{k: v for k, v in values.items() if k in names}, **extra)


def defaults(node):
    """Return {name: default} for one node."""
    return {p.name: p.default for p in NODES[node]}


def spec(node, name):
    """Return the Param of ``node`` called ``name``."""
    for p in NODES[node]:
        if p.name == name:
            return p
    raise KeyError(f'{node} has no parameter {name!r}')
