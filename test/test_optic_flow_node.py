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

"""The optic_flow node as a real process: replayed bag vs the core, parameters, bad input."""

import math

from delfly_avoid import topics as T
from delfly_avoid.base.params import defaults
from delfly_avoid.sim.sequences import wall_approach
from delfly_avoid.vision.optic_flow import FlowConfig, OpticFlow
from geometry_msgs.msg import Vector3Stamped
from harness import (compressed_msg, image_msg, NodeProcess, probe_image_nodes, replay_bag,
                     write_bag)
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data

TOPIC = T.CAMERA
KEYS = ('tau', 'tau_sigma', 'yaw_rate')       # vector.x, .y, .z of optic_flow/cues


def outputs(tester):
    return tester.collect(T.FLOW, Vector3Stamped)


def column(out, key, start=0):
    """Return one cue of every answer from ``start`` on (tau, tau_sigma or yaw_rate)."""
    return np.array([v[KEYS.index(key)] for v in out.vectors()[start:]])


def ready(tester, node, out):
    """Probe until the node has answered, then forget the probes' answers."""
    try:
        probe_image_nodes(tester, {'optic_flow': lambda: len(out)})
    except AssertionError as e:
        raise AssertionError(f'{e}\n{node.output()}') from None
    out.msgs.clear()


def lockstep(tester, out):
    """Return an after_each that waits for the node's answer to message k."""
    def wait(k):
        assert tester.wait_for(lambda: len(out) >= k + 1, 5), k
    return wait


def test_replayed_bag_gives_the_cores_numbers(tester, tmp_path):
    s = wall_approach(tau_start=3.0, tau_end=0.4, yaw_rate_deg_s=0.0, degradation=1.0)
    bag = write_bag(str(tmp_path / 'approach'), [
        (f'/{TOPIC}', int((20 + t) * 1e9), image_msg(f, 20 + t))
        for f, t in zip(s['frames'], s['t'])])
    with NodeProcess('optic_flow', params={'use_sim_time': True}) as node:
        out = outputs(tester)
        ready(tester, node, out)
        n = replay_bag(tester, bag, after_each=lockstep(tester, out))
        assert node.alive()
    core = OpticFlow(FlowConfig.from_params(defaults('optic_flow')))
    stamps = [image_msg(f, 20 + t).header.stamp for f, t in zip(s['frames'], s['t'])]
    est = [core.update(f, st.sec + st.nanosec * 1e-9) for f, st in zip(s['frames'], stamps)]
    assert n == len(est) == len(out)
    # every answer carries the capture stamp of the image it comes from
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in out.msgs] == [
        (st.sec, st.nanosec) for st in stamps]
    assert {m.header.frame_id for m in out.msgs} == {'camera'}
    for key in KEYS:
        got = column(out, key)
        want = np.array([getattr(e, key) for e in est])
        assert np.array_equal(np.isnan(got), np.isnan(want)), key
        ok = ~np.isnan(want)
        assert np.array_equal(got[ok], want[ok]), key
    tau = column(out, 'tau')
    assert math.isnan(tau[0])                                   # first frame: no estimate
    true = np.array(s['tau'])
    sel = (true >= 0.5) & (true <= 3.0)
    print(f'node tau error (DelFly frames): '
          f'{np.nanmedian(np.abs(tau[sel] - true[sel]) / true[sel]):.3f}')


@pytest.mark.faults
def test_parameters_and_bad_input(tester):
    s = wall_approach(tau_start=2.0, tau_end=1.4)
    with NodeProcess('optic_flow') as node:
        out = outputs(tester)
        ready(tester, node, out)
        name = '/optic_flow'

        def send(frames, t0):
            start = len(out)
            for k, f in enumerate(frames):
                tester.publish(TOPIC, image_msg(f, t0 + k / 30), qos_profile_sensor_data)
                assert tester.wait_for(lambda: len(out) > start + k, 5)
            return column(out, 'tau', start)

        base = send(s['frames'][:8], 10.0)
        assert np.all(np.isfinite(base[1:]))
        # min_vectors above max_features: no estimate can be made -> NaN, said explicitly
        assert tester.set_parameters(name, {'min_vectors': 500}) == [(True, '')]
        assert np.all(np.isnan(send(s['frames'][:8], 20.0)))
        assert tester.set_parameters(name, {'min_vectors': 8}) == [(True, '')]
        assert np.all(np.isfinite(send(s['frames'][:8], 30.0)[1:]))
        for change in ({'window_size': 20}, {'max_features': 2}, {'quality_level': 0.0},
                       {'fov_horizontal_deg': 200.0}, {'flow_model': 'magic'},
                       {'min_features': 1000}, {'lens_model': 'fisheye'}):
            (ok, reason), = tester.set_parameters(name, change)
            assert not ok and reason, change
        # a lens that cannot be: an equidistant lens 170 deg wide, refused with its reason
        assert tester.set_parameters(name, {'lens_model': 'equidistant'}) == [(True, '')]
        (ok, reason), = tester.set_parameters(name, {'fov_horizontal_deg': 170.0})
        assert not ok and 'equidistant lens cannot see 170' in reason
        assert tester.set_parameters(name, {'lens_model': 'pinhole'}) == [(True, '')]
        assert np.all(np.isfinite(send(s['frames'][:4], 35.0)[1:]))   # a new core tracks
        got = tester.get_parameters(name, ['window_size', 'max_features', 'flow_model',
                                           'fov_horizontal_deg', 'lens_model'])
        assert got == {'window_size': 21, 'max_features': 100, 'flow_model': 'row_corrected',
                       'fov_horizontal_deg': 61.3, 'lens_model': 'pinhole'}
        # a jump back in time restarts tracking instead of giving a garbage tau
        after = send([s['frames'][0], s['frames'][1]], 5.0)
        assert math.isnan(after[0]) and math.isfinite(after[1])
        # bad frames are dropped with a logged error; the node keeps running
        bad = image_msg(s['frames'][0], 40.0)
        bad.encoding = 'bayer_rggb8'
        tester.publish(TOPIC, bad, qos_profile_sensor_data)
        assert tester.wait_for(lambda: 'unsupported encoding' in node.output(), 10)
        assert np.all(np.isfinite(send(s['frames'][:4], 50.0)[1:]))
        assert node.alive()
        assert 'unsupported encoding' in node.output()
        assert 'jumped back' in node.output()


def test_a_bag_of_png_compressed_images_gives_the_raw_frames_numbers(tester, tmp_path):
    """image_transport:=compressed: the lossless stream of a flight is the raw one, exactly."""
    s = wall_approach(tau_start=3.0, tau_end=0.6, yaw_rate_deg_s=5.0, degradation=1.0)
    topic = f'/{TOPIC}/compressed'
    bag = write_bag(str(tmp_path / 'approach'), [
        (topic, int((20 + t) * 1e9), compressed_msg(f, 20 + t, 'png'))
        for f, t in zip(s['frames'], s['t'])], storage='sqlite3')
    params = {'use_sim_time': True, 'image_transport': 'compressed'}
    with NodeProcess('optic_flow', params=params) as node:
        out = outputs(tester)
        try:
            probe_image_nodes(tester, {'optic_flow': lambda: len(out)}, topic=topic,
                              compressed=True)
        except AssertionError as e:
            raise AssertionError(f'{e}\n{node.output()}') from None
        out.msgs.clear()
        n = replay_bag(tester, bag, after_each=lockstep(tester, out))
        assert node.alive()
    core = OpticFlow(FlowConfig.from_params(defaults('optic_flow')))
    stamps = [image_msg(f, 20 + t).header.stamp for f, t in zip(s['frames'], s['t'])]
    est = [core.update(f, st.sec + st.nanosec * 1e-9) for f, st in zip(s['frames'], stamps)]
    assert n == len(est) == len(out)
    for key in KEYS:
        got, want = column(out, key), np.array([getattr(e, key) for e in est])
        assert np.array_equal(np.isnan(got), np.isnan(want)), key
        ok = ~np.isnan(want)
        assert ok.sum() > len(want) // 2 and np.array_equal(got[ok], want[ok]), key
