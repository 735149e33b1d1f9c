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
The system's composition, once: the ground station and the simulation.

Which executables make each, with their parameters, the launch arguments they take and
their remappings.

``launch/ground_station.launch.py`` and ``launch/sim.launch.py`` are thin loops over
:func:`ground_station` and :func:`simulation`; the demo runner (``tools/demo.py``) and the
closed-loop tests start the same list as processes. No rclpy, no launch.
"""

from dataclasses import dataclass, field

from .control.config import cue_selection, CUES, OLD_CUES  # noqa: F401 (system.CUES ...)
from .link.mavlink import loopback
from .sim.lockstep import FlightConfig
from .topics import CAMERA
from .vision.lens import LENSES
from .vision.textons import TextonConfig

PACKAGE = 'delfly_avoid'

# the cue selections (CUES, OLD_CUES, cue_selection) are the controller's: control/config.py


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


SIM_OVERLAY_RATE_HZ = 10.0     # Hz: the simulation's optic_flow/overlay (and its video)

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
    'camera': ('', 'camera_source: a camera (0, /dev/video0), a video file or an image '
               'folder, published on camera_topic; empty = none (use your own driver).'),
}

SIM_ARGUMENTS = {
    'namespace': ('', 'Namespace of the vehicle.'),
    'params_file': (None, 'Params file (default: the installed config/delfly_avoid.yaml).'),
    'room': (FlightConfig.room, 'Built-in room (office, plain, bookshelf) or a room file.'),
    'seed': (str(FlightConfig.seed), 'Random seed of the flight.'),
    'duration': (str(FlightConfig.duration), 'Seconds after which the launch shuts down.'),
    'degradation': (str(FlightConfig.degradation), 'DelFly image degradation (0 = clean).'),
    'cues': ('both', 'The cues the controller flies with: both, optic_flow, appearance or '
             'none (no controller: the rudder stays with the pilot).'),
    'output': ('demo_output/bag', 'The recorded rosbag2 bag (a new folder).'),
    'bridge_connection': (loopback('udpout'), 'MAVLink: the bridge end (loopback).'),
    'vehicle_connection': (loopback('udpin'), 'MAVLink: the simulated vehicle end.'),
    'lens': ('delfly', "The camera's lens, for the simulator, optic_flow and the controller "
             '(config/lens/<lens>.yaml): delfly (the 61.3 deg pinhole) or wide (120 deg, '
             'equidistant).'),
    'lockstep': ('false', 'true: sim time, lock-step (config/lockstep/true.yaml): delfly_sim '
                 'publishes /clock and waits for the answer to every frame; a seed gives the '
                 'same flight every time, as fast as the pipeline answers.'),
    'stop_after': ('0.0', 'Sim seconds after which delfly_sim stops (0 = never); with '
                   'lockstep, the flight ends there and the launch still ends at duration.'),
}

# the fixed parameters of a lock-step flight, per node ('/**' = every node); the launch
# file reads them from config/lockstep/true.yaml (written from here by write_config), the
# demo from :func:`lockstep`
LOCKSTEP = {
    '/**': {'use_sim_time': True},
    'delfly_sim': {'lockstep': True, 'start_delay': 0.0, 'truth_subscribers': 1},
    'rudder_controller': {'appearance_rate_hz': TextonConfig.rate_hz},   # texton_entropy's
}


def ground_station():
    """Return the ground station: camera_source (when asked for) and the four nodes."""
    sim_time = {'use_sim_time': 'use_sim_time'}
    camera = ((CAMERA, 'camera_topic'),)
    return [
        NodeSpec('camera_source', launch_parameters={**sim_time, 'source': 'camera'},
                 launch_remappings=camera, enabled_by='camera'),
        NodeSpec('texton_entropy', launch_parameters=sim_time, launch_remappings=camera),
        NodeSpec('optic_flow', launch_parameters=sim_time, launch_remappings=camera),
        NodeSpec('rudder_controller', launch_parameters=sim_time),
        NodeSpec('mavlink_bridge', launch_parameters={**sim_time, 'connection': 'connection',
                                                      'baudrate': 'baudrate'}),
    ]


def simulation():
    """
    Return the simulation: the recorder, the pipeline and the simulated DelFly.

    The controller and the bridge run under every cue selection but ``none``; its
    parameters come from :data:`CUES` (the launch file passes them through
    ``config/cues/<cues>.yaml``).
    """
    controlled = tuple(r for r, p in CUES.items() if p is not None)
    return [
        NodeSpec('bag_recorder', launch_parameters={'output': 'output'}),
        NodeSpec('texton_entropy'),
        # the overlay on, so the flight's bag holds what the pilot would have seen
        NodeSpec('optic_flow', parameters={'overlay_rate_hz': SIM_OVERLAY_RATE_HZ}),
        NodeSpec('rudder_controller', cues=controlled),
        NodeSpec('mavlink_bridge', launch_parameters={'connection': 'bridge_connection'},
                 cues=controlled),
        NodeSpec('delfly_sim', parameters={'start_delay': 2.0},
                 launch_parameters={'room': 'room', 'seed': 'seed',
                                    'degradation': 'degradation',
                                    'mavlink_connection': 'vehicle_connection',
                                    'stop_after': 'stop_after'}),
    ]


def lockstep(executable, arguments, cues):
    """
    Return the extra parameters of a node in a lock-step (sim-time) flight.

    delfly_sim becomes the clock and stops after ``duration``; every other node runs on
    /clock; the controller waits for the entropy of the images texton_entropy processes
    (its rate gate), and texton_entropy draws its samples from the flight's seed, so a seed
    gives one flight, the same as the in-process runner's.
    """
    extra = {**LOCKSTEP['/**'], **LOCKSTEP.get(executable, {})}
    if executable == 'delfly_sim':
        extra.update(stop_after=float(arguments['duration']),
                     lockstep_answer='rudder' if CUES.get(cues) is not None else 'optic_flow')
    if executable == 'texton_entropy':
        extra['random_seed'] = int(arguments['seed'])
    return extra


# the parameters a lens sets, per node (lens.LENSES; config/lens/<lens>.yaml)
LENS_PARAMETERS = {'delfly_sim': ('fov_horizontal_deg', 'lens_model'),
                   'optic_flow': ('fov_horizontal_deg', 'lens_model', 'tau_fov_deg'),
                   'rudder_controller': ('fov_horizontal_deg',)}


def lens_parameters(executable, lens):
    """Return the parameters of a node that a lens of lens.LENSES sets (the same lens)."""
    values = LENSES[lens]
    return {k: values[k] for k in LENS_PARAMETERS.get(executable, ()) if k in values}


def runs(spec, cues):
    """Return whether a node of the simulation runs under a cue selection."""
    return not spec.cues or cues in spec.cues


def udp_connections(port):
    """Return the launch arguments of a MAVLink link on 127.0.0.1:port (bridge, vehicle)."""
    return {'bridge_connection': loopback('udpout', port),
            'vehicle_connection': loopback('udpin', port)}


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
