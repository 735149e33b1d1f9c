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

"""Build script for the delfly_avoid ament_python package."""
from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'delfly_avoid'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'config'),
         [f for f in glob('config/*') if os.path.isfile(f)]),
        (os.path.join('share', package_name, 'config', 'rooms'), glob('config/rooms/*.json')),
        (os.path.join('share', package_name, 'config', 'cues'), glob('config/cues/*.yaml')),
        (os.path.join('share', package_name, 'config', 'lens'), glob('config/lens/*.yaml')),
        (os.path.join('share', package_name, 'config', 'lockstep'),
         glob('config/lockstep/*.yaml')),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        # layouts for RViz 2 and Foxglove (docs/nodes.md, "What the pilot sees")
        (os.path.join('share', package_name, 'config', 'rviz'), glob('config/rviz/*.rviz')),
        (os.path.join('share', package_name, 'config', 'foxglove'),
         glob('config/foxglove/*.json')),
    ],
    install_requires=['setuptools'],
    # closed-loop tuning (tune_controller) only: no rosdep key exists for these, so they
    # are an extra and never a package.xml dependency; the flight nodes never import them
    extras_require={'tune': ['optuna>=4', 'dask>=2024.1', 'distributed>=2024.1']},
    zip_safe=True,
    maintainer='delfly_avoid developers',
    maintainer_email='delfly-avoid@example.com',
    description='Appearance-variation and optic-flow obstacle avoidance for the DelFly II',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'camera_source = delfly_avoid.nodes.camera_source:main',
            'texton_entropy = delfly_avoid.nodes.texton_entropy:main',
            'optic_flow = delfly_avoid.nodes.optic_flow:main',
            'rudder_controller = delfly_avoid.nodes.rudder_controller:main',
            'mavlink_bridge = delfly_avoid.nodes.mavlink_bridge:main',
            'delfly_sim = delfly_avoid.nodes.delfly_sim:main',
            'bag_recorder = delfly_avoid.nodes.bag_recorder:main',
            # the user tools, as `ros2 run delfly_avoid TOOL`
            'demo = delfly_avoid.tools.demo:main',
            'batch = delfly_avoid.tools.batch:main',
            'ablation = delfly_avoid.tools.ablation:main',
            'flight_analysis = delfly_avoid.tools.flight_analysis:main',
            'learn_textons = delfly_avoid.tools.learn_textons:main',
            'evaluate_cues = delfly_avoid.tools.evaluate_cues:main',
            'tune_controller = delfly_avoid.tools.tune_controller:main',
            'generate_rooms = delfly_avoid.tools.generate_rooms:main',
            'train_detector = delfly_avoid.tools.train_detector:main',
        ],
    },
)
