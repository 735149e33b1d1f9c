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
The software-in-the-loop DelFly simulator.

Rooms (:mod:`.world`, :mod:`.generator`, :mod:`.geometry`, :mod:`.textures`), the camera
and its degradation (:mod:`.camera`, :mod:`.lighting`), the vehicle (:mod:`.vehicle`) and
its end of MAVLink (:mod:`.mav_vehicle`), the in-process flight (:mod:`.lockstep`) and its
measures (:mod:`.metrics`), labelled approaches (:mod:`.approach`, :mod:`.sequences`), the
simulation's composition (:mod:`.system`) and the delfly_sim node's rows (:mod:`.rows`).

May import every core (``base``, ``vision``, ``cues``, ``topics``, ``link``, ``control``),
``system`` and ``evaluation``; no ground-station node or launch file imports it. No rclpy.
"""
