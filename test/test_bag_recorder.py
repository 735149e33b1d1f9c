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

"""A flight's record survives a crash: bag_recorder killed with SIGKILL, then recovered."""

import os
import shutil
import signal
import subprocess
import time

from delfly_avoid.base.bagfiles import flush, needs_recovery, recover, RecoveryError, UNINDEXED
from harness import exe_path, NodeProcess, ros_env
import numpy as np
import pytest
from std_msgs.msg import String

TOPIC = 'record_test/chatter'


def read_strings(path):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as r:
        return [ts.deserialize_cdr(raw, c.msgtype).data for c, _t, raw in r.messages()]


def test_a_recorder_killed_hard_keeps_what_came_a_second_before(tester, tmp_path):
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError
    bag = tmp_path / 'killed'
    with NodeProcess('bag_recorder', params={
            'output': str(bag), 'topics': [f'{TOPIC}:std_msgs/msg/String']}) as node:
        assert tester.wait_for(lambda: 'recording 1 topics' in node.output(), 30), \
            node.output()
        pub = tester.publisher(TOPIC, String, 1000)
        # our publisher matched with the recorder's subscription: reliable from here on
        assert tester.wait_for(lambda: pub.get_subscription_count() >= 1, 30)
        sent = []                                     # (monotonic time, text)
        start = time.monotonic()
        while time.monotonic() - start < 3.0:          # 3 s at about 50 Hz
            text = str(len(sent))
            pub.publish(String(data=text))
            sent.append((time.monotonic(), text))
            tester.spin(0.02)
        killed_at = time.monotonic()
        assert node.kill() == -9
    assert not (bag / 'metadata.yaml').exists() and needs_recovery(bag)
    with pytest.raises((ReaderError, FileNotFoundError)):    # rosbags refuses it as it is
        with Reader(bag):
            pass
    # the package's tool, as a user runs it
    done = subprocess.run([exe_path('bag_recorder'), '--recover', str(bag)], env=ros_env(),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert 'recovered' in done.stdout
    got = read_strings(bag)
    due = [text for t, text in sent if t <= killed_at - 1.0]
    assert len(due) >= 50
    assert got[:len(due)] == due                      # every one, in order, nothing else
    assert got == [text for _t, text in sent][:len(got)]
    assert os.path.exists(bag / f'killed.mcap{UNINDEXED}')   # the original stays
    with pytest.raises(RecoveryError):                # a whole bag is refused
        recover(bag)


def test_flush_writes_the_pending_chunk_and_only_with_messages(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    w = Writer(tmp_path / 'b', version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    conn = w.add_connection('/x', 'std_msgs/msg/String', typestore=ts)
    assert flush(w) is False                          # nothing to write yet
    for k in range(5):
        w.write(conn, k, ts.serialize_cdr(ts.types['std_msgs/msg/String'](data=str(k)),
                                          'std_msgs/msg/String'))
    size = os.path.getsize(tmp_path / 'b' / 'b.mcap')
    assert flush(w) is True
    assert os.path.getsize(tmp_path / 'b' / 'b.mcap') > size
    w.close()
    assert read_strings(tmp_path / 'b') == ['0', '1', '2', '3', '4']


def test_recover_refuses_what_is_not_a_bag(tmp_path):
    (tmp_path / 'empty').mkdir()
    with pytest.raises(RecoveryError, match='one .mcap'):
        recover(tmp_path / 'empty')
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'junk.mcap').write_bytes(b'not mcap at all')
    with pytest.raises(RecoveryError, match='not an MCAP'):
        recover(tmp_path / 'junk')


# make faults (DELFLY_FAULTS_N 10000): 200 start-stops; the suite: 3
LONG = int(os.environ.get('DELFLY_FAULTS_N', '200')) > 1000
CYCLES = int(os.environ.get('DELFLY_RECORDER_CYCLES', '200' if LONG else '3'))


def _record_and_stop(tester, bag, topic, publish_s=1.5):
    """
    One start-stop of bag_recorder: return (s to its subscription matched, the check's rows).

    A topic of its own (no earlier recorder's subscription can be counted), 100 Hz from
    the moment the recorder's subscription matched, then SIGINT and its copy 50 ms later
    (as a terminal and ``ros2 launch`` give it).
    """
    started = time.monotonic()
    with NodeProcess('bag_recorder', params={
            'output': str(bag), 'topics': [f'{topic}:std_msgs/msg/String']}) as node:
        pub = tester.node.create_publisher(String, topic, 1000)
        try:
            assert tester.wait_for(lambda: pub.get_subscription_count() >= 1, 60), \
                node.output()
            matched = time.monotonic() - started
            sent, start = [], time.monotonic()
            while time.monotonic() - start < publish_s:
                text = str(len(sent))
                pub.publish(String(data=text))
                sent.append((time.monotonic(), text))
                tester.spin(0.01)
            stopped_at = time.monotonic()
            node.proc.send_signal(signal.SIGINT)
            tester.spin(0.05)
            node.proc.send_signal(signal.SIGINT)
            rc = node.proc.wait(60)
        finally:
            tester.node.destroy_publisher(pub)
        out = node.output()
    assert rc == 0 and 'Traceback' not in out, out
    assert (bag / 'metadata.yaml').exists() and not needs_recovery(bag), out
    got = read_strings(bag)                        # rosbags reads it whole, or raises
    due = [text for t, text in sent if t <= stopped_at - 1.0]
    assert got[:len(due)] == due and got == [text for _t, text in sent][:len(got)], out
    return matched, len(got)


@pytest.mark.faults
def test_bag_recorder_closes_a_whole_bag_in_every_start_stop(tester, tmp_path):
    """Started and stopped again and again (200 times in make faults): every bag whole."""
    matched, counts, began = [], [], time.monotonic()
    for k in range(CYCLES):
        m, n = _record_and_stop(tester, tmp_path / f'bag{k}', f'record_loop/c{k}')
        matched.append(m)
        counts.append(n)
        shutil.rmtree(tmp_path / f'bag{k}')
    wall = time.monotonic() - began
    print(f'\nbag_recorder: {CYCLES} start-stops in {wall:.0f} s, every bag closed and whole; '
          f'{min(counts)}-{max(counts)} messages each; start to subscription matched '
          f'median {np.median(matched):.2f} s, p90 {np.percentile(matched, 90):.2f} s, '
          f'max {max(matched):.2f} s')
