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
Rudder command -> MAVLink 2 frames, heartbeat, release, signing and link state (pymavlink).

:class:`MavLink` never raises on link faults: a missing serial device, a refused TCP
peer, a peer that closes or resets the connection, or a write error marks the link down,
and it is reopened with exponential backoff. Its owner calls :meth:`MavLink.poll` and the
send methods; a stream link (TCP, serial) is opened on a short-lived thread of its own,
with a bounded connect timeout, so that no call of the owner waits on a connect. No rclpy.
"""

from dataclasses import dataclass
import threading
import time
from typing import Optional

from .connection import (check_connection, load_signing_key, loopback,  # noqa: F401
                         LOOPBACK_PORT, mavutil_v2, open_connection)
from .frames import (command_to_pwm, INT16_MAX, manual_control_axes,  # noqa: F401
                     RC_CHANNELS, rc_override_channels, rc_release_channels, UINT16_MAX)
from ..base.configs import config_from, field_default
from ..base.spec import Param, path_exists_or_empty, RATE


@dataclass
class LinkConfig:
    """Connection and output mapping (the defaults; the node parameters take them)."""

    connection: str = loopback('udpout')
    baudrate: int = 57600
    source_system: int = 255
    source_component: int = 190
    target_system: int = 1
    target_component: int = 1
    output: str = 'rc_override'
    rc_channel: int = 4
    pwm_center: int = 1500
    pwm_half_range: int = 500
    reverse: bool = False
    heartbeat_timeout: float = 5.0
    reconnect_max_interval: float = 5.0
    signing_key: Optional[bytes] = None
    connect_timeout: float = 2.0        # s: a TCP connect that takes longer fails

    @classmethod
    def from_params(cls, values, signing_key=None):
        """
        Build from a node's parameter dict (unknown keys ignored).

        Parameters
        ----------
        values : dict
            mavlink_bridge's parameters by name.
        signing_key : bytes, optional
            The 32-byte MAVLink 2 signing key (:func:`load_signing_key`).

        Returns
        -------
        LinkConfig
            The config.

        """
        values = {k: v for k, v in values.items() if k != 'signing_key'}
        return config_from(cls, values, signing_key=signing_key)


class MavLink:
    """
    The ground-station end of the MAVLink link, with link state for diagnostics.

    ``state`` is 'open', 'connecting' (a stream link being opened off the caller's
    thread), 'down' (waiting for the next attempt) or 'closed'. Sends while the link is
    not open return False at once.
    """

    def __init__(self, config, clock=time.monotonic):
        self.config = config
        self.clock = clock
        self.conn = None
        self.state = 'closed'
        self.last_error = ''
        self.packets_sent = 0
        self.send_errors = 0
        self.opens = 0
        self.bad_frames = 0
        self.vehicle_last_seen = None
        self.vehicle_seen_ever = False
        self._backoff = 0.25
        self._next_open = 0.0
        self._connecting = None        # (thread, result list) of a stream link's open
        self._lost = None              # why the peer ended the connection (EOF, reset)

    # ------------------------------------------------------------------ connection
    def _opened(self, conn):
        self.conn = conn
        self.state = 'open'
        self.opens += 1
        self._backoff = 0.25
        self._lost = None
        if hasattr(conn, 'handle_eof'):
            # pymavlink's TCP link only prints these (without autoreconnect): mark it down
            conn.handle_eof = lambda: self._peer_lost('the peer closed the connection (EOF)')
            conn.handle_disconnect = lambda: self._peer_lost('the peer reset the connection')
        return True

    def _peer_lost(self, why):
        self._lost = why

    def _open(self, now):
        if not self.stream:                 # UDP: a socket, nothing to wait for
            try:
                return self._opened(open_connection(self.config))
            except Exception as e:  # noqa: B902 - socket and pymavlink errors alike
                self._down(now, e)
                return False
        if self._connecting is None:
            result = []

            def connect(cfg=self.config):
                try:
                    result.append(open_connection(cfg))
                except Exception as e:  # noqa: B902 - serial, socket, pymavlink errors
                    result.append(e)
            thread = threading.Thread(target=connect, name='mavlink-connect', daemon=True)
            self._connecting = (thread, result)
            self.state = 'connecting'
            thread.start()
        thread, result = self._connecting
        if thread.is_alive():
            return False
        self._connecting = None
        if isinstance(result[0], Exception):
            self._down(now, result[0])
            return False
        return self._opened(result[0])

    def wait_connected(self, timeout):
        """
        Open the link, waiting up to ``timeout`` s for a stream link; return whether open.

        Parameters
        ----------
        timeout : float
            How long to wait (s).

        Returns
        -------
        bool
            Whether the link is open.

        """
        if self.ensure_open():
            return True
        if self._connecting is not None:
            self._connecting[0].join(timeout)
        return self.ensure_open()

    def _down(self, now, error):
        if self.conn is not None:
            try:
                self.conn.close()
            except Exception:  # noqa: B902 - closing a broken link may fail too
                pass
        self.conn = None
        self.state = 'down'
        self.last_error = f'{type(error).__name__}: {error}'
        self._next_open = now + self._backoff
        self._backoff = min(self._backoff * 2, self.config.reconnect_max_interval)

    def ensure_open(self):
        """Open the link if it is down and the backoff has passed; return whether open."""
        if self.conn is not None:
            return True
        now = self.clock()
        if now < self._next_open:
            return False
        return self._open(now)

    def close(self):
        """Close the link (a stream link still being opened is closed when it opens)."""
        if self.conn is not None:
            try:
                self.conn.close()
            except Exception:  # noqa: B902
                pass
        self.conn = None
        self.state = 'closed'
        if self._connecting is not None:
            thread, result = self._connecting
            self._connecting = None

            def close_when_open():
                thread.join()
                if result and not isinstance(result[0], Exception):
                    try:
                        result[0].close()
                    except Exception:  # noqa: B902
                        pass
            threading.Thread(target=close_when_open, daemon=True).start()

    @property
    def stream(self):
        """Return True for links that can die at the socket (TCP, serial)."""
        return not self.config.connection.startswith(('udp', 'udpin', 'udpout'))

    def vehicle_alive(self):
        """Return True when the vehicle's HEARTBEAT came within heartbeat_timeout."""
        return (self.vehicle_last_seen is not None
                and self.clock() - self.vehicle_last_seen <= self.config.heartbeat_timeout)

    def summary(self):
        """Return the link in words: 'open, vehicle heard', 'open, nothing heard', ..."""
        if self.state != 'open':
            return self.state
        return 'open, vehicle heard' if self.vehicle_alive() else 'open, nothing heard'

    # ------------------------------------------------------------------ traffic
    def _send(self, fn):
        if not self.ensure_open():
            return False
        try:
            fn(self.conn.mav)
        except Exception as e:  # noqa: B902 - a dropping radio must never kill the node
            self.send_errors += 1
            self._down(self.clock(), e)
            return False
        if self._lost:                       # pymavlink swallowed a reset on this write
            self.send_errors += 1
            self._down(self.clock(), ConnectionError(self._lost))
            return False
        self.packets_sent += 1
        return True

    def send_heartbeat(self):
        """Send a GCS HEARTBEAT."""
        mavlink = mavutil_v2().mavlink
        return self._send(lambda m: m.heartbeat_send(
            mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
            mavlink.MAV_STATE_ACTIVE))

    def send_command(self, command):
        """
        Send one rudder command in the configured output form.

        Parameters
        ----------
        command : float
            The rudder command in [-1, 1] (positive = left, REP 103).

        Returns
        -------
        bool
            Whether a frame went out (False while the link is down).

        """
        cfg = self.config
        if cfg.output == 'manual_control':
            x, y, z, r = manual_control_axes(-command if cfg.reverse else command)
            return self._send(lambda m: m.manual_control_send(
                cfg.target_system, x, y, z, r, 0))
        pwm = command_to_pwm(command, cfg.pwm_center, cfg.pwm_half_range, cfg.reverse)
        ch = rc_override_channels(cfg.rc_channel, pwm)
        return self._send(lambda m: m.rc_channels_override_send(
            cfg.target_system, cfg.target_component, *ch))

    def send_release(self):
        """Hand the rudder back to the pilot's radio."""
        cfg = self.config
        if cfg.output == 'manual_control':
            return self._send(lambda m: m.manual_control_send(
                cfg.target_system, INT16_MAX, INT16_MAX, INT16_MAX, INT16_MAX, 0))
        ch = rc_release_channels(cfg.rc_channel)
        return self._send(lambda m: m.rc_channels_override_send(
            cfg.target_system, cfg.target_component, *ch))

    def poll(self, max_messages=200):
        """
        Read what the vehicle sent; track its heartbeat; reopen dead stream links.

        Parameters
        ----------
        max_messages : int
            The most messages read in one call.

        """
        if not self.ensure_open():
            return
        now = self.clock()
        try:
            for _ in range(max_messages):
                msg = self.conn.recv_match(blocking=False)
                if msg is None:
                    break
                kind = msg.get_type()
                if kind == 'BAD_DATA':
                    self.bad_frames += 1
                elif kind == 'HEARTBEAT' and msg.get_srcSystem() == self.config.target_system:
                    self.vehicle_last_seen = now
                    self.vehicle_seen_ever = True
        except Exception as e:  # noqa: B902
            self._down(now, e)
            return
        if self._lost:                       # EOF or reset: reopen, heartbeat or not
            self._down(now, ConnectionError(self._lost))
            return
        # a TCP peer or serial radio that went silent is reopened (UDP sockets never die)
        if self.stream and self.vehicle_seen_ever and not self.vehicle_alive():
            self.vehicle_seen_ever = False
            self._down(now, ConnectionError('vehicle heartbeat lost'))


def _default(name):
    return field_default(LinkConfig, name)


# mavlink_bridge's parameters (delfly_avoid.base.params indexes them)
PARAMS = (
    Param('connection', _default('connection'),
          'pymavlink connection: udpout:HOST:PORT, '
          'udpin:HOST:PORT, tcp:HOST:PORT or a serial device such as /dev/ttyUSB0.',
          check=check_connection, max_len=256),
    Param('baudrate', _default('baudrate'),
          'Serial baud rate (57600 = the usual telemetry radio).',
          lo=1200, hi=4000000),
    Param('source_system', _default('source_system'),
          'Our MAVLink system id (255 = GCS; ArduPilot takes RC '
          'overrides only from its GCS id).', lo=1, hi=255),
    Param('source_component', _default('source_component'),
          'Our MAVLink component id (190 = MISSIONPLANNER/GCS).',
          lo=0, hi=255),
    Param('target_system', _default('target_system'),
          'System id of the vehicle.', lo=0, hi=255),
    Param('target_component', _default('target_component'),
          'Component id of the autopilot.', lo=0, hi=255),
    Param('output', _default('output'),
          'rc_override (RC_CHANNELS_OVERRIDE) or manual_control '
          '(MANUAL_CONTROL, r axis).', choices=('rc_override', 'manual_control')),
    Param('rc_channel', _default('rc_channel'),
          'RC channel of the rudder (1-18).', lo=1, hi=18),
    Param('pwm_center', _default('pwm_center'),
          'PWM for command 0.', lo=800, hi=2200, unit='us'),
    Param('pwm_half_range', _default('pwm_half_range'),
          'PWM change for command +-1.', lo=0, hi=1000, unit='us'),
    Param('reverse', _default('reverse'),
          'Reverse the rudder direction.'),
    Param('send_rate_hz', 20.0, 'Rate at which the last fresh command is repeated.', **RATE),
    Param('heartbeat_rate_hz', 1.0, 'GCS HEARTBEAT rate.', lo=0.1, hi=50.0, unit='Hz'),
    Param('command_timeout', 0.5, 'rudder/command older than this (steady clock) releases '
          'the rudder to the pilot.', lo=0.01, hi=60.0, unit='s'),
    Param('heartbeat_timeout', _default('heartbeat_timeout'),
          'Vehicle counted as lost after this long without its '
          'HEARTBEAT.', lo=0.5, hi=600.0, unit='s'),
    Param('reconnect_max_interval', _default('reconnect_max_interval'),
          'Upper bound of the reconnect backoff.', lo=0.1,
          hi=600.0, unit='s'),
    Param('connect_timeout', _default('connect_timeout'),
          'A TCP connect that takes longer fails (and is retried with backoff); stream links '
          "are opened off the node's threads, so no connect ever delays a command or a "
          'release.', lo=0.1, hi=30.0, unit='s'),
    Param('signing_key_file', '', 'File with a 32-byte MAVLink 2 signing key or a passphrase '
          '(SHA-256 of it); empty = no signing. The key is never logged.',
          check=path_exists_or_empty),
)
