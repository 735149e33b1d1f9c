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
The cue table (delfly_avoid/cues.py): a new cue is one core function and one row.

* The table is what the topics, the types and the field docs are made of.
* A toy cue, the frame's mean brightness, is one function and one row registered here;
  a toy policy that needs it gets it for every image it decides, through the in-process
  engine (``sim/lockstep.py``) and through the optic_flow and rudder_controller nodes
  (in this process, so they see the row), the values equal to the frames' means.
* A column cue travels as a sensor_msgs/LaserScan and is read back unchanged.
"""

from dataclasses import dataclass
import math
import os
import threading
import time

from delfly_avoid import cues as C
from delfly_avoid import topics as T
from delfly_avoid.control import (Decision, ImageSync, Plugin, register, STRAIGHT,
                                  unregister)
from delfly_avoid.control.config import ControlConfig
from delfly_avoid.vision.lens import column_bearings
import numpy as np
import pytest


# ------------------------------------------------------------- the toy cue, whole: 2 items
def brightness(out):
    """Return the frame's mean gray level (0-255), as the message's x (y, z unused)."""
    return float(np.mean(out.frame)), 0.0, 0.0


BRIGHTNESS = C.Cue('brightness', 'toy/brightness', C.V3S, C.IMAGE, 'optic_flow',
                   'with:flow', (C.Field('vector.x', 'brightness', 'mean gray level (0-255)'),
                                 C.Field('vector.y', '', 'unused'),
                                 C.Field('vector.z', '', 'unused')),
                   brightness, 'one per frame')


# ------------------------------------------------------- a toy policy that needs the cue
@dataclass
class ToyConfig:
    """No parameters of its own."""


class ToyPolicy:
    """Fly straight; keep the brightness of every image decided, by stamp."""

    needs = frozenset({'brightness'})
    seen = {}                                     # stamp -> brightness, of every instance
    profiles = []                                 # the nearness profile of each image

    def __init__(self, config):
        self.config, self.state, self.turns, self.gate_blocks = config, STRAIGHT, 0, 0

    def counters(self):
        return {'turns': 0, 'gate_blocks': 0}

    def abort(self):
        return False

    def decide(self, t, image):
        if image is not None:
            ToyPolicy.seen[round(image.stamp, 6)] = image['brightness']
            ToyPolicy.profiles.append(image['tau_columns'])
        return Decision(0.0, STRAIGHT)


TOY = Plugin('toy', ToyPolicy, ToyConfig, params=(), summary='a test policy')


@pytest.fixture
def toy():
    C.register(BRIGHTNESS)
    register(TOY)
    ToyPolicy.seen, ToyPolicy.profiles = {}, []
    try:
        yield
    finally:
        unregister('toy')
        C.unregister('brightness')


# ------------------------------------------------------------------------------- the table
def test_the_topics_types_and_field_docs_are_the_table():
    assert [c.name for c in C.TABLE.values()] == ['flow', 'flow_halves', 'flow_columns',
                                                  'appearance', 'appearance_halves',
                                                  'appearance_columns']
    for cue in C.TABLE.values():
        assert T.TYPES[cue.topic] == cue.message
        assert T.FIELDS[cue.topic] == tuple((f.path, f.meaning) for f in cue.fields)
    assert (T.FLOW, T.FLOW_HALVES, T.APPEARANCE, T.APPEARANCE_HALVES) == (
        'optic_flow/cues', 'optic_flow/halves', 'appearance/cues', 'appearance/halves')
    published = {t for node in ('optic_flow', 'texton_entropy')
                 for d, t, _k, _x in T.NODE_TOPICS[node] if d == 'pub'}
    heard = {t for d, t, _k, _x in T.NODE_TOPICS['rudder_controller'] if d == 'sub'}
    assert heard == {c.topic for c in C.TABLE.values()} <= published
    # a frame's halves go out before its whole-image message
    assert [c.name for c in C.publish_order('optic_flow')] == ['flow_halves', 'flow_columns',
                                                               'flow']
    assert [c.name for c in C.publish_order('appearance')] == [
        'appearance_halves', 'appearance_columns', 'appearance']
    assert C.value_names() == ('tau', 'tau_sigma', 'yaw_rate', 'tau_left', 'tau_right',
                               'tau_columns', 'column_vectors', 'entropy', 'entropy_left',
                               'entropy_right', 'entropy_columns',
                               'appearance_column_samples')


def test_a_bad_row_is_refused_with_its_reason():
    bad = [BRIGHTNESS.__class__(**{**BRIGHTNESS.__dict__, **change}) for change in (
        {'per': 'pixel'}, {'source': 'sonar'}, {'sync': 'with:nothing'},
        {'fields': (C.Field('vector.x', 'tau', 'a value of flow'),)})]
    reasons = ('per must be', 'source must be', 'sync must be', 'belong to another cue')
    for cue, reason in zip(bad, reasons):
        with pytest.raises(ValueError, match=reason):
            C.register(cue)
    assert 'brightness' not in C.TABLE


def test_the_synchroniser_takes_a_new_row_through_its_one_path(toy):
    sync = ImageSync(ControlConfig(use_appearance=False))
    sync.needs = frozenset({'brightness'})
    sync.update('brightness', 1.0, (10.0,))            # once one has come, each is awaited
    sync.update('flow', 1.0, (2.0, 0.5, 0.0))
    assert sync.next_image(1.0)['brightness'] == 10.0
    sync.update('flow', 1.1, (2.0, 0.5, 0.0))
    assert sync.next_image(1.1) is None and sync.halves_waits == 1   # its brightness is due
    sync.update('brightness', 1.1, (20.0,))
    image = sync.next_image(1.1)
    assert (image.stamp, image.brightness, image.tau) == (1.1, 20.0, 2.0)
    assert math.isnan(image.entropy)
    with pytest.raises(ValueError, match='1 values'):
        sync.update('brightness', 1.2, (1.0, 2.0))


# --------------------------------------------------------------------------- both engines
def test_a_toy_cue_reaches_a_toy_policy_in_the_in_process_engine(toy):
    from delfly_avoid.sim.lockstep import fly, FlightConfig
    from delfly_avoid.sim.mav_vehicle import over_the_radio
    from delfly_avoid.sim.world import World
    cfg = FlightConfig(room='office', seed=3, duration=2.0, control={'controller': 'toy'})
    f = fly(cfg)
    # the frames again, flown with the same commands: the policy saw each one's mean
    world = World(f.room, cfg.vehicle, seed=cfg.seed, degradation=cfg.degradation,
                  fps=cfg.fps)
    want = {}
    for k, t in enumerate(f.rows['t']):
        want[round(t, 6)] = float(np.mean(world.frame))
        world.step(over_the_radio(f.rows['command'][k]))
    assert len(want) == 60 and ToyPolicy.seen == want
    assert len(set(want.values())) > 30                  # the frames differ: not a constant
    # the shipped column cue reaches it too: 5 columns once the flow has an estimate
    shaped = [p for p in ToyPolicy.profiles if np.ndim(p) == 1]
    assert len(shaped) >= 50 and all(len(p) == 5 for p in shaped)


def test_a_toy_cue_reaches_a_toy_policy_through_the_nodes(toy):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from delfly_avoid.nodes.optic_flow import OpticFlowNode
    from delfly_avoid.nodes.rudder_controller import RudderControllerNode
    from harness import image_msg
    from sensor_msgs.msg import Image as ImageMsg
    assert os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE') == 'LOCALHOST'
    context = rclpy.Context()
    rclpy.init(context=context, args=['--ros-args', '-p', 'controller:=toy',
                                      '-p', 'use_appearance:=false'])
    executor = SingleThreadedExecutor(context=context)
    nodes = []
    try:
        with_context = {'context': context}
        flow = _in_context(OpticFlowNode, with_context)
        ctl = _in_context(RudderControllerNode, with_context)
        nodes = [flow, ctl]
        source = rclpy.create_node('toy_camera', context=context)
        nodes.append(source)
        for n in nodes:
            executor.add_node(n)
        pub = source.create_publisher(ImageMsg, T.CAMERA, 10)
        rng = np.random.default_rng(5)
        base = rng.integers(0, 200, (120, 160))
        frames = [np.clip(base + 2 * k, 0, 255).astype(np.uint8) for k in range(20)]
        stop = threading.Event()

        def spin():
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.01)
        spinner = threading.Thread(target=spin)
        spinner.start()
        sent = {}                                       # stamp -> the frame's mean
        try:
            for gray in frames:           # each frame, stamped now, until it is decided
                end = time.monotonic() + 10.0
                stamp = None
                while stamp not in ToyPolicy.seen and time.monotonic() < end:
                    stamp = round(time.time(), 6)
                    sent[stamp] = float(np.mean(gray))
                    pub.publish(image_msg(gray, stamp))
                    wait = time.monotonic() + 0.3
                    while stamp not in ToyPolicy.seen and time.monotonic() < wait:
                        time.sleep(0.005)
        finally:
            stop.set()
            spinner.join()
        assert ctl.controller.config.controller == 'toy'
        seen = {s: v for s, v in ToyPolicy.seen.items() if s in sent}
        # until one brightness has come, none is waited for (a node may send none): the
        # first image may be decided before its own; every later one with it
        first = min(seen)
        assert math.isnan(seen[first]) or seen[first] == sent[first]
        assert all(v == sent[s] for s, v in seen.items() if s != first)
        assert {float(np.mean(g)) for g in frames[1:]} <= set(seen.values())   # each frame
        assert ctl.stats.counts['brightness_received'] >= 20
    finally:
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
        rclpy.try_shutdown(context=context)


def _in_context(node_class, kwargs):
    """Build a node class (its own __init__ names it) in the test's rclpy context."""
    from rclpy.node import Node
    original = Node.__init__

    def init(self, name, **kw):
        original(self, name, **{**kwargs, **kw})
    Node.__init__ = init
    try:
        return node_class()
    finally:
        Node.__init__ = original


# ---------------------------------------------------------------------------- column cues
def test_the_nearness_profile_is_a_laser_scan_right_to_left():
    from delfly_avoid.nodes.messages import decode_cue, encode_cue
    from delfly_avoid.vision.optic_flow import FlowEstimate
    from std_msgs.msg import Header
    est = FlowEstimate(tau=2.0, tau_columns=np.array([1.0, 2.0, np.nan, 4.0, -5.0]),
                       column_vectors=np.array([9, 8, 2, 6, 5]))
    cue = C.TABLE['flow_columns']
    msg = encode_cue(cue, Header(frame_id='camera'), cue.compute(C.FlowOutput(None, est,
                                                                              160, 61.3)))
    assert msg.angle_min == pytest.approx(-math.radians(61.3 * 0.4), abs=1e-6)
    assert msg.angle_increment == pytest.approx(math.radians(61.3 / 5), abs=1e-6)
    taus, vectors = decode_cue(cue, msg)
    assert taus.tolist()[:2] == [-5.0, 4.0] and math.isnan(taus[2])   # the right column first
    assert taus.tolist()[3:] == [2.0, 1.0] and vectors.tolist() == [5, 6, 2, 8, 9]
    assert cue.compute(C.FlowOutput(None, FlowEstimate(), 160, 61.3)) is None  # no estimate


def test_a_column_cue_travels_as_a_laser_scan_and_back():
    from delfly_avoid.nodes.messages import decode_cue, encode_cue
    from std_msgs.msg import Header

    def columns(out):
        cols = np.array_split(np.asarray(out.frame, float), 5, axis=1)[::-1]  # right first
        bearings = column_bearings(5)
        return (np.array([c.mean() for c in cols]), bearings[0], bearings[-1],
                bearings[1] - bearings[0])
    cue = C.Cue('toy_columns', 'toy/columns', C.SCAN, C.COLUMN, 'optic_flow', 'with:flow',
                (C.Field('ranges', 'toy_columns', 'mean gray level per column, right first'),
                 C.Field('angle_min', '', 'bearing of the right column (rad)'),
                 C.Field('angle_max', '', 'bearing of the left column (rad)'),
                 C.Field('angle_increment', '', 'between columns (rad)')), columns, '')
    gray = np.tile(np.arange(160, dtype=np.uint8), (120, 1))      # brighter to the right
    out = C.FlowOutput(gray, None, 160)
    msg = encode_cue(cue, Header(frame_id='camera'), cue.compute(out))
    assert msg.angle_min == pytest.approx(-math.radians(61.3 * 0.4), abs=1e-6)   # 24.52 deg
    assert msg.angle_max == pytest.approx(math.radians(61.3 * 0.4), abs=1e-6)
    assert msg.angle_increment == pytest.approx(math.radians(61.3 / 5), abs=1e-6)
    values, = decode_cue(cue, msg)
    assert values == pytest.approx([143.5, 111.5, 79.5, 47.5, 15.5], abs=1e-4)
    # through the synchroniser as an array, in the Image as one
    C.register(cue)
    try:
        sync = ImageSync(ControlConfig(use_appearance=False))
        sync.update('toy_columns', 1.0, (values,))
        sync.update('flow', 1.0, (2.0, 0.5, 0.0))
        assert sync.next_image(1.0)['toy_columns'].tolist() == values.tolist()
    finally:
        C.unregister('toy_columns')
