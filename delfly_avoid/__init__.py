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
delfly_avoid: appearance-variation and optic-flow obstacle avoidance for the DelFly II.

The package's parts by role, each below the ones that may import it (:data:`LAYERS`;
``test/test_layers.py`` checks every import against it, and docs/design.md shows it):
``base`` (plumbing), ``vision``, ``cues`` and ``topics`` (what the camera gives), ``link``
(MAVLink), ``control`` (the policies), ``system`` (the ground station's composition),
``evaluation`` (labelled sequences), ``sim`` (the simulator), ``runs`` (the flight
library), ``nodes`` (the rclpy shells) and ``tools`` (the commands). Only ``nodes`` imports
rclpy.
"""

# part -> (what it is, the parts it may import besides itself); ``nodes.delfly_sim``, the
# simulator's node, may also import ``sim``, and ``launch/sim.launch.py`` ``sim.system``
LAYERS = {
    'base': ('plumbing: parameter rows, configs, plug-ins, files, timing, signals', ()),
    'vision': ('the camera cues: textons, optic flow, lens, images, overlay, capture',
               ('base', 'cues')),
    'cues': ('the table of cues (vision.lens and texton_columns for the columns)', ('vision',)),
    'topics': ('the topic names, from the cue table', ('cues',)),
    'link': ('command -> MAVLink frames, heartbeat, release, signing', ('base',)),
    'control': ('the synchroniser and the policies', ('base', 'vision', 'cues')),
    'system': ("the ground station's composition",
               ('base', 'vision', 'cues', 'topics', 'link', 'control')),
    'evaluation': ("the paper's evaluation on labelled sequences",
                   ('base', 'vision', 'cues', 'topics', 'control')),
    'sim': ('the simulator: rooms, camera, vehicle, the in-process flight',
            ('base', 'vision', 'cues', 'topics', 'link', 'control', 'system',
             'evaluation')),
    'runs': ('the flight library: jobs, processes, Dask',
             ('base', 'vision', 'cues', 'topics', 'link', 'control', 'system',
              'evaluation', 'sim')),
    'nodes': ('one thin rclpy shell per executable',
              ('base', 'vision', 'cues', 'topics', 'link', 'control', 'system')),
    'tools': ('the command-line tools and benchmarks',
              ('base', 'vision', 'cues', 'topics', 'link', 'control', 'system',
               'evaluation', 'sim', 'runs', 'nodes')),
}
