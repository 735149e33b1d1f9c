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
Every node's parameters: names, typed defaults, descriptions, ranges, checks.

A parameter that configures a core takes its default from that core's config dataclass
(``TextonConfig``, ``FlowConfig``, ``ControlConfig``, ``LinkConfig``, ``VehicleConfig``),
and its check from the core; this module adds the descriptions and ranges, and the
parameters that belong to a node only (rates, paths, the simulator's room). The
rudder_controller's policy parameters come from the policy registry
(:mod:`delfly_avoid.control.registry`): each policy's rows, under its name. The ROS shell
(``nodes/parameters.py``) turns each :class:`Param` into a declared parameter with a
``ParameterDescriptor``; ``config/delfly_avoid.yaml`` is generated from here
(``python -m delfly_avoid.tools.write_config``) and a test checks that the two agree.
No rclpy in this module.
"""

from collections.abc import Mapping
from functools import partial
import os

from .configs import field_default, quote
from .control import ControlConfig, registry
from .mavlink_link import check_connection, LinkConfig
from .optic_flow import FlowConfig
from .overlay import PARAMS as OVERLAY
from .sim import mav_vehicle
from .sim.lockstep import FlightConfig
from .sim.vehicle import VehicleConfig
from .spec import Param, prefixed, RATE, validate  # noqa: F401 (validate: P.validate)
from .textons import TextonConfig


def _odd(value):
    return None if value % 2 == 1 else f'window_size must be odd, got {value}'


def _nonempty_list(value):
    return None if len(value) > 0 else 'the list must not be empty'


def _path_exists_or_empty(value):
    if value == '' or os.path.isfile(os.path.expanduser(value)):
        return None
    return f'no such file: {quote(value)}'


# defaults owned by the cores
_flow = partial(field_default, FlowConfig)
_control = partial(field_default, ControlConfig)
_texton = partial(field_default, TextonConfig)
_link = partial(field_default, LinkConfig)
_vehicle = partial(field_default, VehicleConfig)
_flight = partial(field_default, FlightConfig)      # the simulated flight's

TEXTON_ENTROPY = (
    Param('rate_hz', _texton('rate_hz'), 'Processing rate of the appearance cue (paper: 13 '
          'Hz); the newest frame is used, older ones are dropped.', **RATE),
    Param('samples', _texton('samples'), 'Number of random 5x5 samples per frame (paper: '
          '100 in flight); 0 = every position, (W-w+1)(H-h+1).', lo=0, hi=1000000),
    Param('dictionary', '', 'Path of a texton dictionary file (JSON); empty = the packaged '
          'default. A bad file is refused and the old dictionary stays.',
          check=_path_exists_or_empty),
    Param('image_width', _texton('image_width'), 'Width W the frame is resized to before '
          'sampling (paper: 160).', lo=8, hi=4096, unit='px'),
    Param('image_height', _texton('image_height'), 'Height H the frame is resized to before '
          'sampling (paper: 120).', lo=8, hi=4096, unit='px'),
    Param('random_seed', _texton('random_seed'), 'Seed of the sample-position generator; '
          '-1 = seeded from the OS.', lo=-1, hi=2 ** 31 - 1),
    Param('side_samples', _texton('side_samples'), 'Random 5x5 samples in each image half '
          'for the entropy of the halves (appearance/sides, for the adaptive controller), '
          "drawn apart from the TMG's own samples; 0 = no halves.", lo=0, hi=100000),
)

OPTIC_FLOW = (
    Param('max_features', _flow('max_features'),
          'Shi-Tomasi corners detected when tracking is (re)started.',
          lo=4, hi=5000),
    Param('min_features', _flow('min_features'),
          'Re-detect corners when fewer tracked points survive.',
          lo=3, hi=5000),
    Param('quality_level', _flow('quality_level'),
          'Shi-Tomasi quality level (relative to the best corner).',
          lo=1e-6, hi=1.0),
    Param('min_distance', _flow('min_distance'),
          'Minimum distance between detected corners.', lo=0.0,
          hi=100.0, unit='px'),
    Param('window_size', _flow('window_size'),
          'Lucas-Kanade search window (odd).', lo=3, hi=101, check=_odd,
          unit='px'),
    Param('pyramid_levels', _flow('pyramid_levels'),
          'Lucas-Kanade pyramid levels above the base image.', lo=0,
          hi=8),
    Param('fb_threshold', _flow('fb_threshold'),
          'Forward-backward tracking error above which a vector is '
          'rejected.', lo=0.01, hi=100.0, unit='px'),
    Param('min_vectors', _flow('min_vectors'),
          'Fewest valid flow vectors for an estimate (else NaN).', lo=3,
          hi=5000),
    Param('fov_horizontal_deg', _flow('fov_horizontal_deg'),
          'Horizontal field of view of the camera (MO-S588: '
          '61.3 deg).', lo=1.0, hi=179.0, unit='deg'),
    Param('image_width', _flow('image_width'),
          'Width W the frame is resized to (paper: 160).', lo=16,
          hi=4096, unit='px'),
    Param('image_height', _flow('image_height'),
          'Height H the frame is resized to (paper: 120).', lo=16,
          hi=4096, unit='px'),
    Param('flow_model', _flow('flow_model'),
          'row_corrected: remove yaw and the row shifts of '
          'the line-by-line read-out (a smooth fit per row) before the FoE fit; paper: '
          "the paper's plain FoE fit on the raw vectors.", choices=('row_corrected', 'paper')),
    Param('yaw_window', _flow('yaw_window'),
          'Frames averaged into the published yaw rate: the wing-beat '
          'wobble of the read-out adds per-frame apparent yaw (1 = the paper, per frame).',
          lo=1, hi=100),
    Param('nominal_rate_hz', _flow('nominal_rate_hz'),
          'Frame rate assumed when header stamps are missing or '
          'equal.', **RATE),
    Param('brightness_compensation', _flow('brightness_compensation'),
          "Match each frame's mean brightness to the "
          "previous frame's before tracking: a flickering gain otherwise reads as an "
          'expansion on low-texture walls (false: the plain Lucas-Kanade of the paper).'),
) + OVERLAY

# what the synchroniser and every policy share; then ``controller`` and each policy's rows
RUDDER_SHARED = (
    Param('use_optic_flow', _control('use_optic_flow'),
          'Use the optic-flow rule (tau_OF and sigma_OF).'),
    Param('use_appearance', _control('use_appearance'),
          'Use the appearance-variation rule (TMG entropy).'),
    Param('rate_hz', 10.0, 'Least rate of rudder/command while the inputs are fresh: the '
          'last command is repeated when none went out for 1 / rate_hz. A command goes out '
          'at once for every image decided and on every change.',
          **RATE),
    Param('input_timeout', _control('input_timeout'),
          'Inputs older than this are stale: commands stop so the '
          'bridge hands the rudder back to the pilot.', lo=0.01, hi=60.0, unit='s'),
    Param('appearance_rate_hz', _control('appearance_rate_hz'),
          "texton_entropy's rate_hz, for runs that must not depend on message order (the "
          "lock-step simulator, replay): the decision of an image waits for that image's own "
          'entropy when texton_entropy processes it (the same rate gate on the same stamps). '
          '0 = decide at once on the entropy in hand (real time).', lo=0.0, hi=1000.0,
          unit='Hz'),
)


def rudder_controller():
    """Return the rudder_controller's rows: shared, ``controller``, every policy's."""
    policies = registry.POLICIES
    choice = Param('controller', _control('controller'), 'The avoidance policy: ' + '; '.join(
        f'{name} = {p.summary}' for name, p in policies.items()) + '.',
        choices=tuple(policies))
    rows = RUDDER_SHARED + (choice,)
    for name, p in policies.items():
        rows += prefixed(name, p.params)
    return rows


MAVLINK_BRIDGE = (
    Param('connection', _link('connection'),
          'pymavlink connection: udpout:HOST:PORT, '
          'udpin:HOST:PORT, tcp:HOST:PORT or a serial device such as /dev/ttyUSB0.',
          check=check_connection, max_len=256),
    Param('baudrate', _link('baudrate'),
          'Serial baud rate (57600 = the usual telemetry radio).',
          lo=1200, hi=4000000),
    Param('source_system', _link('source_system'),
          'Our MAVLink system id (255 = GCS; ArduPilot takes RC '
          'overrides only from its GCS id).', lo=1, hi=255),
    Param('source_component', _link('source_component'),
          'Our MAVLink component id (190 = MISSIONPLANNER/GCS).',
          lo=0, hi=255),
    Param('target_system', _link('target_system'),
          'System id of the vehicle.', lo=0, hi=255),
    Param('target_component', _link('target_component'),
          'Component id of the autopilot.', lo=0, hi=255),
    Param('output', _link('output'),
          'rc_override (RC_CHANNELS_OVERRIDE) or manual_control '
          '(MANUAL_CONTROL, r axis).', choices=('rc_override', 'manual_control')),
    Param('rc_channel', _link('rc_channel'),
          'RC channel of the rudder (1-18).', lo=1, hi=18),
    Param('pwm_center', _link('pwm_center'),
          'PWM for command 0.', lo=800, hi=2200, unit='us'),
    Param('pwm_half_range', _link('pwm_half_range'),
          'PWM change for command +-1.', lo=0, hi=1000, unit='us'),
    Param('reverse', _link('reverse'),
          'Reverse the rudder direction.'),
    Param('send_rate_hz', 20.0, 'Rate at which the last fresh command is repeated.', **RATE),
    Param('heartbeat_rate_hz', 1.0, 'GCS HEARTBEAT rate.', lo=0.1, hi=50.0, unit='Hz'),
    Param('command_timeout', 0.5, 'rudder/command older than this (steady clock) releases '
          'the rudder to the pilot.', lo=0.01, hi=60.0, unit='s'),
    Param('heartbeat_timeout', _link('heartbeat_timeout'),
          'Vehicle counted as lost after this long without its '
          'HEARTBEAT.', lo=0.5, hi=600.0, unit='s'),
    Param('reconnect_max_interval', _link('reconnect_max_interval'),
          'Upper bound of the reconnect backoff.', lo=0.1,
          hi=600.0, unit='s'),
    Param('connect_timeout', _link('connect_timeout'),
          'A TCP connect that takes longer fails (and is retried with backoff); stream links '
          "are opened off the node's threads, so no connect ever delays a command or a "
          'release.', lo=0.1, hi=30.0, unit='s'),
    Param('signing_key_file', '', 'File with a 32-byte MAVLink 2 signing key or a passphrase '
          '(SHA-256 of it); empty = no signing. The key is never logged.',
          check=_path_exists_or_empty),
)

DELFLY_SIM = (
    Param('room', _flight('room'), 'Built-in room name or path of a room JSON file.'),
    Param('speed', _vehicle('speed'),
          'Forward speed of the DelFly (indoor cruise ~0.5-1 m/s).', lo=0.0,
          hi=10.0, unit='m/s'),
    Param('camera_rate_hz', _flight('fps'), 'Camera frame rate.', **RATE),
    Param('degradation', _flight('degradation'), 'Strength of the DelFly image degradations '
          '(0 = clean).', lo=0.0, hi=3.0),
    Param('seed', _flight('seed'), 'Random seed of drafts, noise and start pose.', lo=0,
          hi=2 ** 31 - 1),
    Param('yaw_time_constant', _vehicle('yaw_time_constant'),
          'First-order time constant of the yaw response.',
          lo=0.01, hi=10.0, unit='s'),
    Param('max_yaw_rate_deg_s', _vehicle('max_yaw_rate_deg_s'),
          'Yaw rate for a full rudder command.', lo=0.0,
          hi=1000.0, unit='deg/s'),
    Param('draft_deg_s', _vehicle('draft_deg_s'),
          'Standard deviation of the random draft yaw disturbance.',
          lo=0.0, hi=200.0, unit='deg/s'),
    Param('mavlink_connection', 'udpin:127.0.0.1:14550', 'Vehicle end of the MAVLink link '
          '(udpin on 127.0.0.1 only: the bridge connects with udpout).', max_len=256,
          check=mav_vehicle.check_connection),
    Param('override_timeout', 1.0, 'Pilot takes the rudder back after this long without '
          'overrides.', lo=0.05, hi=60.0, unit='s'),
    Param('start_delay', 0.0, 'The pilot holds the DelFly at its launch pose this long '
          'before it flies (camera frames are published meanwhile).', lo=0.0, hi=60.0,
          unit='s'),
    Param('height', _vehicle('height'),
          'Flight height held by the pilot.', lo=0.2, hi=2.4, unit='m'),
    Param('encoding', 'mono8', 'Encoding of camera/image_raw.',
          choices=('mono8', 'rgb8', 'bgr8', 'yuv422', 'yuv422_yuy2')),
    Param('lockstep', False, 'Sim time, lock-step: publish /clock and render the next frame '
          'only once the pipeline has answered this one (rudder/command stamped with the '
          'frame and its MAVLink override received), or after lockstep_timeout. Run the '
          'other nodes with use_sim_time and rudder_controller with appearance_rate_hz = '
          "texton_entropy's rate_hz; a seed then gives the same flight every time.",
          read_only=True),
    Param('lockstep_timeout', 2.0, 'Lock-step: wall-clock time after which a frame without '
          'an answer counts as "no answer" and the flight goes on (counted and logged).',
          lo=0.01, hi=60.0, unit='s'),
    Param('lockstep_answer', 'rudder', 'Lock-step: the answer each frame waits for. rudder: '
          'rudder/command stamped with the frame and its MAVLink override at the vehicle '
          'end; optic_flow: the optic-flow cues of the frame (a flight without controller, '
          'the rudder with the pilot).', choices=('rudder', 'optic_flow'), read_only=True),
    Param('truth_subscribers', 0, 'Lock-step: the first frame also waits until every '
          'ground-truth topic (sim/*) has this many subscribers, so that a recorder started '
          'with the flight records all of it (the simulation sets 1: its bag recorder).',
          lo=0, hi=100),
    Param('stop_after', 0.0, 'Flight time (sim time) after which the simulator stops and '
          'says so in its log; 0 = fly until stopped.', lo=0.0, hi=1e6, unit='s'),
)


def _source(value):
    return None if value.strip() else ('source must name a camera (0, /dev/video0), a video '
                                       'file or an image folder')


CAMERA_SOURCE = (
    Param('source', '0', 'What to publish: a V4L2 camera or frame grabber by index or path '
          '(0, /dev/video0), a video file, or an image folder (natural name order).',
          check=_source),
    Param('width', 0, 'Camera: frame width to request (0 = the device default).', lo=0,
          hi=8192, unit='px'),
    Param('height', 0, 'Camera: frame height to request (0 = the device default).', lo=0,
          hi=8192, unit='px'),
    Param('fps', 0.0, 'Camera: frame rate to request (0 = the device default).', lo=0.0,
          hi=1000.0, unit='Hz'),
    Param('rate_hz', 0.0, "File or folder: publishing rate; 0 = the video's own frame "
          'rate (a folder: 30 Hz).', lo=0.0, hi=1000.0, unit='Hz'),
    Param('loop', False, 'File or folder: start again at the end (else stop there).'),
    Param('encoding', 'mono8', 'Encoding of camera/image_raw (the cues use gray).',
          choices=('mono8', 'bgr8')),
    Param('frame_id', 'camera', 'header.frame_id of the frames.'),
    Param('reconnect_max_interval', 5.0, 'Camera: upper bound of the backoff between tries '
          'to open a missing or unplugged device.', lo=0.1, hi=600.0, unit='s'),
    Param('wait_for_subscriber', True, 'File or folder: hold the first frame until '
          'camera/image_raw has a subscriber, so a replay is whole (a camera never '
          'waits).'),
    Param('wait_for_subscriber_timeout', 10.0, 'File or folder: start anyway after this '
          'long without a subscriber, and say so; 0 = wait for ever.', lo=0.0, hi=3600.0,
          unit='s'),
)


class _Nodes(Mapping):
    """Every node's rows by node name; the rudder_controller's from the registry as it is."""

    _TABLES = {
        'camera_source': lambda: CAMERA_SOURCE,
        'texton_entropy': lambda: TEXTON_ENTROPY,
        'optic_flow': lambda: OPTIC_FLOW,
        'rudder_controller': rudder_controller,
        'mavlink_bridge': lambda: MAVLINK_BRIDGE,
        'delfly_sim': lambda: DELFLY_SIM,
    }

    def __getitem__(self, node):
        return self._TABLES[node]()

    def __iter__(self):
        return iter(self._TABLES)

    def __len__(self):
        return len(self._TABLES)


NODES = _Nodes()


def defaults(node):
    """Return {name: default} for one node."""
    return {p.name: p.default for p in NODES[node]}


def spec(node, name):
    """Return the Param of ``node`` called ``name``."""
    for p in NODES[node]:
        if p.name == name:
            return p
    raise KeyError(f'{node} has no parameter {name!r}')
