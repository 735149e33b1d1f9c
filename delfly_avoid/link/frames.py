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
The rudder command as MAVLink's numbers.

A PWM pulse, the 18 RC override channels, the MANUAL_CONTROL axes. Plain functions, no
pymavlink, no rclpy.
"""

UINT16_MAX = 65535
INT16_MAX = 32767
RC_CHANNELS = 18


def command_to_pwm(command, center=1500, half_range=500, reverse=False):
    """
    Map a rudder command in [-1, 1] (clamped) to a PWM pulse width in us.

    Parameters
    ----------
    command : float
        The rudder command, positive to the left (REP 103); clamped to [-1, 1].
    center, half_range : int
        PWM for command 0, and the change for +-1 (us).
    reverse : bool
        Reverse the direction.

    Returns
    -------
    int
        The pulse width (us).

    """
    c = max(-1.0, min(1.0, float(command)))
    if reverse:
        c = -c
    return int(round(center + c * half_range))


def rc_override_channels(channel, pwm):
    """
    Return the 18 channel values: ``pwm`` on ``channel``, UINT16_MAX (ignore) elsewhere.

    Parameters
    ----------
    channel : int
        The rudder's RC channel, 1-18.
    pwm : int
        Its pulse width (us).

    Returns
    -------
    list of int
        The 18 channel values.

    """
    values = [UINT16_MAX] * RC_CHANNELS
    values[channel - 1] = int(pwm)
    return values


def rc_release_channels(channel):
    """
    Return the 18 values that hand ``channel`` back to the RC radio, ignoring the rest.

    Parameters
    ----------
    channel : int
        The rudder's RC channel, 1-18.

    Returns
    -------
    list of int
        The 18 channel values.

    """
    return rc_override_channels(channel, 0 if channel <= 8 else UINT16_MAX - 1)


def manual_control_axes(command):
    """
    Return MANUAL_CONTROL (x, y, z, r): r = command x 1000, the other axes invalid.

    Parameters
    ----------
    command : float
        The rudder command in [-1, 1] (positive = left).

    Returns
    -------
    tuple of int
        (x, y, z, r).

    """
    c = max(-1.0, min(1.0, float(command)))
    return INT16_MAX, INT16_MAX, INT16_MAX, int(round(c * 1000))
