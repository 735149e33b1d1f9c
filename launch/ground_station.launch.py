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
The ground station: texton_entropy, optic_flow, rudder_controller and mavlink_bridge.

    ros2 launch delfly_avoid ground_station.launch.py namespace:=delfly \
        connection:=/dev/ttyUSB0 [baudrate:=57600] [camera:=/dev/video0] \
        [camera_topic:=/camera/image_raw] [params_file:=my.yaml] [use_sim_time:=true] \
        [image_transport:=compressed] [compressed_topic:=/camera/image_raw/compressed] \
        [respawn:=false]

With ``camera:=`` a camera, video file or image folder, camera_source publishes it on
``camera_topic``; empty (the default) starts none, for a camera driver of your own.
``image_transport:=compressed`` makes the cues read the JPEG or PNG stream on
``compressed_topic`` instead (a driver behind image_transport, a bag of one). A node
that dies is started again 1 s later (``respawn:=false``: not). A
thin loop over delfly_avoid.system.ground_station(), which says which nodes run with
which launch arguments and remappings. Written for the public API of Jazzy's first launch
and launch_ros releases (3.4.x, 0.26.x): every substitution list is flat.
"""

import os

from ament_index_python.packages import get_package_share_directory
from delfly_avoid import system
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import UnlessCondition
from launch.substitutions import EqualsSubstitution, LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Declare the launch arguments and the four nodes."""
    share = get_package_share_directory(system.PACKAGE)
    defaults = {'params_file': os.path.join(share, 'config', 'delfly_avoid.yaml')}
    arguments = [
        DeclareLaunchArgument(name, default_value=defaults.get(name, default),
                              description=description)
        for name, (default, description) in system.GROUND_STATION_ARGUMENTS.items()
    ]
    nodes = [
        Node(
            package=system.PACKAGE,
            executable=spec.executable,
            name=spec.name,
            namespace=LaunchConfiguration('namespace'),
            parameters=[
                LaunchConfiguration('params_file'),
                spec.parameters,
                {p: LaunchConfiguration(a) for p, a in spec.launch_parameters.items()},
            ],
            remappings=list(spec.remappings) + [
                (source, LaunchConfiguration(a)) for source, a in spec.launch_remappings],
            # camera_source runs only when `camera` names a source
            condition=UnlessCondition(EqualsSubstitution(
                LaunchConfiguration(spec.enabled_by), '')) if spec.enabled_by else None,
            output='screen',
            # a node that dies (a crash, kill -9) is started again; its rudder went back
            # to the pilot meanwhile (the bridge's timeout, or the vehicle's)
            respawn=LaunchConfiguration('respawn'),
            respawn_delay=system.RESPAWN_DELAY_S,
        )
        for spec in system.ground_station()
    ]
    return LaunchDescription(arguments + nodes)
