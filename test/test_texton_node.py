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

"""The texton_entropy node as a real process: bag replay, parameters, bad input."""

import json
import math

from delfly_avoid import topics
from delfly_avoid.base.timing import RateGate
from delfly_avoid.sim import textures
from delfly_avoid.sim.approach import zoom_approach
from delfly_avoid.vision import textons as T
from geometry_msgs.msg import Vector3Stamped
from harness import (compressed_msg, image_msg, NodeProcess, probe_image_nodes, replay_bag,
                     write_bag)
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data

TOPIC = topics.CAMERA


def start(tester, **params):
    """Start the node and return (node, entropy collector) once it has answered a probe."""
    node = NodeProcess('texton_entropy', params=params)
    out = tester.collect(topics.APPEARANCE, Vector3Stamped)
    try:
        probe_image_nodes(tester, {'texton_entropy': lambda: len(out)})
    except AssertionError as e:
        node.__exit__()
        raise AssertionError(f'{e}\n{node.output()}') from None
    out.msgs.clear()
    return node, out


def send_frames(tester, out, frames, t0, rate_hz, dt=1 / 30, encoding='mono8'):
    """
    Send frames in lock-step with the node; return the entropies published for them.

    A RateGate fed the same stamps says which frames the node processes: the test waits
    for the answer to each of those before it sends the next frame, so no frame is lost to
    the depth-1 queue however slow the machine is, and the count is exact.
    """
    gate, start = RateGate(rate_hz), len(out)
    for k, f in enumerate(frames):
        want = len(out) + 1
        tester.publish(TOPIC, image_msg(f, t0 + k * dt, encoding), qos_profile_sensor_data)
        if gate.due(t0 + k * dt):
            assert tester.wait_for(lambda: len(out) >= want, 10), (k, len(out))
    return out.values()[start:]


def test_approach_from_replayed_bag_with_sim_time(tester, tmp_path):
    """Paper sec. 2.2 through the node: a 90-frame zoom approach replayed from a bag."""
    frames = zoom_approach(textures.collage(seed=100), frames=90)
    bag = write_bag(str(tmp_path / 'approach'),
                    [(f'/{TOPIC}', int((50 + k / 30) * 1e9), image_msg(f, 50 + k / 30))
                     for k, f in enumerate(frames)])
    node, out = start(tester, use_sim_time=True, samples=0, rate_hz=13.0)
    with node:
        gate = RateGate(13.0)

        def answered(k):            # lock-step: wait for the frames the rate gate processes
            if gate.due(50 + k / 30):
                due.append(k)
                assert tester.wait_for(lambda: len(out) >= len(due), 10), k
        due = []
        n = replay_bag(tester, bag, after_each=answered)
        assert node.alive(), node.output()
    assert n == 90
    h = np.array(out.values())
    # 90 frames at 30 Hz, processed at 13 Hz: 39 frames (the rate gate runs on stamps)
    assert len(h) == len(due) == 39, len(h)
    core = T.TextonEntropy(T.TextonDictionary.load(T.default_dictionary_path()), samples=0)
    # every published value is the core's value of the frame the rate gate picked
    expected = np.array([core.entropy(frames[k]) for k in due])
    assert np.allclose(h, expected, rtol=0, atol=1e-9)
    # each value carries the stamp of its frame, the samples and the largest entropy
    want = [image_msg(frames[k], 50 + k / 30).header.stamp for k in due]
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in out.msgs] == [
        (st.sec, st.nanosec) for st in want]
    assert {(y, z) for _x, y, z in out.vectors()} == {(0.0, math.log2(core.dictionary.n))}
    slope = np.polyfit(np.array(due) / 30.0, h, 1)[0]
    print(f'node approach: {len(h)} values, slope {slope:.3f} bit/s')
    assert slope < 0


@pytest.mark.faults
def test_parameters_take_effect_and_invalid_ones_are_refused(tester, tmp_path):
    img = textures.make('poster', 320, seed=77)
    node, out = start(tester, samples=100)
    with node:
        name = '/texton_entropy'
        base = send_frames(tester, out, [img] * 30, 100.0, 13.0)
        assert len(base) == 13                               # 13 Hz of 30 Hz frames
        assert all(v > 1.0 for v in base)
        # samples = 1: every histogram has one entry, entropy exactly 0
        assert tester.set_parameters(name, {'samples': 1}) == [(True, '')]
        one = send_frames(tester, out, [img] * 30, 200.0, 13.0)
        assert len(one) == 13 and all(v == 0.0 for v in one)
        # rate_hz = 5: 5 of 30 frames
        ok = tester.set_parameters(name, {'rate_hz': 5.0, 'samples': 0})
        assert ok == [(True, ''), (True, '')]
        five = send_frames(tester, out, [img] * 30, 300.0, 5.0)
        assert len(five) == 5, five
        full = T.TextonEntropy(T.TextonDictionary.load(T.default_dictionary_path()),
                               samples=0).entropy(img)
        assert five[0] == pytest.approx(full, abs=1e-5)
        # refused: out of range, wrong type, missing file, a bad dictionary file
        bad_file = tmp_path / 'bad.json'
        bad_file.write_text(json.dumps({'format': 'delfly_avoid/texton-dictionary',
                                        'version': 1, 'n': 3, 'w': 5, 'h': 5,
                                        'textons': [[1, 2]]}))
        for change in ({'rate_hz': -1.0}, {'samples': -5}, {'rate_hz': 'fast'},
                       {'dictionary': '/nonexistent/d.json'},
                       {'dictionary': str(bad_file)}, {'image_width': 2}):
            (ok, reason), = tester.set_parameters(name, change)
            assert not ok and reason, change
        got = tester.get_parameters(name, ['rate_hz', 'samples', 'dictionary', 'image_width'])
        assert got == {'rate_hz': 5.0, 'samples': 0, 'dictionary': '', 'image_width': 160}
        # a good dictionary file is accepted
        good = tmp_path / 'good.json'
        T.TextonDictionary.load(T.default_dictionary_path()).save(str(good))
        assert tester.set_parameters(name, {'dictionary': str(good)}) == [(True, '')]
        assert node.alive()


@pytest.mark.faults
def test_every_encoding_gives_the_same_entropy_and_bad_frames_are_dropped(tester):
    img = textures.make('bricks', 240, seed=78)[:120, :160]
    node, out = start(tester, samples=0, rate_hz=100.0)
    with node:
        t = 10.0
        for enc in ('mono8', 'mono16', 'rgb8', 'bgr8', 'rgba8', 'bgra8', 'yuv422',
                    'yuv422_yuy2'):
            t += 0.1
            count = len(out)
            tester.publish(TOPIC, image_msg(img, t, enc), qos_profile_sensor_data)
            assert tester.wait_for(lambda: len(out) > count, 10), enc     # answered
            # bad frames in between: unknown encoding, short data, zero size
            bad = image_msg(img, t + 0.03)
            bad.encoding = 'jpeg'
            short = image_msg(img, t + 0.05)
            short.data = bytes(10)
            empty = image_msg(img, t + 0.07)
            empty.height = 0
            for m in (bad, short, empty):
                tester.publish(TOPIC, m, qos_profile_sensor_data)
                tester.spin(0.03)
        assert tester.wait_for(lambda: 'unsupported encoding' in node.output(), 10)
        assert node.alive()
        log = node.output()
    v = out.values()
    assert len(v) == 8, (v, log)
    assert max(v) - min(v) < 0.02, v             # colour round trips differ by <= 1 level
    assert 'unsupported encoding' in log
    assert not any(math.isnan(x) for x in v)


@pytest.mark.faults
def test_invalid_start_values_are_refused_and_the_node_runs(tester):
    """A wrong type, an out-of-range value or a bad file at start: defaults, not a crash."""
    node = NodeProcess('texton_entropy', params={'rate_hz': 13, 'samples': -4,
                                                 'dictionary': '/nonexistent.json'})
    with node:
        assert tester.wait_for_subscribers(TOPIC), node.output()
        got = tester.get_parameters('/texton_entropy', ['rate_hz', 'samples', 'dictionary'])
        assert got == {'rate_hz': 13.0, 'samples': 100, 'dictionary': ''}
        assert node.alive()
        log = node.output()
    assert 'invalid start value of rate_hz' in log and 'invalid start value of samples' in log


def test_the_old_name_of_half_samples_is_taken_at_start_and_refused_later(tester):
    """side_samples (the old name) sets half_samples at start, with a warning, for a release."""
    node = NodeProcess('texton_entropy', params={'side_samples': 7})
    with node:
        assert tester.wait_for_subscribers(TOPIC), node.output()
        got = tester.get_parameters('/texton_entropy', ['half_samples'])
        assert got == {'half_samples': 7}
        (ok, reason), = tester.set_parameters('/texton_entropy', {'side_samples': 9})
        assert not ok and 'half_samples' in reason
        assert tester.get_parameters('/texton_entropy', ['half_samples']) == {'half_samples': 7}
        assert node.alive()
        log = node.output()
    assert 'side_samples is now half_samples' in log


def test_compressed_images_give_the_raw_entropy_and_a_corrupt_one_is_dropped(tester):
    """image_transport:=compressed: JPEG and PNG on camera/image_raw/compressed."""
    img = textures.make('bricks', 240, seed=78)[:120, :160]
    full = T.TextonEntropy(T.TextonDictionary.load(T.default_dictionary_path()), samples=0)
    raw = full.entropy(img)
    node = NodeProcess('texton_entropy', params={'image_transport': 'compressed',
                                                 'samples': 0, 'rate_hz': 100.0})
    out = tester.collect(topics.APPEARANCE, Vector3Stamped)
    with node:
        topic = topics.CAMERA + '/compressed'
        got = {}
        for k, kind in enumerate(('png', 'jpeg')):
            t = 10.0 + k
            assert tester.until(
                lambda: tester.publish(topic, compressed_msg(img, t, kind),
                                       qos_profile_sensor_data),
                lambda: any(m.header.stamp.sec == int(t) for m in out.msgs)), node.output()
            got[kind] = next(m.vector.x for m in out.msgs if m.header.stamp.sec == int(t))
        corrupt = compressed_msg(img, 12.0, 'jpeg')
        corrupt.data = bytes(corrupt.data[:40]) + bytes(200)
        tester.publish(topic, corrupt, qos_profile_sensor_data)
        assert tester.wait_for(lambda: 'corrupt compressed image' in node.output(), 10)
        assert node.alive()
    assert got['png'] == pytest.approx(raw, abs=1e-9)        # PNG is lossless
    assert abs(got['jpeg'] - raw) < 0.05, (got, raw)          # JPEG at quality 95
