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
The vehicle end of the MAVLink link (pymavlink, 127.0.0.1), as the DelFly's autopilot.

It sends HEARTBEAT as an aircraft (system 1), accepts RC_CHANNELS_OVERRIDE and
MANUAL_CONTROL only from the GCS system (255) addressed to it, honours the release
value, and falls back to the pilot (rudder 0: flying straight) when overrides stop.
"""

import time

from ..link.mavlink import command_to_pwm, loopback, mavutil_v2

UINT16_MAX = 65535


def check_connection(value):
    """Return None when ``value`` is a vehicle end we open (udpin on loopback), else why."""
    if value.startswith(('udpin:127.0.0.1:', 'udpin:localhost:')):
        return None
    return 'the simulated vehicle listens on udpin:127.0.0.1:PORT only'


def pwm_to_command(pwm, center=1500, half_range=500):
    """Return the rudder command of an RC override's pulse width (us)."""
    return (pwm - center) / half_range


def over_the_radio(command, center=1500, half_range=500):
    """
    Return the command the vehicle flies for a ground-station command sent as RC override.

    The pulse width is a whole number of microseconds (link.frames.command_to_pwm), so
    the command arrives rounded to 1 / half_range: -0.813 flies as -0.814. The in-process
    runner applies the same rounding, so that it flies what the nodes fly.
    """
    return max(-1.0, min(1.0, pwm_to_command(command_to_pwm(command, center, half_range),
                                             center, half_range)))


class VehicleLink:
    """Poll it every step; ``rudder()`` is what the autopilot puts on the rudder."""

    def __init__(self, connection=loopback('udpin'), system=1, component=1,
                 gcs_system=255, rc_channel=4, pwm_center=1500, pwm_half_range=500,
                 override_timeout=1.0, clock=time.monotonic):
        host = connection.split(':')[1] if ':' in connection else ''
        if host not in ('127.0.0.1', 'localhost'):
            raise ValueError('the simulated vehicle listens on 127.0.0.1 only')
        mavutil = mavutil_v2()
        self.conn = mavutil.mavlink_connection(connection, source_system=system,
                                               source_component=component)
        self.system, self.gcs = system, gcs_system
        self.channel, self.center, self.half = rc_channel, pwm_center, pwm_half_range
        self.timeout = override_timeout
        self.clock = clock
        self.override = None          # rudder command from the GCS, or None (pilot)
        self.override_time = None
        self.accepted = self.rejected = self.releases = 0
        self._last_hb = -1e9

    def poll(self):
        """Read every waiting frame; send the heartbeat when due."""
        now = self.clock()
        while True:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                break
            kind = m.get_type()
            if kind not in ('RC_CHANNELS_OVERRIDE', 'MANUAL_CONTROL'):
                continue
            target = m.target_system if kind == 'RC_CHANNELS_OVERRIDE' else m.target
            if m.get_srcSystem() != self.gcs or target != self.system:
                self.rejected += 1
                continue
            if kind == 'RC_CHANNELS_OVERRIDE':
                v = getattr(m, f'chan{self.channel}_raw')
                release = 0 if self.channel <= 8 else UINT16_MAX - 1
                if v == release:
                    self.override, self.override_time = None, None
                    self.releases += 1
                    continue
                if v == UINT16_MAX or (self.channel > 8 and v == 0):
                    continue                              # "ignore this channel"
                cmd = pwm_to_command(v, self.center, self.half)
            else:
                if m.r == 32767:
                    self.override, self.override_time = None, None
                    self.releases += 1
                    continue
                cmd = m.r / 1000.0
            self.override, self.override_time = max(-1.0, min(1.0, cmd)), now
            self.accepted += 1
        if self.override is not None and now - self.override_time > self.timeout:
            self.override, self.override_time = None, None  # overrides stopped: pilot
        if now - self._last_hb >= 1.0:       # udpin: sent once the GCS has spoken
            self._heartbeat(now)

    def _heartbeat(self, now):
        self._last_hb = now
        try:
            mavlink = mavutil_v2().mavlink
            self.conn.mav.heartbeat_send(mavlink.MAV_TYPE_FLAPPING_WING,
                                         mavlink.MAV_AUTOPILOT_GENERIC, 0, 0,
                                         mavlink.MAV_STATE_ACTIVE)
        except OSError:
            pass

    def rudder(self):
        """Return the rudder command in effect: the GCS override, else the pilot's 0."""
        return 0.0 if self.override is None else self.override

    def close(self):
        """Close the socket."""
        self.conn.close()
