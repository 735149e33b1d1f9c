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
* :mod:`.policy`: what a policy is (the :class:`Policy` protocol, its :class:`Plugin`);
* :mod:`.registry`: the policies ``controller`` chooses from, one line each;
* :mod:`.rules`: fig. 6's detection rule and yaw gate, which both policies detect with;
* :mod:`.paper`: the paper's fig. 6 policy, exactly (and the paper's literal values);
* :mod:`.adaptive`: the policy beyond it (side, length, gate): its turn's state machine;
  its config and rows in :mod:`.adaptive_config`, its tuner space and ablation in
  :mod:`.adaptive_search`;
* :mod:`.sides`: the adaptive turn's side rules, as plug-ins (a protocol and a registry);
* :mod:`.detections`: the adaptive policy's extra detections, as plug-ins (the same);
* :mod:`.halves`: what the image halves say, and the side they give where no rule chooses;
* :mod:`.memory`: what the image halves saw at each heading (the adaptive side);
* :mod:`.controller`: :class:`RudderController`, the synchroniser and a policy together;
* :mod:`.config`: :class:`ControlConfig`, the shared settings and every policy's config.

May import ``base``, ``vision`` and ``cues``. No rclpy.
"""

from .adaptive import AdaptiveConfig, AdaptivePolicy, DIRECTIONS
from .config import ControlConfig
from .controller import RudderController
from .decisions import Decision, direction_of, Event, Image, REPORTED
from .detections import (Detection, DETECTIONS, register_detection,
                         unregister_detection)
from .memory import HeadingMemory, nearness
from .paper import check_turn_sequence, LITERAL, PaperConfig, PaperPolicy, turn_command
from .policy import (HALF_CUES, Plugin, Policy, PolicyBase, Range, STRAIGHT, TIME_EPS,
                     TURN_MAX_STEP_S, TURN_MAX_STEPS, TURNING)
from .registry import DEFAULT, POLICIES, register, unregister
from .rules import detect, gate_blocks, Rule
from .sides import register_side_rule, SIDE_RULES, SideRule, unregister_side_rule
from .sync import ImageSync

__all__ = ['AdaptiveConfig', 'AdaptivePolicy', 'check_turn_sequence', 'ControlConfig',
           'Decision', 'DEFAULT', 'detect', 'Detection', 'DETECTIONS', 'DIRECTIONS',
           'direction_of', 'Event', 'register_detection', 'unregister_detection',
           'gate_blocks', 'HALF_CUES', 'HeadingMemory', 'Image', 'ImageSync', 'LITERAL',
           'nearness', 'PaperConfig', 'PaperPolicy', 'Plugin', 'Policy', 'PolicyBase', 'POLICIES',
           'Range', 'register', 'register_side_rule', 'REPORTED', 'Rule', 'RudderController',
           'SIDE_RULES', 'SideRule', 'STRAIGHT', 'TIME_EPS', 'turn_command', 'TURN_MAX_STEP_S',
           'TURN_MAX_STEPS', 'TURNING', 'unregister', 'unregister_side_rule']
