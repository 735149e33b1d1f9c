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
The executor a node runs on (nodes/common.run): SingleThreadedExecutor or EventsExecutor.

The pipeline on either is in test_rudder_pipeline.py (the same commands, turn and
release) and test_shutdown.py (a clean double Ctrl-C).
"""

import subprocess
import sys
import time

from delfly_avoid.nodes import common
from delfly_avoid.nodes.common import executor_name, StartupError
from harness import NodeProcess, RosTester
import psutil
import pytest


def test_the_executor_comes_from_the_command_line_then_the_environment(monkeypatch):
    monkeypatch.delenv('DELFLY_AVOID_EXECUTOR', raising=False)
    assert executor_name(['texton_entropy']) == 'events'          # the default
    assert executor_name(['x', '--executor', 'single']) == 'single'
    monkeypatch.setenv('DELFLY_AVOID_EXECUTOR', 'events')
    assert executor_name(['texton_entropy', '--ros-args', '-p', 'a:=1']) == 'events'
    assert executor_name(['x', '--executor', 'single', '--ros-args']) == 'single'
    assert executor_name(['x', '--executor=single']) == 'single'
    # after --ros-args it is a ROS argument, not ours
    assert executor_name(['x', '--ros-args', '--executor', 'single']) == 'events'
    monkeypatch.setenv('DELFLY_AVOID_EXECUTOR', 'fast')
    with pytest.raises(StartupError, match="executor 'fast' is not one of"):
        executor_name(['x'])


def test_a_jazzy_rclpy_without_the_events_executor_runs_the_nodes_on_the_single(monkeypatch):
    """The first Jazzy releases (rclpy before 7.1.4) have no rclpy.experimental.EventsExecutor."""
    monkeypatch.delenv('DELFLY_AVOID_EXECUTOR', raising=False)
    monkeypatch.setattr(common, 'events_available', lambda: False)
    assert executor_name(['texton_entropy']) == 'single'
    assert executor_name(['x', '--executor', 'events']) == 'events'     # asked for: said why
    with pytest.raises(StartupError, match=r'rclpy 7\.1\.4 or newer.*--executor single'):
        common.make_executor('events')


def test_an_idle_node_on_the_events_executor_does_not_spin():
    """The EventsExecutor.spin() of rclpy 7.1.6 takes a whole core; run() waits instead."""
    with RosTester('executor_test') as tester, NodeProcess(
            'rudder_controller', env={'DELFLY_AVOID_EXECUTOR': 'events'}) as node:
        assert tester.get_parameters('/rudder_controller', ['use_sim_time']), node.output()
        proc = psutil.Process(node.proc.pid)
        c0, t0 = proc.cpu_times(), time.monotonic()
        tester.spin(3.0)
        c1, t1 = proc.cpu_times(), time.monotonic()
        busy = (c1.user + c1.system - c0.user - c0.system) / (t1 - t0)
        assert busy < 0.3, f'{100 * busy:.0f} % of a core with no input'
        assert node.alive()
    assert node.proc.returncode == 0, node.output()


def test_the_nodes_run_opencv_on_one_thread_unless_opencv_is_told(monkeypatch):
    """The idle worker threads of OpenCV spin after each call: one thread, same results."""
    import cv2
    before = cv2.getNumThreads()
    try:
        monkeypatch.delenv(common.OPENCV_THREADS_ENV, raising=False)
        cv2.setNumThreads(2)
        common.one_opencv_thread()
        assert cv2.getNumThreads() == 1
        monkeypatch.setenv(common.OPENCV_THREADS_ENV, '2')        # OpenCV's own setting
        cv2.setNumThreads(2)
        common.one_opencv_thread()
        assert cv2.getNumThreads() == 2
    finally:
        cv2.setNumThreads(before)


def test_a_node_without_opencv_does_not_import_it_for_the_thread_setting():
    code = ('import sys; from delfly_avoid.nodes.common import one_opencv_thread; '
            'one_opencv_thread(); print("cv2" in sys.modules)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60, check=True)
    assert out.stdout.strip() == 'False'
