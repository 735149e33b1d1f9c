# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""The texton_entropy node as a real process: bag replay, parameters, bad input."""

import json
import math

from delfly_avoid import textons as T
from delfly_avoid.sim import textures
from delfly_avoid.sim.approach import zoom_approach
from harness import image_msg, NodeProcess, replay_bag, RosTester, write_bag
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import Float32

TOPIC = 'camera/image_raw'


@pytest.fixture
def tester():
    with RosTester('texton_test') as t:
        yield t


def start(tester, **params):
    node = NodeProcess('texton_entropy', params=params)
    out = tester.collect('appearance/entropy', Float32)
    assert tester.wait_for_subscribers(TOPIC), node.output()
    assert tester.wait_for_publishers('appearance/entropy'), node.output()
    return node, out


def send_frames(tester, frames, t0=100.0, dt=1 / 30, encoding='mono8', pace=1 / 30):
    for k, f in enumerate(frames):
        tester.publish(TOPIC, image_msg(f, t0 + k * dt, encoding), qos_profile_sensor_data)
        tester.spin(pace)


def test_approach_from_replayed_bag_with_sim_time(tester, tmp_path):
    """Paper sec. 2.2 through the node: a 90-frame zoom approach replayed from a bag."""
    frames = zoom_approach(textures.collage(seed=100), frames=90)
    bag = write_bag(str(tmp_path / 'approach'),
                    [(f'/{TOPIC}', int((50 + k / 30) * 1e9), image_msg(f, 50 + k / 30))
                     for k, f in enumerate(frames)])
    with start(tester, use_sim_time=True, samples=0, rate_hz=13.0)[0] as node:
        out = tester.collect('appearance/entropy', Float32)
        tester.spin(0.5)
        n = replay_bag(tester, bag, pace=1 / 30)
        tester.wait_for(lambda: len(out) >= 39, timeout=3)
        assert node.alive(), node.output()
    assert n == 90
    h = np.array(out.values())
    # 90 frames at 30 Hz, processed at 13 Hz: 39 frames (the rate gate runs on stamps)
    assert 36 <= len(h) <= 40, len(h)
    core = T.TextonEntropy(T.TextonDictionary.load(T.default_dictionary_path()), samples=0)
    expected = [core.entropy(f) for f in frames]
    # every published value is the core's value of one of the frames, in order
    idx = [int(np.argmin(np.abs(np.array(expected) - v))) for v in h]
    assert all(abs(expected[i] - v) < 1e-5 for i, v in zip(idx, h))
    assert idx == sorted(idx)
    slope = np.polyfit(np.array(idx) / 30.0, h, 1)[0]
    print(f'node approach: {len(h)} values, slope {slope:.3f} bit/s')
    assert slope < 0


def test_parameters_take_effect_and_invalid_ones_are_refused(tester, tmp_path):
    img = textures.make('poster', 320, seed=77)
    with start(tester, samples=100)[0] as node:
        name = '/texton_entropy'
        out = tester.collect('appearance/entropy', Float32)
        tester.spin(0.3)
        send_frames(tester, [img] * 30)
        tester.wait_for(lambda: len(out) >= 13, 2)
        base = len(out)
        assert 11 <= base <= 15, base                       # 13 Hz of 30 Hz frames
        assert all(v > 1.0 for v in out.values())
        # samples = 1: every histogram has one entry, entropy exactly 0
        assert tester.set_parameters(name, {'samples': 1}) == [(True, '')]
        out.msgs.clear()
        send_frames(tester, [img] * 30, t0=200.0)
        tester.wait_for(lambda: len(out) >= 12, 2)
        assert out.values() and all(v == 0.0 for v in out.values())
        # rate_hz = 5: 5 of 30 frames
        ok = tester.set_parameters(name, {'rate_hz': 5.0, 'samples': 0})
        assert ok == [(True, ''), (True, '')]
        out.msgs.clear()
        send_frames(tester, [img] * 30, t0=300.0)
        tester.spin(0.3)
        assert 4 <= len(out) <= 6, len(out)
        full = T.TextonEntropy(T.TextonDictionary.load(T.default_dictionary_path()),
                               samples=0).entropy(img)
        assert out.values()[0] == pytest.approx(full, abs=1e-5)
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


def test_every_encoding_gives_the_same_entropy_and_bad_frames_are_dropped(tester):
    img = textures.make('bricks', 240, seed=78)[:120, :160]
    with start(tester, samples=0, rate_hz=100.0)[0] as node:
        out = tester.collect('appearance/entropy', Float32)
        tester.spin(0.3)
        t = 10.0
        for enc in ('mono8', 'mono16', 'rgb8', 'bgr8', 'rgba8', 'bgra8', 'yuv422',
                    'yuv422_yuy2'):
            t += 0.1
            count = len(out)
            tester.publish(TOPIC, image_msg(img, t, enc), qos_profile_sensor_data)
            assert tester.wait_for(lambda: len(out) > count, 3), enc     # answered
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
        tester.wait_for(lambda: len(out) >= 8, 2)
        assert node.alive()
        log = node.output()
    v = out.values()
    assert len(v) == 8, (v, log)
    assert max(v) - min(v) < 0.02, v             # colour round trips differ by <= 1 level
    assert 'unsupported encoding' in log
    assert not any(math.isnan(x) for x in v)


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
