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
rudder_controller as a process under the faults of the fault suite (``make faults``).

A backward jump of /clock mid-turn (``ros2 bag play --loop --clock``), a turn_sequence
set mid-turn, and use_sim_time without /clock.
"""

import json
import time

from delfly_avoid import topics as T
from delfly_avoid.nodes.messages import stamp_seconds
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from harness import cue_msg, diagnostic_values, NodeProcess, paper_params
import pytest
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

pytestmark = pytest.mark.faults
SAFE = (6.0, 0.5, 0.0, 4.0)            # tau, sigma, yaw rate, entropy: nothing fires
NEAR = (6.0, 0.5, 0.0, 1.5)            # entropy 1.5 < 2.2: the appearance rule fires


def publish_cues(tester, t, cues):
    tau, sigma, yaw, entropy = cues
    tester.publish(T.FLOW, cue_msg(t, tau, sigma, yaw))
    tester.publish(T.APPEARANCE, cue_msg(t, entropy, 100, 4.9))


def start(tester, **params):
    node = NodeProcess('rudder_controller', params={'controller': 'paper', **paper_params(
        entropy_threshold=2.2, **params)})
    ev = tester.collect(T.EVENT, String)
    cmd = tester.collect(T.RUDDER, Vector3Stamped)
    return node, cmd, ev


def test_a_turn_sequence_set_mid_turn_applies_from_the_next_turn(tester):
    node, cmd, ev = start(tester, turn_sequence=[-0.8, 2.0], input_timeout=2.0)
    with node:
        assert tester.until(lambda: publish_cues(tester, tester.now(), SAFE),
                            lambda: len(cmd) > 0), node.output()
        assert tester.until(lambda: publish_cues(tester, tester.now(), NEAR),
                            lambda: len(ev) == 1, 10)
        # the turn's commands answer its image and later ones: an earlier image's command
        # (0.0) can still arrive after the event, which travels on a topic of its own
        start_stamp = json.loads(ev.msgs[0].data)['stamp'] - 1e-6
        # 0.3 s into the turn (row 6: the command switched to +0.6 and the turn ended early)
        tester.spin(0.3)
        changed = time.monotonic()
        assert tester.set_parameters('/rudder_controller',
                                     {'paper.turn_sequence': [0.6, 0.3]}) == [(True, '')]
        assert tester.until(lambda: publish_cues(tester, tester.now(), SAFE),
                            lambda: cmd.values()[-1] == 0.0, 10)
        turn = [round(m.vector.x, 3) for m in cmd.msgs
                if stamp_seconds(m.header.stamp) >= start_stamp]
        ended = turn.index(0.0)
        assert set(turn[:ended]) == {-0.8}, turn            # the running turn kept its shape
        assert time.monotonic() - changed > 1.0             # ... and its length (2 s)
        # the next turn is the new sequence
        assert tester.until(lambda: publish_cues(tester, tester.now(), NEAR),
                            lambda: 0.6 in [round(c, 3) for c in cmd.values()], 10)


def test_a_backward_jump_of_the_sim_clock_ends_the_turn_and_says_why(tester):
    node, cmd, ev = start(tester, use_sim_time=True, turn_sequence=[-0.8, 3.0])
    sim = [1000.0]

    def tick(cues, dt=1 / 30):
        sim[0] += dt
        clock = Clock()
        clock.clock.sec, ns = divmod(int(round(sim[0] * 1e9)), 10 ** 9)
        clock.clock.nanosec = ns
        tester.publish('/clock', clock)
        publish_cues(tester, sim[0], cues)

    with node:
        assert tester.until(lambda: tick(SAFE), lambda: len(cmd) > 0), node.output()
        assert tester.until(lambda: tick(NEAR), lambda: len(ev) == 1, 10)
        for _ in range(10):                                 # 0.33 s (sim) into the turn
            tick(SAFE)
            tester.spin(1 / 30)
        assert round(cmd.values()[-1], 3) == -0.8
        sim[0] -= 100.0                                     # the bag loops: 100 s back
        t_jump = time.monotonic()
        # before the fix the turn ran on for the 100 s of the jump
        assert tester.until(lambda: tick(SAFE), lambda: cmd.values()[-1] == 0.0, 10), \
            cmd.values()[-5:]
        assert time.monotonic() - t_jump < 2.0              # not the 2.7 s left of the turn
        assert tester.wait_for(lambda: 'time jumped back' in node.output(), 10)
        assert 'the running turn ended' in node.output()
        assert len(ev) == 1


def test_use_sim_time_without_clock_is_reported(tester):
    diag = tester.collect(T.DIAGNOSTICS, DiagnosticArray)
    node, _cmd, _ev = start(tester, use_sim_time=True)

    def still():
        return any(v.get('clock_stands_still') == 'True'
                   for v in diagnostic_values(diag, 'rudder_controller'))
    with node:
        assert tester.wait_for(still, 15), node.output()
        st = [s for m in diag.msgs for s in m.status if s.name.endswith('rudder_controller')]
        assert 'clock stands still' in st[-1].message
        assert st[-1].level == DiagnosticStatus.WARN
