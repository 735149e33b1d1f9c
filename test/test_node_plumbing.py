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

"""The shared node plumbing in-process: parameter binding, the rate gate, diagnostics stats."""

import math

from delfly_avoid.base import params as P
from delfly_avoid.base.timing import RateGate
from delfly_avoid.nodes.diagnostics import Stats
from delfly_avoid.nodes.parameters import Parameters
import pytest
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter


@pytest.fixture
def context():
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def make_node(context, overrides=(), prepare=None, apply=None, node='texton_entropy'):
    n = Node(f'plumbing_{node}', context=context,
             parameter_overrides=[Parameter(k, value=v) for k, v in overrides])
    return n, Parameters(n, node, prepare, apply)


def test_every_parameter_is_declared_with_its_descriptor(context):
    node, params = make_node(context)
    try:
        for spec in P.NODES['texton_entropy']:
            assert node.get_parameter(spec.name).value == spec.default
            assert params[spec.name] == spec.default
            d = node.describe_parameter(spec.name)
            assert spec.description in d.description
        rate = node.describe_parameter('rate_hz').floating_point_range[0]
        assert (rate.from_value, rate.to_value) == (0.1, 1000.0)
        width = node.describe_parameter('image_width').integer_range[0]
        assert (width.from_value, width.to_value) == (8, 4096)
    finally:
        node.destroy_node()


def test_bad_start_values_fall_back_to_the_defaults(context):
    # an int for a float parameter, and an out-of-range int
    node, params = make_node(context, [('rate_hz', 13), ('samples', -4)])
    try:
        assert params['rate_hz'] == 13.0 and isinstance(params['rate_hz'], float)
        assert params['samples'] == 100 and node.get_parameter('samples').value == 100
    finally:
        node.destroy_node()


def test_changes_are_validated_and_a_refusal_keeps_the_old_value(context):
    applied = []
    node, params = make_node(context, prepare=dict,
                             apply=lambda prepared, changed: applied.append((prepared, changed)))
    try:
        ok, = node.set_parameters([Parameter('rate_hz', value=7.0)])
        assert ok.successful and params['rate_hz'] == 7.0
        prepared, changed = applied[-1]
        assert prepared['rate_hz'] == 7.0 and prepared['samples'] == 100
        assert changed == {'rate_hz'} and params.prepared is prepared
        for bad, words in ((('rate_hz', -1.0), 'out of range'),
                           (('rate_hz', 'fast'), 'Wrong parameter type'),
                           (('rate_hz', math.inf), 'out of range'),
                           (('dictionary', '/nonexistent.json'), 'no such file')):
            res, = node.set_parameters([Parameter(bad[0], value=bad[1])])
            assert not res.successful and words in res.reason, (bad, res.reason)
        assert node.get_parameter('rate_hz').value == 7.0 and params['rate_hz'] == 7.0
        assert len(applied) == 1                   # refused changes never reach apply
        # a value of another type is refused by rclpy itself (the declared type is fixed)
        res, = node.set_parameters([Parameter('rate_hz', value=5)])
        assert not res.successful and 'Wrong parameter type' in res.reason
        # a parameter that is not the node's own (use_sim_time) passes through
        ok, = node.set_parameters([Parameter('use_sim_time', value=True)])
        assert ok.successful
    finally:
        node.destroy_node()


def test_validation_happens_before_the_set_and_applying_after_it(context):
    seen = []

    def prepare(values):
        # on-set: the node's parameter still holds the old value, nothing is applied yet
        seen.append(('prepare', values['samples'], node.get_parameter('samples').value))
        if values['samples'] in (7, 8):
            raise ValueError(f'{values["samples"]} is refused')
        return values['samples']

    def apply(prepared, changed):
        # post-set: rclpy has taken the value
        seen.append(('apply', prepared, node.get_parameter('samples').value, changed))

    node = Node('plumbing_order', context=context)
    params = Parameters(node, 'texton_entropy', prepare, apply)
    try:
        assert params.prepared == 100 and seen == [('prepare', 100, 100)]
        for n in (7, 8):
            res, = node.set_parameters([Parameter('samples', value=n)])
            assert (res.successful, res.reason) == (False, f'{n} is refused')
            assert params['samples'] == 100 and node.get_parameter('samples').value == 100
        assert [s[0] for s in seen] == ['prepare'] * 3            # a refusal applies nothing
        res, = node.set_parameters([Parameter('samples', value=9)])
        assert res.successful and params['samples'] == 9 and params.prepared == 9
        assert seen[-2:] == [('prepare', 9, 100), ('apply', 9, 9, {'samples'})]
        # the same value again changes nothing, and nothing is applied
        res, = node.set_parameters([Parameter('samples', value=9)])
        assert res.successful and len(seen) == 5
    finally:
        node.destroy_node()


def test_start_values_that_do_not_go_together_fall_back_to_the_defaults(context):
    def prepare(values):
        if values['image_width'] < values['image_height']:
            raise ValueError('portrait frames are refused')
        return (values['image_width'], values['image_height'])

    node, params = make_node(context, [('image_width', 60), ('image_height', 90)],
                             prepare=prepare)
    try:
        assert params.prepared == (160, 120)
        assert node.get_parameter('image_width').value == 160
    finally:
        node.destroy_node()


def stamps(rate, seconds, t0=0.0):
    return [t0 + k / rate for k in range(int(round(rate * seconds)))]


def test_rate_gate_processes_the_rate_on_stamps():
    gate = RateGate(13.0)
    picked = [t for t in stamps(30.0, 3.0) if gate.due(t)]
    assert len(picked) == 39                             # 13 Hz of 90 frames at 30 Hz
    gaps = [b - a for a, b in zip(picked, picked[1:])]
    assert all(1 / 30 - 1e-9 <= g <= 3 / 30 + 1e-9 for g in gaps)
    # frames faster than the rate: each one due
    gate = RateGate(13.0)
    assert all(gate.due(t) for t in stamps(10.0, 2.0))


def test_rate_gate_restarts_on_a_jump_back_a_gap_and_a_new_rate():
    gate = RateGate(13.0)
    for t in stamps(30.0, 1.0, t0=100.0):
        gate.due(t)
    assert gate.due(5.0)                                 # jump back: due at once
    assert not gate.due(5.0 + 1 / 30)
    assert gate.due(50.0)                                # a long gap: due at once
    gate.set_rate(1.0)
    assert gate.due(50.0 + 1 / 30)                       # a new rate: the next frame is due
    assert not any(gate.due(50.0 + k / 30) for k in range(2, 30))
    assert gate.due(50.0 + 31 / 30)


def test_diagnostics_stats_window():
    now = [10.0]
    stats = Stats(clock=lambda: now[0])
    assert math.isnan(stats.take_window()[1])
    for k in range(10):
        now[0] = 10.0 + 0.1 * k
        stats.processed(0.001 * (k + 1))
    stats.count('frames_bad', 2)
    now[0] = 10.95
    rate, mean_ms, max_ms = stats.take_window()
    assert rate == 10 and mean_ms == pytest.approx(5.5) and max_ms == pytest.approx(10.0)
    assert stats.counts == {'processed': 10, 'frames_bad': 2}
    now[0] = 11.45                                       # 0.0-0.4 are older than 1 s now
    rate, mean_ms, _ = stats.take_window()
    assert rate == 5 and math.isnan(mean_ms)             # nothing new since the last report


def test_the_deadline_thread_expires_once_per_deadline_and_moves_with_each_arm():
    import threading
    import time
    from delfly_avoid.base.timing import Deadline
    fired = []
    event = threading.Event()

    def expire():
        fired.append(time.monotonic())
        event.set()
    d = Deadline(expire)
    d.start()
    try:
        t0 = time.monotonic()
        d.arm(t0 + 0.2)
        d.arm(t0 + 0.3)                         # moved on: expires once, not before 0.3 s
        assert event.wait(5.0)
        assert fired[0] - t0 >= 0.3 - 1e-3 and len(fired) == 1
        event.clear()
        d.arm(time.monotonic() + 0.05)
        d.disarm()                              # disarmed: never expires
        assert not event.wait(0.3) and len(fired) == 1
        d.arm(time.monotonic() - 1.0)           # a deadline in the past: at once
        assert event.wait(5.0) and len(fired) == 2
    finally:
        d.stop()
        d.join(5.0)
    assert not d.is_alive()


def test_a_cue_nobody_subscribes_to_is_neither_computed_nor_sent():
    from types import SimpleNamespace
    from delfly_avoid.nodes.messages import cue_answers
    from std_msgs.msg import Header
    computed = []

    class Publisher:
        def __init__(self, subscribers):
            self.subscribers = subscribers

        def get_subscription_count(self):
            return self.subscribers

    def row(name):
        return SimpleNamespace(name=name, compute=lambda output: computed.append(name))
    pubs = [(row('flow_halves'), Publisher(1)), (row('flow_columns'), Publisher(0)),
            (row('flow'), Publisher(2))]
    assert cue_answers(pubs, Header(), object()) == []    # compute gave None: nothing sent
    assert computed == ['flow_halves', 'flow']            # the columns: not even computed
