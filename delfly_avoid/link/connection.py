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
Opening a MAVLink link.

The connection strings we take, the loopback ends, the signing key's file, pymavlink's
mavutil on MAVLink 2, and the open itself (a TCP client with a bounded connect timeout).
No rclpy.
"""

import hashlib
import os
import socket

from ..base.configs import quote


def check_connection(value):
    """
    Return None when ``value`` is a connection string we open, else the reason.

    Parameters
    ----------
    value : str
        A pymavlink connection (udpout:, udpin:, tcp:, a serial device ...).

    Returns
    -------
    str or None
        The reason it is refused.

    """
    value = value.strip()
    if not value:
        return 'connection must not be empty'
    if value.startswith(('udpout:', 'udpin:', 'udp:', 'tcp:', 'tcpin:')):
        parts = value.split(':')
        if len(parts) != 3 or not parts[2].isdigit() or not 0 < int(parts[2]) < 65536:
            return f'connection {quote(value)} is not PROTOCOL:HOST:PORT'
        return None
    if value.startswith('/') or value.upper().startswith('COM'):
        return None
    return (f'connection {quote(value)}: use udpout:HOST:PORT, udpin:HOST:PORT, '
            'tcp:HOST:PORT or a serial device path')


def mavutil_v2():
    """
    Return pymavlink's ``mavutil``, speaking MAVLink 2.

    pymavlink picks its wire protocol from the MAVLINK20 environment variable when mavutil
    is first imported, so it is set here, when a link is made, not as a side effect of
    importing this module. If mavutil was already imported for MAVLink 1, that is an error
    (signing and the 18 override channels need MAVLink 2).
    """
    os.environ.setdefault('MAVLINK20', '1')
    from pymavlink import mavutil
    if mavutil.mavlink.WIRE_PROTOCOL_VERSION != '2.0':
        raise RuntimeError('pymavlink was imported for MAVLink 1 before MAVLINK20=1 was set')
    return mavutil


LOOPBACK_PORT = 14550    # the usual ground-station MAVLink port


def loopback(end, port=LOOPBACK_PORT):
    """
    Return the pymavlink connection of one end of a link on 127.0.0.1 (udpout, udpin).

    Parameters
    ----------
    end : str
        'udpout' or 'udpin'.
    port : int
        The UDP port.

    Returns
    -------
    str
        The connection string.

    """
    return f'{end}:127.0.0.1:{port}'


MAX_KEY_FILE_BYTES = 4096


def load_signing_key(path):
    """
    Return the 32-byte signing key in a file.

    The file holds the raw 32 bytes, 64 hex digits, or a passphrase whose SHA-256 is the
    key (as MAVProxy's ``signing setup PASSPHRASE``). Raises ValueError without ever
    showing the key.

    Parameters
    ----------
    path : str
        The key file.

    Returns
    -------
    bytes
        The key.

    """
    try:
        full = os.path.expanduser(path)
        if os.path.getsize(full) > MAX_KEY_FILE_BYTES:
            raise ValueError(f'the signing key file is larger than {MAX_KEY_FILE_BYTES} bytes '
                             '(a key is 32 bytes, 64 hex digits or a passphrase)')
        with open(full, 'rb') as f:
            raw = f.read(MAX_KEY_FILE_BYTES + 1)
    except OSError as e:
        raise ValueError(f'cannot read the signing key file: {e.strerror}') from None
    if len(raw) == 32:
        return raw
    text = raw.strip()
    if not text:
        raise ValueError('the signing key file is empty')
    try:
        if len(text) == 64:
            return bytes.fromhex(text.decode('ascii'))
    except ValueError:
        pass
    return hashlib.sha256(text).digest()


def _tcp_client(device, timeout, **kwargs):
    """Return pymavlink's TCP client link, connected within ``timeout`` seconds or raising."""
    mavutil = mavutil_v2()

    class BoundedTcp(mavutil.mavtcp):
        """pymavlink's mavtcp, with one connect attempt bounded by a timeout."""

        def do_connect(self):
            self.port = socket.create_connection(self.destination_addr, timeout=timeout)
            self.port.setblocking(False)
            mavutil.set_close_on_exec(self.port.fileno())
            self.port.setsockopt(socket.SOL_TCP, socket.TCP_NODELAY, 1)

    return BoundedTcp(device, autoreconnect=False, retries=0, **kwargs)


def open_connection(cfg):
    """
    Open the pymavlink link of a LinkConfig (may block up to cfg.connect_timeout).

    Parameters
    ----------
    cfg : LinkConfig
        The link's config.

    Returns
    -------
    mavutil.mavfile
        The open link.

    """
    kwargs = {'source_system': cfg.source_system, 'source_component': cfg.source_component}
    if cfg.connection.startswith('tcp:'):
        conn = _tcp_client(cfg.connection[4:], cfg.connect_timeout, **kwargs)
    else:
        if not cfg.connection.startswith(('udp', 'tcpin:')):
            kwargs['baud'] = cfg.baudrate
        conn = mavutil_v2().mavlink_connection(cfg.connection, autoreconnect=False, **kwargs)
    if cfg.signing_key is not None:
        conn.setup_signing(cfg.signing_key, sign_outgoing=True, allow_unsigned_callback=None)
    return conn
