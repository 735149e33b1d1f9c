# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""/diagnostics of the image nodes: achieved rate, processing time, drops, vectors."""

from delfly_avoid.sim.sequences import wall_approach
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from harness import image_msg, NodeProcess, RosTester
from rclpy.qos import qos_profile_sensor_data


def latest_status(collector, name):
    for msg in reversed(collector.msgs):
        for st in msg.status:
            if st.name.endswith(name):
                return st, {kv.key: kv.value for kv in st.values}
    return None, {}


def test_texton_and_flow_diagnostics():
    s = wall_approach(tau_start=3.0, tau_end=1.0)
    with RosTester('diag_test') as tester, NodeProcess('texton_entropy') as tex, \
            NodeProcess('optic_flow') as flow:
        diag = tester.collect('/diagnostics', DiagnosticArray)
        assert tester.wait_for(lambda: tester.node.count_subscribers('camera/image_raw') >= 2,
                               15), tex.output() + flow.output()
        tester.spin(0.5)
        n = 0
        for f, t in zip(s['frames'], s['t']):               # 2 s of 30 Hz frames
            tester.publish('camera/image_raw', image_msg(f, 100 + t), qos_profile_sensor_data)
            tester.spin(1 / 30)
            n += 1
        tester.spin(2.5)                                     # two more 1 Hz reports
        _, t = latest_status(diag, 'texton_entropy')
        received = int(t['frames_received'])
        processed, dropped = int(t['frames_processed']), int(t['frames_dropped'])
        assert n - 3 <= received <= n, t                     # best effort, depth 1
        assert processed + dropped == received and abs(processed - n * 13 / 30) <= 2, t
        assert float(t['target_rate_hz']) == 13.0
        st, f = latest_status(diag, 'optic_flow')
        assert int(f['frames_processed']) == int(f['frames_received']) >= n - 3, f
        assert int(f['tracked_vectors']) >= 8, f
        assert f['frames_without_estimate'] == '1'            # the first frame only
        assert st.level == DiagnosticStatus.OK and st.hardware_id == 'delfly'
