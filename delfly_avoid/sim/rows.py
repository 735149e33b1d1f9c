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
delfly_sim's parameter rows: the vehicle's and the flight's defaults, the node's own.

The simulator owns them, so that no ground-station node loads the simulator to read its
parameters (``delfly_avoid.base.params`` indexes every node's rows by module). No rclpy.
"""

from . import mav_vehicle
from .lockstep import FlightConfig
from .vehicle import VehicleConfig
from ..base.configs import field_default
from ..base.spec import Param, RATE
from ..link.mavlink import loopback
from ..vision.lens import FOV_HORIZONTAL_DEG, Lens


def _vehicle(name):
    return field_default(VehicleConfig, name)


def _flight(name):
    return field_default(FlightConfig, name)


# delfly_sim's parameters (delfly_avoid.base.params indexes them)
PARAMS = (
    Param('room', _flight('room'), 'Built-in room name or path of a room JSON file.'),
    Param('speed', _vehicle('speed'),
          'Forward speed of the DelFly (indoor cruise ~0.5-1 m/s).', lo=0.0,
          hi=10.0, unit='m/s'),
    Param('camera_rate_hz', _flight('fps'), 'Camera frame rate.', **RATE),
    Param('fov_horizontal_deg', FOV_HORIZONTAL_DEG, "The camera's horizontal field of view, "
          "as optic_flow's (the sim launch file's lens:=wide sets 120 for all three nodes).",
          lo=1.0, hi=179.0, unit='deg'),
    Param('lens_model', 'pinhole', "The camera's projection, as optic_flow's lens_model: "
          'pinhole (the DelFly) or equidistant (a wide-angle lens, its radial distortion '
          'rendered). A field of view the model cannot have is refused.',
          choices=Lens.MODELS),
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
    Param('mavlink_connection', loopback('udpin'), 'Vehicle end of the MAVLink link '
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
