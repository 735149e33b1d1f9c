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
What the camera gives, without rclpy.

The appearance cue (:mod:`.textons`; the dictionary's
training apart in :mod:`.som`), the optic flow (:mod:`.optic_flow`, its field geometry in
:mod:`.flow_geometry`), the camera's lens (:mod:`.lens`), image messages and arrays
(:mod:`.images`, the only place that knows encodings), what the pilot sees
(:mod:`.overlay`) and camera, video and folder sources (:mod:`.capture`).

May import ``base`` and the cue table (``cues``); never ``control``, ``sim`` or above.
"""
