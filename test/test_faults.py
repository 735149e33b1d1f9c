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
The fault suite (``make faults``): fuzzed images and cues, hostile dictionary and room files.

Each scenario prints its figures. ``make test`` runs them short; ``make faults`` runs every
test marked ``faults`` with DELFLY_FAULTS_N=10000 fuzzed inputs and every fault of
``test_faults_realtime.py`` (the fault-table rows that have their own tests elsewhere carry
the same mark).
"""

import math
import os
import time

from delfly_avoid import topics as T
from delfly_avoid.base import params as P
from delfly_avoid.tools import demo
from delfly_avoid.tools.bench import pipeline as bench_pipeline
from geometry_msgs.msg import Vector3Stamped
from harness import cue_msg, image_msg, NodeProcess, probe_image_nodes
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

pytestmark = pytest.mark.faults
N = int(os.environ.get('DELFLY_FAULTS_N', '200'))
LONG = N > 1000                      # make faults: every node killed, not only optic_flow


def fuzzed_image(rng, t):
    """Return an Image message that is wrong in one or more ways (or, rarely, right)."""
    h, w = int(rng.integers(0, 300)), int(rng.integers(0, 400))
    encodings = ['mono8', 'mono16', 'rgb8', 'bgr8', 'rgba8', 'bgra8', 'yuv422',
                 'yuv422_yuy2', 'jpeg', '', 'x' * 5000, '16UC1', 'bayer_rggb8']
    msg = Image()
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int((t % 1) * 1e9)
    msg.height, msg.width = h, w
    msg.encoding = encodings[int(rng.integers(len(encodings)))]
    msg.is_bigendian = int(rng.integers(0, 2))
    msg.step = int(rng.choice([0, w, 2 * w, 3 * w, 4 * w, w + 7, 2 ** 31 - 1]))
    size = int(rng.choice([0, 1, h * max(msg.step, 1) % 2_000_000, int(rng.integers(0, 600_000))]))
    msg.data = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
    return msg


def rss_mb(node):
    return bench_pipeline.rss_mb(node.proc.pid)


def test_fuzzed_images_crash_nothing_and_every_good_frame_is_answered(tester):
    rng = np.random.default_rng(12)
    good = (np.arange(160 * 120, dtype=np.uint32).reshape(120, 160) * 2654435761 % 251).astype(
        np.uint8)
    tex_out = tester.collect(T.APPEARANCE, Vector3Stamped)
    flow_out = tester.collect(T.FLOW, Vector3Stamped)
    with NodeProcess('texton_entropy', params={'rate_hz': 1000.0}) as tex, \
            NodeProcess('optic_flow') as flow:
        probe_image_nodes(tester, {'texton_entropy': lambda: len(tex_out),
                                   'optic_flow': lambda: len(flow_out)})
        t, answered, rss = 100.0, 0, []
        start = time.monotonic()
        for k in range(N):
            t += 0.01
            tester.publish(T.CAMERA, fuzzed_image(rng, t), qos_profile_sensor_data)
            if k % 50 == 49:                 # a good frame: both nodes answer it
                t += 0.01
                want = (len(tex_out) + 1, len(flow_out) + 1)
                tester.spin(0.05)            # depth-1 queues: let the fuzz drain first
                assert tester.until(
                    lambda: tester.publish(T.CAMERA, image_msg(good, t),
                                           qos_profile_sensor_data),
                    lambda: len(tex_out) >= want[0] and len(flow_out) >= want[1], 10), k
                answered += 1
                rss.append(rss_mb(tex) + rss_mb(flow))
            else:
                tester.spin(0.002)
        assert tex.alive() and flow.alive(), tex.output() + flow.output()
        logs = tex.output() + flow.output()
    longest = max((len(line) for line in logs.splitlines()), default=0)
    print(f'\nimage fuzzing: {N} images in {time.monotonic() - start:.0f} s, 0 crashes, '
          f'{answered} good frames answered of {answered}, RSS of both nodes '
          f'{min(rss):.0f}-{max(rss):.0f} MB, longest log line {longest} characters')
    assert 'x' * 200 not in logs and longest < 600        # inputs are quoted briefly
    assert max(rss) - min(rss) < 100


@pytest.mark.parametrize('controller', ['paper', 'adaptive'])
def test_fuzzed_cues_only_ever_give_the_turn_or_straight(tester, controller):
    rng = np.random.default_rng(13)
    pool = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0, -0.0, 1e-300, 0.5, 1.9,
            2.0, 2.1, 1.0, 3.0, -1.0]
    cmd = tester.collect(T.RUDDER, Vector3Stamped)
    node = NodeProcess('rudder_controller', params={'input_timeout': 60.0,
                                                    'controller': controller})
    with node:
        def safe():
            t = tester.now()
            tester.publish(T.FLOW, cue_msg(t, 6.0, 0.5))
            tester.publish(T.APPEARANCE, cue_msg(t, 4.0, 100, 4.9))
        assert tester.until(safe, lambda: len(cmd) > 0, 20), node.output()
        for k in range(N):
            def value():
                return float(rng.choice(pool)) if rng.random() < 0.7 else \
                    float(rng.normal(0.0, 10.0))
            stamp = tester.now() + float(rng.choice([0.0, -0.3, 0.01, -1e6, 1e6]))
            stamp = max(stamp, 0.0) if rng.random() < 0.9 else 0.0     # 0: unset
            topic = T.FLOW if rng.random() < 0.6 else T.APPEARANCE
            tester.publish(topic, cue_msg(stamp, value(), value(), value()))
            if k % 20 == 0:
                tester.spin(0.001)
        tester.spin(0.5)
        assert node.alive(), node.output()
    values = {round(v, 6) for v in cmd.values()}
    print(f'\ncue fuzzing ({controller}): {N} cue messages, 0 crashes, {len(cmd)} commands, '
          f'values {sorted(values)}')
    c = P.defaults('rudder_controller')['adaptive.turn_command']
    turns = {-0.8} if controller == 'paper' else {-c, c}
    assert values <= {round(v, 6) for v in turns} | {0.0}, values


def test_hostile_dictionary_files_never_stop_the_running_node(tester, tmp_path):
    """Rows 1 and 7 at the node: each file is refused with a reason; frames go on."""
    import json
    from delfly_avoid.vision.textons import default_dictionary_path, TextonDictionary
    good = TextonDictionary.load(default_dictionary_path()).to_json()

    def variant(**changes):
        return json.dumps({**good, **changes})
    cases = {'made_by_number': variant(made_by=5), 'lattice_number': variant(lattice=5),
             'nested': '[' * 200000, 'huge_n': variant().replace('"n": 30', '"n": 1e400'),
             'negative_side': variant(w=-5, h=-5), 'odd_side': variant(w=-1, h=-25)}
    paths = {}
    for name, text in cases.items():
        paths[name] = tmp_path / f'{name}.json'
        paths[name].write_text(text)
    paths['sparse_1GB'] = tmp_path / 'big.json'
    with open(paths['sparse_1GB'], 'wb') as f:
        f.truncate(1 << 30)
    out = tester.collect(T.APPEARANCE, Vector3Stamped)
    frame = (np.arange(160 * 120).reshape(120, 160) * 37 % 256).astype(np.uint8)
    with NodeProcess('texton_entropy', params={'rate_hz': 1000.0}) as node:
        probe_image_nodes(tester, {'texton_entropy': lambda: len(out)})
        t, worst, peak = 500.0, 0.0, 0.0
        for name, path in paths.items():
            t0 = time.monotonic()
            (ok, reason), = tester.set_parameters('/texton_entropy', {'dictionary': str(path)})
            worst = max(worst, time.monotonic() - t0)
            peak = max(peak, rss_mb(node))
            assert not ok and reason and len(reason) < 400, (name, reason)
            t += 0.1
            want = len(out) + 1               # the old dictionary still answers frames
            assert tester.until(lambda: tester.publish(T.CAMERA, image_msg(frame, t),
                                                       qos_profile_sensor_data),
                                lambda: len(out) >= want, 10), name
        assert node.alive() and tester.get_parameters(
            '/texton_entropy', ['dictionary']) == {'dictionary': ''}
    print(f'\nhostile dictionaries: {len(paths)} files refused, 0 crashes, slowest refusal '
          f'{1e3 * worst:.0f} ms (the service call), node RSS at most {peak:.0f} MB')


def test_a_hostile_room_file_is_refused_and_the_simulator_flies_on(tester, tmp_path):
    bad = {'nested.json': '[' * 200000, 'nan.json': '{"walls": [{"from": [NaN, 0], '
           '"to": [1, 1]}]}', 'download.json': '{"walls": [{"from": [0, 0], "to": [1, 1], '
           '"texture": "skimage:download_all"}]}'}
    frames = tester.collect(T.CAMERA, Image, qos_profile_sensor_data)
    port = demo.free_udp_port()
    with NodeProcess('delfly_sim', params={'mavlink_connection': f'udpin:127.0.0.1:{port}'}) \
            as node:
        assert tester.wait_for(lambda: len(frames) > 5, 30), node.output()
        for name, text in bad.items():
            (tmp_path / name).write_text(text)
            (ok, reason), = tester.set_parameters('/delfly_sim', {'room': str(tmp_path / name)})
            assert not ok and reason and len(reason) < 400, (name, reason)
        n = len(frames)
        assert tester.wait_for(lambda: len(frames) > n + 5, 10) and node.alive()
        assert tester.get_parameters('/delfly_sim', ['room']) == {'room': 'office'}
    print(f'\nhostile room files: {len(bad)} refused, 0 crashes, the camera went on')
