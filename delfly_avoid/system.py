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
The ground station's composition, once: which executables, their parameters and arguments.

:class:`NodeSpec` describes one executable; :func:`ground_station` lists the ground
station's, with the launch arguments they take and their remappings, and :func:`resolve`
gives a node's parameters for concrete argument values. ``launch/ground_station.launch.py``
is a thin loop over :func:`ground_station`. The simulation's composition, which adds the
simulated DelFly, is :mod:`delfly_avoid.sim.system`: nothing here loads the simulator.
No rclpy, no launch.
"""

from dataclasses import dataclass, field

from .control.config import CUES
from .link.mavlink import loopback
from .topics import CAMERA
from .vision.lens import LENSES

PACKAGE = 'delfly_avoid'


@dataclass(frozen=True)
class NodeSpec:
    """One executable of the system."""

    executable: str
    parameters: dict = field(default_factory=dict)          # fixed values
    launch_parameters: dict = field(default_factory=dict)   # parameter -> launch argument
    remappings: tuple = ()                                  # (from, to)
    launch_remappings: tuple = ()                           # (from, launch argument)
    cues: tuple = ()            # the cue selections under which it runs (empty: always)
    enabled_by: str = ''        # a launch argument: runs only when it is not empty

    @property
    def name(self):
        """Return the node's name, which is its executable's."""
        return self.executable


# launch argument -> (default, description); a default of None is filled in by the launch
# file (the installed params file)
GROUND_STATION_ARGUMENTS = {
    'namespace': ('', 'Namespace of the vehicle, e.g. delfly: moves every topic and node.'),
    'params_file': (None, 'Params file with every node section (default: the installed '
                    'config/delfly_avoid.yaml).'),
    'connection': (loopback('udpout'), 'MAVLink connection of the ground-station '
                   'radio, e.g. /dev/ttyUSB0.'),
    'baudrate': ('57600', 'Serial baud rate of the radio.'),
    'use_sim_time': ('false', 'Run on /clock (bag replay with --clock).'),
    'camera_topic': (CAMERA, 'The camera image topic the cues subscribe to.'),
    'image_transport': ('raw', 'raw: the cues read camera_topic (sensor_msgs/Image); '
                        'compressed: they read compressed_topic (sensor_msgs/CompressedImage, '
                        "JPEG or PNG, image_transport's compressed plugin)."),
    'compressed_topic': (CAMERA + '/compressed', 'The compressed camera topic the cues read '
                         'with image_transport:=compressed.'),
    'camera': ('', 'camera_source: a camera (0, /dev/video0), a video file or an image '
               'folder, published on camera_topic; empty = none (use your own driver).'),
    'respawn': ('true', 'Start a node again RESPAWN_DELAY_S (1 s) after it died; Ctrl-C '
                'stops every node for good.'),
}
# s: how long launch waits before it starts a node that died again (respawn:=true)
RESPAWN_DELAY_S = 1.0


def ground_station():
    """Return the ground station: camera_source (when asked for) and the four nodes."""
    sim_time = {'use_sim_time': 'use_sim_time'}
    camera = ((CAMERA, 'camera_topic'),)
    cue = {**sim_time, 'image_transport': 'image_transport'}
    cue_camera = camera + ((CAMERA + '/compressed', 'compressed_topic'),)
    return [
        NodeSpec('camera_source', launch_parameters={**sim_time, 'source': 'camera'},
                 launch_remappings=camera, enabled_by='camera'),
        NodeSpec('texton_entropy', launch_parameters=cue, launch_remappings=cue_camera),
        NodeSpec('optic_flow', launch_parameters=cue, launch_remappings=cue_camera),
        NodeSpec('rudder_controller', launch_parameters=sim_time),
        NodeSpec('mavlink_bridge', launch_parameters={**sim_time, 'connection': 'connection',
                                                      'baudrate': 'baudrate'}),
    ]


# the parameters a lens sets, per node (lens.LENSES; config/lens/<lens>.yaml)
LENS_PARAMETERS = {'delfly_sim': ('fov_horizontal_deg', 'lens_model'),
                   'optic_flow': ('fov_horizontal_deg', 'lens_model', 'tau_fov_deg'),
                   'rudder_controller': ('fov_horizontal_deg',),
                   'texton_entropy': ('fov_horizontal_deg',)}


def runs(spec, cues):
    """Return whether a node of the simulation runs under a cue selection."""
    return not spec.cues or cues in spec.cues


def lens_parameters(executable, lens):
    """Return the parameters of a node that a lens of lens.LENSES sets (the same lens)."""
    values = LENSES[lens]
    return {k: values[k] for k in LENS_PARAMETERS.get(executable, ()) if k in values}


def resolve(spec, arguments, cues=None):
    """
    Return the parameters of a node for concrete launch-argument values (the demo, tests).

    ``arguments`` maps launch argument -> value; the cue selection adds the controller's
    use_* parameters.
    """
    params = dict(spec.parameters)
    params.update({p: arguments[a] for p, a in spec.launch_parameters.items()
                   if a in arguments})
    if spec.executable == 'rudder_controller' and cues is not None and CUES.get(cues):
        params.update(CUES[cues])
    if 'lens' in arguments:
        params.update(lens_parameters(spec.executable, arguments['lens']))
    return params
