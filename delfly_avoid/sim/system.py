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
The simulation's composition, once: the recorder, the pipeline and the simulated DelFly.

Which executables make a simulated flight (:func:`simulation`), the launch arguments of
``launch/sim.launch.py`` with their defaults (the in-process flight's own,
:class:`~delfly_avoid.sim.lockstep.FlightConfig`), and the extra parameters of a
lock-step flight (:data:`LOCKSTEP`, :func:`lockstep`). ``launch/sim.launch.py`` is a thin
loop over :func:`simulation`; the demo runner (``tools/demo.py``) and the closed-loop
tests start the same list as processes. The ground station's part is
:mod:`delfly_avoid.system`. No rclpy, no launch.
"""

from .lockstep import FlightConfig
from ..control.config import CUES
from ..link.mavlink import loopback
from ..system import NodeSpec
from ..vision.textons import TextonConfig

# what delfly_sim logs, which the demo runner and the tests wait for, and its clock
FIRST_FRAME = 'first camera frame published'
FLIGHT_OVER = 'flight over: stop_after reached'
RUDDER_FROM = 'the rudder is now with the'
LOCKSTEP_EPOCH = 1.0       # s: sim time of the first lock-step frame (0 means "unset")

SIM_OVERLAY_RATE_HZ = 10.0     # Hz: the simulation's optic_flow/overlay (and its video)

# launch argument -> (default, description), as system.GROUND_STATION_ARGUMENTS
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


def udp_connections(port):
    """Return the launch arguments of a MAVLink link on 127.0.0.1:port (bridge, vehicle)."""
    return {'bridge_connection': loopback('udpout', port),
            'vehicle_connection': loopback('udpin', port)}
