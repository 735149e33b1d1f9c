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
A bag of JPEG images replays through the nodes to the raw bag's decisions, within JPEG's effect.

One flight's frames (the office, 12 s, flown straight into its walls: every approach and
relaunch), written as a raw bag and as image_transport's compressed JPEG (quality 95) in
rosbag2's sqlite3 storage, replayed frame by frame (/clock, then the frame; the next once
the rudder command stamped with it has come) through texton_entropy, optic_flow and
rudder_controller on sim time. The raw and the JPEG replay give the same command on most
frames: bench.compressed measured 93 % of the frames in raw's turn state through the cores.
"""

from delfly_avoid import topics as T
from geometry_msgs.msg import Vector3Stamped
from harness import compressed_msg, image_msg, NodeProcess, probe_image_nodes, replay_bag
from harness import write_bag
import numpy as np
import pytest

FRAMES, START = 360, 20.0


@pytest.fixture(scope='module')
def frames():
    from delfly_avoid.sim.world import load_room, World
    world = World(load_room('office'), seed=3)
    out = [world.frame]
    for _ in range(FRAMES - 1):
        world.step(0.0)
        out.append(world.frame)
    return out


def replay(tester, tmp_path, frames, kind):
    """Return the command the nodes gave each frame (NaN for none) on a ``kind`` bag."""
    compressed = kind != 'raw'
    topic = f'/{T.CAMERA}/compressed' if compressed else f'/{T.CAMERA}'
    stamps = [START + k / 30.0 for k in range(len(frames))]
    msgs = [compressed_msg(f, t, kind) if compressed else image_msg(f, t)
            for f, t in zip(frames, stamps)]
    bag = write_bag(str(tmp_path / kind), [(topic, int(t * 1e9), m)
                                           for t, m in zip(stamps, msgs)], storage='sqlite3')
    params = {'use_sim_time': True, 'image_transport': 'compressed' if compressed else 'raw'}
    cmd = tester.collect(T.RUDDER, Vector3Stamped)
    flow = tester.collect(T.FLOW, Vector3Stamped)
    appearance = tester.collect(T.APPEARANCE, Vector3Stamped)
    nodes = [NodeProcess('texton_entropy', params=params),
             NodeProcess('optic_flow', params=params),
             NodeProcess('rudder_controller', params={'use_sim_time': True})]
    try:
        probe_image_nodes(tester, {'texton_entropy': lambda: len(appearance),
                                   'optic_flow': lambda: len(flow)}, topic=topic,
                          compressed=compressed)
        assert tester.wait_for(lambda: tester.node.count_subscribers(T.FLOW) >= 2, 30)
        cmd.msgs.clear()
        answered = {}

        def stamp(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

        def after(k):
            want = msgs[k].header.stamp
            tester.wait_for(lambda: any(m.header.stamp == want for m in cmd.msgs[-5:]), 2.0)
            for m in cmd.msgs:
                answered.setdefault(round(stamp(m), 6), m.vector.x)
        assert replay_bag(tester, bag, after_each=after) == len(frames)
        assert all(n.alive() for n in nodes), [n.output()[-1500:] for n in nodes]
    finally:
        for n in nodes:
            n.__exit__()
    return np.array([answered.get(round(t, 6), np.nan) for t in stamps])


def test_a_jpeg_bag_replays_through_the_nodes_to_the_raw_bags_decisions(
        tester, tmp_path, frames):
    raw = replay(tester, tmp_path, frames, 'raw')
    jpeg = replay(tester, tmp_path, frames, 'jpeg')
    both = np.isfinite(raw) & np.isfinite(jpeg)
    same = float(np.mean((raw[both] != 0) == (jpeg[both] != 0)))
    turning = float(np.mean(raw[both] != 0))
    print(f'\n{len(frames)} frames through the nodes: answered raw {np.isfinite(raw).sum()}, '
          f'JPEG {np.isfinite(jpeg).sum()}; the raw bag turning on {100 * turning:.0f} % '
          f"of them; the JPEG bag in the raw bag's turn state on {100 * same:.1f} %, the "
          f'same command on {100 * np.mean(raw[both] == jpeg[both]):.1f} %')
    assert both.sum() >= 0.9 * len(frames)
    assert 0.05 < turning < 0.95                  # the flight turns: a test that can fail
    assert same >= 0.85
