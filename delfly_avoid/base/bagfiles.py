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
A flight's record that survives a crash: flushing an MCAP bag, and recovering one.

``rosbags``' MCAP writer keeps messages in a chunk of up to 1 MiB and writes the file's
summary and ``metadata.yaml`` only when the bag is closed: a recorder killed hard
(SIGKILL, an out-of-memory kill, a power cut) leaves a file without its summary, often
without the last MiB, and a folder that ``rosbags`` refuses. :func:`flush` writes the
pending chunk to the disk (bag_recorder calls it every ``flush_period``, so at most that
much is lost), and :func:`recover` makes such a folder readable again with every message
that reached the disk, as ``ros2 bag reindex`` does for rosbag2's own bags. No rclpy.
"""

import os
from pathlib import Path
import shutil
import struct

MAGIC = b'\x89MCAP0\r\n'
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK = 1, 2, 3, 4, 5, 6
UNINDEXED = '.unindexed'       # the recovered file's original, kept beside the new bag


class RecoveryError(ValueError):
    """A folder that cannot be recovered; the message says why."""


def flush(writer):
    """
    Write what a rosbags ``Writer`` (MCAP) holds to the disk; return True when it wrote.

    The pending chunk is closed as the writer itself closes chunks, then the file is
    flushed and synced. A chunk with no message yet is left alone.
    """
    storage = getattr(writer, 'storage', None)
    chunk = getattr(storage, 'chunk', None)
    if chunk is None or not chunk.msgs:
        return False
    storage.close_chunk()
    storage.bio.flush()
    os.fsync(storage.bio.fileno())
    return True


def _records(data, start):
    """Yield (op, body) of the whole records in ``data`` from ``start``; stop at a torn one."""
    k, n = start, len(data)
    while k + 9 <= n:
        op = data[k]
        (length,) = struct.unpack_from('<Q', data, k + 1)
        if k + 9 + length > n:
            return                    # the record the kill cut off
        yield op, data[k + 9:k + 9 + length]
        k += 9 + length


def _string(body, k):
    (n,) = struct.unpack_from('<I', body, k)
    return body[k + 4:k + 4 + n].decode(), k + 4 + n


def _chunk_records(body):
    """Return the records inside a chunk record, or [] when it fails its checks."""
    _start, _end, size, crc = struct.unpack_from('<QQQI', body, 0)
    compression, k = _string(body, 28)
    (compressed_size,) = struct.unpack_from('<Q', body, k)
    from rosbags.rosbag2.errors import ReaderError
    from rosbags.rosbag2.storage_mcap import decompress     # rosbags' own: '', lz4, zstd
    try:
        data = decompress(bytes(body[k + 8:k + 8 + compressed_size]), compression, size, crc)
    except ReaderError:
        return []                     # a chunk that fails its checks holds nothing whole
    return list(_records(data, 0))


def scan(mcap_path):
    """
    Read an MCAP file as far as it is whole, index or no index.

    Returns
    -------
    channels : dict
        channel id -> (topic, message type, message definition, its encoding).
    messages : list
        (channel id, log time in ns, CDR bytes), in file order.

    """
    data = Path(mcap_path).read_bytes()
    if not data.startswith(MAGIC):
        raise RecoveryError(f'{mcap_path}: not an MCAP file (no magic)')
    schemas, channels, messages = {}, {}, []

    def take(op, body):
        if op == OP_SCHEMA:
            (sid,) = struct.unpack_from('<H', body, 0)
            name, k = _string(body, 2)
            encoding, k = _string(body, k)
            (n,) = struct.unpack_from('<I', body, k)
            schemas[sid] = (name, body[k + 4:k + 4 + n].decode(), encoding)
        elif op == OP_CHANNEL:
            cid, sid = struct.unpack_from('<HH', body, 0)
            topic, _k = _string(body, 4)
            name, text, encoding = schemas.get(sid, ('', '', ''))
            channels[cid] = (topic, name, text, encoding)
        elif op == OP_MESSAGE:
            cid, _seq, log_time, _pub = struct.unpack_from('<HIQQ', body, 0)
            messages.append((cid, log_time, bytes(body[22:])))

    for op, body in _records(data, len(MAGIC)):
        if op == OP_FOOTER:
            break
        if op == OP_CHUNK:
            for inner in _chunk_records(body):
                take(*inner)
        else:
            take(op, body)
    return channels, messages


def needs_recovery(path):
    """Return True when a bag folder has an MCAP file but no metadata.yaml."""
    path = Path(path)
    return not (path / 'metadata.yaml').exists() and any(path.glob('*.mcap'))


def recover(path):
    """
    Make a bag folder that lost its summary readable again; return the messages kept.

    Every whole message of the folder's MCAP file is written into a new bag of the same
    name (rosbags' Writer: an indexed MCAP file and metadata.yaml); the original file
    stays beside it as ``NAME.mcap.unindexed``. A folder that is whole is refused.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    path = Path(path).resolve()
    if (path / 'metadata.yaml').exists():
        raise RecoveryError(f'{path} has its metadata.yaml: nothing to recover')
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        raise RecoveryError(f'{path}: expected one .mcap file, found {len(files)}')
    channels, messages = scan(files[0])
    typestore = get_typestore(Stores.ROS2_JAZZY)
    work = path.parent / f'.{path.name}.recovering'
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    try:
        new = work / path.name
        with Writer(new, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            conns = {}
            for cid, (topic, msgtype, text, encoding) in sorted(channels.items()):
                if msgtype not in typestore.fielddefs:
                    raise RecoveryError(f'{topic}: message type {msgtype!r} is not one of '
                                        "ROS 2 Jazzy's")
                conns[cid] = writer.add_connection(topic, msgtype, typestore=typestore)
            kept = 0
            for cid, t_ns, raw in sorted(messages, key=lambda m: m[1]):
                if cid in conns:
                    writer.write(conns[cid], t_ns, raw)
                    kept += 1
        os.replace(files[0], str(files[0]) + UNINDEXED)
        for f in new.iterdir():
            os.replace(f, path / f.name)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return kept
