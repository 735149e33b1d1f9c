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
Small plumbing, below everything.

Parameter rows (:mod:`.spec`) and the index of every
node's rows (:mod:`.params`), config dataclasses from parameters (:mod:`.configs`),
plug-in registries (:mod:`.plugins`), capped and atomic JSON files (:mod:`.jsonfiles`),
rosbag2 bags (:mod:`.bagfiles`), the config folder (:mod:`.paths`), rate gates and
deadlines (:mod:`.timing`) and stop signals (:mod:`.interrupts`).

Imports nothing else of the package. No rclpy.
"""
