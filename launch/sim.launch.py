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
The simulation: delfly_sim, the four pipeline nodes and bag_recorder.

They talk over MAVLink on 127.0.0.1; the launch shuts down after ``duration`` seconds.

    ros2 launch delfly_avoid sim.launch.py [room:=office] [seed:=1] [duration:=60.0] \
        [degradation:=0.5] [cues:=both|optic_flow|appearance|none] \
        [output:=demo_output/bag] [lockstep:=false|true] [stop_after:=0.0]

A thin loop over delfly_avoid.sim.system.simulation(). Under ``cues:=none`` the controller and
the bridge do not run (the pilot flies straight); the other selections set the controller's
cues through config/cues/<cues>.yaml. ``lockstep:=true`` adds config/lockstep/true.yaml:
delfly_sim becomes the clock and waits for the pipeline's answer to every frame, every
node runs on /clock; with ``stop_after:=60.0`` the flight ends after 60 s of sim time.
Written for the public API of Jazzy's first launch and launch_ros releases (3.4.x,
0.26.x): every substitution list is flat (text and substitutions).
"""

import os

from ament_index_python.packages import get_package_share_directory
from delfly_avoid import system
from delfly_avoid.sim import system as sim_system
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, Shutdown, TimerAction
from launch.conditions import UnlessCondition
from launch.substitutions import EqualsSubstitution, LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Declare the launch arguments, the nodes and the end of the flight."""
    share = get_package_share_directory(system.PACKAGE)
    defaults = {'params_file': os.path.join(share, 'config', 'delfly_avoid.yaml')}
    arguments = [
        DeclareLaunchArgument(name, default_value=defaults.get(name, default),
                              description=description)
        for name, (default, description) in sim_system.SIM_ARGUMENTS.items()
    ]
    cues = LaunchConfiguration('cues')
    # a parameter file as a flat list of text and substitutions, joined end to end: what
    # Jazzy's first launch release (3.4) takes (no list nested in a substitution list)
    cues_file = [os.path.join(share, 'config', 'cues', ''), cues, '.yaml']
    lens_file = [os.path.join(share, 'config', 'lens', ''), LaunchConfiguration('lens'),
                 '.yaml']
    lockstep_file = [os.path.join(share, 'config', 'lockstep', ''),
                     LaunchConfiguration('lockstep'), '.yaml']
    nodes = [
        Node(
            package=system.PACKAGE,
            executable=spec.executable,
            name=spec.name,
            namespace=LaunchConfiguration('namespace'),
            parameters=[
                LaunchConfiguration('params_file'),
                cues_file,
                lens_file,
                spec.parameters,
                lockstep_file,
                {p: LaunchConfiguration(a) for p, a in spec.launch_parameters.items()},
            ],
            remappings=list(spec.remappings),
            condition=UnlessCondition(EqualsSubstitution(cues, 'none')) if spec.cues
            else None,
            output='screen',
        )
        for spec in sim_system.simulation()
    ]
    end = TimerAction(period=LaunchConfiguration('duration'),
                      actions=[Shutdown(reason='the flight lasted its duration')])
    return LaunchDescription(arguments + nodes + [end])
