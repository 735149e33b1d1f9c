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
Node bag_recorder: record topics into a rosbag2 bag (MCAP) with ``rosbags``.

Stands in for ``ros2 bag record`` where rosbag2 is not installed; the bag it writes is
read by ``ros2 bag play`` / ``ros2 bag info`` and by ``rosbags``. The bag is closed (and
complete) on shutdown, also after SIGINT. What it holds goes to the disk every
``flush_period`` (0.5 s): a recorder killed hard (SIGKILL, an out-of-memory kill, a power
cut) loses at most that, and ``bag_recorder --recover PATH`` makes its folder readable
again (:mod:`delfly_avoid.base.bagfiles`).

    ros2 run delfly_avoid bag_recorder --ros-args -p output:=flight_bag
    ros2 run delfly_avoid bag_recorder --recover flight_bag
"""

import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .common import program_args, run
from .messages import history_qos, sensor_qos
from .. import topics as T
from ..base.bagfiles import flush, recover, RecoveryError

DEFAULT_TOPICS = [f'{name}:{kind}' for name, kind in T.TYPES.items()] + [
    f'{T.DIAGNOSTICS}:diagnostic_msgs/msg/DiagnosticArray']


class BagRecorderNode(Node):
    """Subscribe to TOPIC:TYPE pairs and write every serialized message."""

    def __init__(self):
        super().__init__('bag_recorder')
        from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
        self.declare_parameter('output', 'delfly_bag', ParameterDescriptor(
            description='Path of the bag folder to create (must not exist).', read_only=True))
        self.declare_parameter('topics', DEFAULT_TOPICS, ParameterDescriptor(
            description='TOPIC:TYPE pairs to record.', read_only=True))
        self.declare_parameter('flush_period', 0.5, ParameterDescriptor(
            description='Seconds (steady clock) between writes of what the recorder holds '
            'to the disk: a hard kill loses at most this much [s].', read_only=True,
            floating_point_range=[FloatingPointRange(from_value=0.05, to_value=10.0,
                                                     step=0.0)]))
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores
        self.typestore = get_typestore(Stores.ROS2_JAZZY)
        path = self.get_parameter('output').value
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.count = 0
        self.subs = []
        for item in self.get_parameter('topics').value:
            topic, typename = item.rsplit(':', 1)
            msg_type = T.message_class(typename)
            topic_name = self.resolve_topic_name(topic)
            conn = self.writer.add_connection(topic_name, typename, typestore=self.typestore)
            if typename.endswith('/Image'):
                qos = sensor_qos(50)
            elif topic.lstrip('/') in T.HISTORY:    # the whole flight, however late matched
                qos = history_qos(topic.lstrip('/'))
            else:
                qos = 1000
            self.subs.append(self.create_subscription(
                msg_type, topic, self._writer_for(conn), qos, raw=True))
        self.flusher = self.create_timer(self.get_parameter('flush_period').value,
                                         self._flush,
                                         clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.flushes = 0
        self.get_logger().info(f'recording {len(self.subs)} topics into {path}')

    def _writer_for(self, conn):
        def write(raw):
            self.writer.write(conn, self.get_clock().now().nanoseconds, bytes(raw))
            self.count += 1
        return write

    def _flush(self):
        if flush(self.writer):
            self.flushes += 1

    def on_shutdown(self):
        """Close the bag so that it is complete."""
        self.writer.close()
        self.get_logger().info(f'bag closed: {self.count} messages')


def recover_main(path):
    """``bag_recorder --recover PATH``: make a killed recorder's folder readable; exit code."""
    try:
        kept = recover(path)
    except (OSError, RecoveryError) as e:
        print(f'bag_recorder --recover: {e}', file=sys.stderr)
        return 1
    print(f'{path}: recovered {kept} messages (the original file is kept as *.mcap.unindexed)')
    return 0


def main(args=None):
    """Run the bag_recorder node, or ``--recover PATH``."""
    words = program_args(args)
    if '--recover' in words:
        k = words.index('--recover')
        if k + 1 >= len(words):
            print('usage: bag_recorder --recover PATH', file=sys.stderr)
            return 2
        return recover_main(words[k + 1])
    return run(BagRecorderNode, args)


if __name__ == '__main__':
    sys.exit(main())
