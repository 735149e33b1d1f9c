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
The rudder_controller's parameter rows: the shared ones, ``controller``, every policy's.

The shared rows' defaults are ``ControlConfig``'s; each policy's rows live in its own
module and come here from the policy registry, under the policy's name. No rclpy.
"""

from . import registry
from .config import ControlConfig
from ..base.configs import field_default
from ..base.spec import Param, prefixed, RATE


def _default(name):
    return field_default(ControlConfig, name)


# what the synchroniser and every policy share; then ``controller`` and each policy's rows
SHARED = (
    Param('use_optic_flow', _default('use_optic_flow'),
          'Use the optic-flow rule (tau_OF and sigma_OF).'),
    Param('use_appearance', _default('use_appearance'),
          'Use the appearance-variation rule (TMG entropy).'),
    Param('rate_hz', 10.0, 'Least rate of rudder/command while the inputs are fresh: the '
          'last command is repeated when none went out for 1 / rate_hz. A command goes out '
          'at once for every image decided and on every change.',
          **RATE),
    Param('input_timeout', _default('input_timeout'),
          'Inputs older than this are stale: commands stop so the '
          'bridge hands the rudder back to the pilot.', lo=0.01, hi=60.0, unit='s'),
    Param('appearance_rate_hz', _default('appearance_rate_hz'),
          "texton_entropy's rate_hz, for runs that must not depend on message order (the "
          "lock-step simulator, replay): the decision of an image waits for that image's own "
          'entropy when texton_entropy processes it (the same rate gate on the same stamps). '
          '0 = decide at once on the entropy in hand (real time).', lo=0.0, hi=1000.0,
          unit='Hz'),
    Param('fov_horizontal_deg', _default('fov_horizontal_deg'),
          "The camera's horizontal field of view, as optic_flow's fov_horizontal_deg: the "
          'bearings the image halves look along (the heading memory keeps them there).',
          lo=1.0, hi=179.0, unit='deg'),
)


def rows():
    """Return the rudder_controller's rows: shared, ``controller``, every policy's."""
    policies = registry.POLICIES
    choice = Param('controller', _default('controller'), 'The avoidance policy: ' + '; '.join(
        f'{name} = {p.summary}' for name, p in policies.items()) + '.',
        choices=tuple(policies))
    rows = SHARED + (choice,)
    for name, p in policies.items():
        rows += prefixed(name, p.rows())
    return rows
