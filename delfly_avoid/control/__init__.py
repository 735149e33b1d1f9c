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
Rudder control: when to decide (:mod:`.sync`) apart from what to decide (the policies).

* :mod:`.sync`: which image is decided, and when (stamps, staleness, lock-step waits);
* :mod:`.paper`: the paper's fig. 6 policy, exactly;
* :mod:`.adaptive`: the policy beyond it (side, length, gate);
* :mod:`.controller`: :class:`RudderController`, the two put together;
* :mod:`.config`: :class:`ControlConfig`, the thresholds and the turns of both.

No rclpy.
"""

from .adaptive import AdaptivePolicy, nearness
from .config import (ADAPTIVE, AdaptiveConfig, check_turn_sequence, ControlConfig, CONTROLLERS,
                     DIRECTIONS, TIME_EPS, TURN_MAX_STEP_S, TURN_MAX_STEPS)
from .controller import POLICIES, RudderController
from .decisions import CUES, Decision, direction_of, Event, Image
from .paper import detect, gate_blocks, PaperPolicy, turn_command
from .sync import ImageSync

__all__ = ['ADAPTIVE', 'AdaptiveConfig', 'AdaptivePolicy', 'check_turn_sequence',
           'CONTROLLERS', 'ControlConfig', 'CUES', 'Decision', 'detect', 'DIRECTIONS',
           'direction_of', 'Event', 'gate_blocks', 'Image', 'ImageSync', 'nearness',
           'PaperPolicy', 'POLICIES', 'RudderController', 'TIME_EPS', 'turn_command',
           'TURN_MAX_STEP_S', 'TURN_MAX_STEPS']
