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
The test run leaves a live ROS node on the same machine alone (it runs last: zz).

conftest.py starts a node in another domain before the first test, as a ground station
running beside a test run would be; after every other test it must still have its
shared-memory files and be found by a new node in its domain. The tests remove shared
memory only when they kill a process, and only the files proven to be that process's own
(harness.kill_and_clean).
"""

import os
import time

from harness import fastdds_shm_files, kill_and_clean, mapped_shm_files, mappers, NodeProcess


def test_a_killed_node_leaves_no_shared_memory_and_nothing_else_is_removed():
    # Fast DDS shares memory with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST whatever
    # FASTDDS_BUILTIN_TRANSPORTS says (rmw_fastrtps sets the transports itself). The node
    # runs alone in a domain of its own (neither the run's nor the live node's): a peer
    # maps a node's files until it stops, so a peer would keep them (the sweep after the
    # test takes them then), and this test is about the files of a node without one
    run = int(os.environ['ROS_DOMAIN_ID'])
    alone = str((run + 49) % 101 + 1)
    with NodeProcess('texton_entropy', env={'ROS_DOMAIN_ID': alone}) as node:
        end = time.monotonic() + 30
        while 'textons from' not in node.output() and time.monotonic() < end:
            time.sleep(0.05)                  # up: it logs its dictionary once running
        own = mapped_shm_files(node.proc.pid)
        assert any(name.startswith('fastrtps_port') for name in own), (own, node.output())
        before = fastdds_shm_files()
        removed = kill_and_clean(node.proc)
    companions = own | {f'{n}_el' for n in own} | {f'sem.{n}_mutex' for n in own}
    # its own files and their lock files are gone; nothing that was not its own was touched
    assert removed and set(removed) <= companions & before, (removed, own, mappers(own))
    assert any(name.endswith('_el') for name in removed), removed
    assert not set(removed) & fastdds_shm_files()


def test_a_live_node_in_another_domain_keeps_its_files_and_stays_discoverable(request):
    sentinel = request.config.delfly_sentinel
    assert sentinel.ready and sentinel.domain != os.environ['ROS_DOMAIN_ID']
    assert sentinel.proc.poll() is None, 'the live node died during the test run'
    # Fast DDS gave it shared memory: its segment, ports, lock files
    assert any(name.startswith('fastrtps_') for name in sentinel.files), sentinel.files
    assert sentinel.files <= fastdds_shm_files(), sorted(sentinel.files - fastdds_shm_files())
    assert sentinel.discoverable(), 'a new node in its domain no longer receives it'
