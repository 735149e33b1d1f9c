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

"""/diagnostics of the image nodes: achieved rate, processing time, drops, vectors."""

from delfly_avoid import topics as T
from delfly_avoid.base.timing import RateGate
from delfly_avoid.sim.sequences import wall_approach
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from harness import diagnostic_values, image_msg, NodeProcess, probe_image_nodes, RosTester
from rclpy.qos import qos_profile_sensor_data


def latest_status(collector, name):
    for msg in reversed(collector.msgs):
        for st in msg.status:
            if st.name.endswith(name):
                return st, {kv.key: kv.value for kv in st.values}
    return None, {}


def test_texton_and_flow_diagnostics():
    s = wall_approach(tau_start=3.0, tau_end=1.0)
    with RosTester('diag_test') as tester, NodeProcess('texton_entropy'), \
            NodeProcess('optic_flow') as flow:
        diag = tester.collect(T.DIAGNOSTICS, DiagnosticArray)
        entropy = tester.collect(T.APPEARANCE, Vector3Stamped)
        tau = tester.collect(T.FLOW, Vector3Stamped)
        before = probe_image_nodes(tester, {'texton_entropy': lambda: len(entropy),
                                            'optic_flow': lambda: len(tau)})
        tex_before = int(before['texton_entropy']['frames_received'])
        flow_before = int(before['optic_flow']['frames_received'])
        tex_processed_before = int(before['texton_entropy']['frames_processed'])
        # probe answers published before our readers had matched never arrive
        tex_lost = tex_processed_before - len(entropy)
        flow_lost = int(before['optic_flow']['frames_processed']) - len(tau)
        n, gate, due = 0, RateGate(13.0), 0
        for f, t in zip(s['frames'], s['t']):               # 2 s of 30 Hz frames
            want, want_h = len(tau) + 1, len(entropy) + 1
            tester.publish(T.CAMERA, image_msg(f, 100 + t), qos_profile_sensor_data)
            # lock-step with optic_flow, which answers every frame, and with texton_entropy
            # on the frames its rate gate processes (a model fed the same stamps says which)
            assert tester.wait_for(lambda: len(tau) >= want, 10), (n, flow.output())
            if gate.due(100 + t):
                due += 1
                assert tester.wait_for(lambda: len(entropy) >= want_h, 10), n
            n += 1
        done = len(tau)

        def reported(name, key, value):
            return any(int(v[key]) >= value for v in diagnostic_values(diag, name))
        # the reports that follow the last frame
        assert tester.wait_for(lambda: reported('optic_flow', 'frames_processed',
                                                done + flow_lost), 10)
        assert tester.wait_for(lambda: reported('texton_entropy', 'frames_processed',
                                                len(entropy) + tex_lost), 10)
        _, t = latest_status(diag, 'texton_entropy')
        received = int(t['frames_received']) - tex_before
        processed, dropped = int(t['frames_processed']), int(t['frames_dropped'])
        # the rate gate processes 13 Hz of the 30 Hz frames, exactly the model's; a frame it
        # skips may be overwritten in the depth-1 queue before the node takes it, so the
        # count received is only bounded
        assert processed - tex_processed_before == due == 27, (due, t)
        assert processed == len(entropy) + tex_lost, (processed, len(entropy), tex_lost)
        assert due <= received <= n, t
        assert processed + dropped == int(t['frames_received']), t
        assert float(t['target_rate_hz']) == 13.0
        st, f = latest_status(diag, 'optic_flow')
        assert int(f['frames_processed']) == int(f['frames_received']) == done + flow_lost, f
        assert int(f['frames_received']) - flow_before == n, f
        assert int(f['tracked_vectors']) >= 8, f
        # every probe (blank: no features) and the first frame of the approach (a gap
        # restarts tracking) have no estimate; every other frame has one
        assert int(f['frames_without_estimate']) == flow_before + 1, f
        assert st.level == DiagnosticStatus.OK and st.hardware_id == 'delfly'
