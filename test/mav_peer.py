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

"""An independent MAVLink peer for tests (plain pymavlink, 127.0.0.1 only)."""

import os
import socket
import time

os.environ['MAVLINK20'] = '1'
from pymavlink import mavutil  # noqa: E402


def free_port(kind=socket.SOCK_DGRAM):
    """Return a free port on 127.0.0.1."""
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class FullBacklog:
    """A TCP listener on 127.0.0.1 that never accepts, its backlog filled: connects hang."""

    def __init__(self, fillers=8):
        self.srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.srv.bind(('127.0.0.1', 0))
        self.srv.listen(0)
        self.port = self.srv.getsockname()[1]
        self.fillers = []
        for _ in range(fillers):
            c = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            c.setblocking(False)
            c.connect_ex(('127.0.0.1', self.port))
            self.fillers.append(c)

    def close(self):
        """Close the fillers and the listener."""
        for c in self.fillers:
            c.close()
        self.srv.close()


class Peer:
    """The vehicle end: receives on udpin/tcpin, or parses bytes from a pty master."""

    def __init__(self, device=None, fd=None, key=None, system=1, component=1):
        self.fd = fd
        if fd is not None:
            self.mav = mavutil.mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
            self.mav.robust_parsing = True
            self.conn = None
        else:
            assert '127.0.0.1' in device, 'test traffic stays on loopback'
            self.conn = mavutil.mavlink_connection(device, source_system=system,
                                                   source_component=component)
            self.mav = self.conn.mav
        if key is not None:
            target = self.conn if self.conn is not None else None
            if target is not None:
                target.setup_signing(key, sign_outgoing=True)
            else:
                self.mav.signing.secret_key = key
                self.mav.signing.sign_outgoing = True
        self.received = []          # (monotonic time, message)

    def pump(self, seconds=0.0):
        """Read for a while; return the messages received in that time."""
        end = time.monotonic() + seconds
        new = []
        while True:
            if self.fd is not None:
                try:
                    data = os.read(self.fd, 4096)
                except (BlockingIOError, OSError):
                    data = b''
                msgs = (self.mav.parse_buffer(data) or []) if data else []
            else:
                msgs = []
                while True:
                    m = self.conn.recv_match(blocking=False)
                    if m is None:
                        break
                    msgs.append(m)
            now = time.monotonic()
            for m in msgs:
                new.append((now, m))
            if now >= end:
                break
            time.sleep(0.002)
        self.received += new
        return new

    def wait_for(self, predicate, timeout=5.0):
        """Pump until a received message satisfies predicate; return (time, msg) or None."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for t, m in self.pump(0.01):
                if predicate(m):
                    return t, m
        return None

    def of_type(self, kind, since=0.0):
        """Return the received messages of a type after a time."""
        return [(t, m) for t, m in self.received if m.get_type() == kind and t >= since]

    def heartbeat(self):
        """Send a vehicle HEARTBEAT (as an aircraft)."""
        self.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_FLAPPING_WING,
                                mavutil.mavlink.MAV_AUTOPILOT_GENERIC, 0, 0, 0)

    def close(self):
        """Close the connection."""
        if self.conn is not None:
            self.conn.close()
