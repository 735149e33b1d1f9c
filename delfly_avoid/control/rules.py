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
Fig. 6's detection rule and yaw gate, for every policy that detects as the paper does.

(0 <= tau_OF < tau_max and sigma_OF < tau_sigma_max) or TMG < entropy_threshold, on a
:class:`Rule` of thresholds with the cues in use; a detection starts a turn only while
|yaw rate| is below the gate. The paper policy (:mod:`.paper`) and the adaptive one
(:mod:`.adaptive`, on thresholds of its own) both import it from here. No rclpy.
"""

from dataclasses import dataclass
import math


@dataclass(frozen=True)
class Rule:
    """Fig. 6's detection rule and yaw gate on one set of thresholds, with the cues in use."""

    tau_max: float
    tau_sigma_max: float
    entropy_threshold: float
    yaw_rate_gate_deg_s: float
    use_optic_flow: bool = True
    use_appearance: bool = True

    @classmethod
    def of(cls, control, thresholds):
        """
        Return the rule of a policy's ``thresholds`` under the controller's cues.

        Parameters
        ----------
        control : ControlConfig
            The controller's config (which cues are on).
        thresholds : object
            A policy's config with tau_max, tau_sigma_max (s), entropy_threshold (bit) and
            yaw_rate_gate_deg_s (deg/s).

        Returns
        -------
        Rule
            The rule.

        """
        return cls(thresholds.tau_max, thresholds.tau_sigma_max, thresholds.entropy_threshold,
                   thresholds.yaw_rate_gate_deg_s, control.use_optic_flow,
                   control.use_appearance)


def detect(rule, tau, tau_sigma, entropy):
    """
    Return the cues whose condition holds (NaN never holds).

    Parameters
    ----------
    rule : Rule
        Thresholds and the cues in use.
    tau, tau_sigma : float
        tau_OF and sigma_OF of the image (s).
    entropy : float
        TMG of the image (bit).

    Returns
    -------
    list of str
        'optic_flow' and/or 'appearance'.

    """
    fired = []
    if rule.use_optic_flow and tau >= 0 and tau < rule.tau_max and \
            tau_sigma < rule.tau_sigma_max:
        fired.append('optic_flow')      # comparisons with NaN are False
    if rule.use_appearance and entropy < rule.entropy_threshold:
        fired.append('appearance')
    return fired


def gate_blocks(rule, yaw_rate):
    """
    Return True when |yaw rate| (rad/s) is at or above the gate (unknown never blocks).

    Parameters
    ----------
    rule : Rule
        The rule (its gate in rad/s).
    yaw_rate : float
        The image's yaw rate (rad/s; NaN = unknown).

    Returns
    -------
    bool
        Whether the gate keeps a detection from starting a turn.

    """
    return math.isfinite(yaw_rate) and abs(math.degrees(yaw_rate)) >= rule.yaw_rate_gate_deg_s
