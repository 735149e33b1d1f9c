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
The sim-time lock-step loop through the real node processes (``demo --lockstep``).

delfly_sim publishes /clock and renders frame k+1 only once rudder/command stamped with
frame k has come and its MAVLink override is at the vehicle end, so a seed gives one
flight: the same turns, collisions and poses, bit for bit, every time, and the same turns
as the in-process runner. Nothing here waits a fixed time: the flights end when the
simulator says so, the fault test waits for what the logs say.
"""

import json
import math
import os
import signal

from delfly_avoid.sim.lockstep import FlightConfig, fly
from delfly_avoid.sim.system import LOCKSTEP_EPOCH, RUDDER_FROM
from delfly_avoid.tools import demo
from delfly_avoid.tools.flight_analysis import read_flight
from delfly_avoid.tools.plot import flight_segments
from harness import kill_and_clean, mapped_shm_files, read_bag, sweep_killed
import numpy as np
import pytest

ROOM, SEED, SECONDS = 'office', 1, 20.0


def lockstep_flight(out, cues, controller=None, lens='delfly'):
    sets = ['--set', f'controller={controller}'] if controller else []
    opts = demo.parser().parse_args(['--room', ROOM, '--seed', str(SEED), '--cues', cues,
                                     '--duration', str(SECONDS), '--lockstep',
                                     '--lens', lens, '--output', str(out), *sets])
    summary = demo.run(opts)
    data, turns, collisions, _ = read_flight(os.path.join(str(out), 'bag'))
    return summary, np.array(data['pose']), turns, collisions


def _fly(item):
    out, cues, controller, executor, lens = item
    os.environ['DELFLY_AVOID_EXECUTOR'] = executor       # this worker's nodes run on it
    return lockstep_flight(out, cues, controller, lens)


@pytest.fixture(scope='module')
def flights(tmp_path_factory):
    from concurrent.futures import ProcessPoolExecutor
    import multiprocessing
    from delfly_avoid.tools.batch import _worker_domain
    base = tmp_path_factory.mktemp('lockstep')
    # the package's controller (adaptive), twice, the second time with every node on
    # rclpy's EventsExecutor (so one pair shows both: one seed, one flight, whatever the
    # executor); fig. 6's; each cue alone; none; the package's with the wide lens
    # (lens:=wide: the renderer, optic_flow and the controller)
    plan = (('adaptive', 'both', None, 'single', 'delfly'),
            ('again', 'both', None, 'events', 'delfly'),
            ('none', 'none', None, 'single', 'delfly'),
            ('appearance', 'appearance', None, 'single', 'delfly'),
            ('fig6', 'both', 'paper', 'single', 'delfly'),
            ('wide', 'both', None, 'single', 'wide'))
    # two at a time, as the batch flies them: each worker in a domain of its own (this
    # run's id + 2 and + 3; + 1 is conftest's live node), so the flights never meet; a
    # lock-step flight is the same however loaded the machine is
    first = (int(os.environ['ROS_DOMAIN_ID']) + 1) % 101 + 1
    with ProcessPoolExecutor(2, initializer=_worker_domain,
                             initargs=(multiprocessing.Value('i', 0), first)) as pool:
        done = pool.map(_fly, [(base / name, *how) for name, *how in plan])
        return {name: result for (name, *_how), result in zip(plan, done)}


def sim_log(summary):
    with open(os.path.join(os.path.dirname(summary['figure']), 'logs', 'delfly_sim.log')) as f:
        return f.read()


def test_the_same_seed_gives_the_same_flight_bit_for_bit(flights):
    """Flown twice, the second time with every node on the EventsExecutor."""
    (s1, pose1, turns1, coll1), (s2, pose2, turns2, coll2) = flights['adaptive'], flights['again']
    print(f'\nlock-step through the nodes: {SECONDS:.0f} s of sim time in '
          f'{s1["wall_time_s"]:.1f} / {s2["wall_time_s"]:.1f} s, real-time factor '
          f'{s1["real_time_factor"]:.2f} / {s2["real_time_factor"]:.2f}; '
          f'{len(turns1)} turns, {len(coll1)} collisions')
    for s in (s1, s2):
        log = sim_log(s)
        assert 'no answer' not in log, log[-2000:]       # every frame was answered
        assert s['frames_without_answer'] == 0
        assert s['flight_time_s'] == pytest.approx(SECONDS - 1 / 30, abs=0.01)  # 2 places
    assert len(turns1) >= 2
    assert turns1 == turns2                     # times, stamps, cues and values
    assert coll1 == coll2
    assert pose1.shape == pose2.shape and np.array_equal(pose1, pose2)
    assert all(code == 0 for code in s2['exit_codes'].values()), s2['exit_codes']


@pytest.mark.parametrize('name, cues, controller, lens', [
    ('adaptive', 'both', 'adaptive', 'delfly'),
    ('appearance', 'appearance', 'adaptive', 'delfly'),
    ('fig6', 'both', 'paper', 'delfly'), ('wide', 'both', 'adaptive', 'wide')])
def test_the_nodes_fly_the_in_process_runners_turns(flights, name, cues, controller, lens):
    s, pose, turns, collisions = flights[name]
    assert s['frames_without_answer'] == 0, sim_log(s)[-2000:]
    f = fly(FlightConfig(room=ROOM, cues=cues, seed=SEED, duration=SECONDS,
                         control={'controller': controller}, lens=lens))
    assert [(round(t['stamp'] - LOCKSTEP_EPOCH, 6), t['cues'], t['direction'])
            for t in turns] == \
        [(round(t['stamp'], 6), t['cues'], t['direction']) for t in f.turns]
    assert len(turns) >= 2
    for ours, theirs in zip(turns, f.turns):
        for key in ('tau', 'tau_sigma', 'yaw_rate', 'entropy', 'tau_left', 'tau_right',
                    'side_from'):
            assert ours.get(key) == theirs.get(key), (key, ours, theirs)
    assert len(collisions) == len(f.collisions)
    # the same path: the poses of every frame agree (the clocks differ by the epoch)
    assert len(pose) == len(f.rows['x'])
    assert np.allclose(pose[:, 1], f.rows['x'], atol=1e-9)
    assert np.allclose(pose[:, 2], f.rows['y'], atol=1e-9)


def test_the_paper_rule_has_fewer_collisions_than_the_released_rudder(flights):
    none = flights['none'][3]
    for name in ('adaptive', 'fig6'):
        assert len(flights[name][3]) < len(none), (name, len(flights[name][3]), len(none))
    assert flights['none'][2] == []             # no controller: no turns
    assert 'no answer' not in sim_log(flights['none'][0])


def test_the_released_rudder_hits_a_wall_and_a_relaunch_is_not_drawn_as_flight(flights):
    # the released rudder hits walls; each hit relaunches the DelFly at the room's start
    s, pose, turns, collisions = flights['none']
    assert s['collisions'] >= 1 and s['turns'] == 0 and turns == [], s
    t, xy = pose[:, 0], pose[:, 1:3]
    steps = np.hypot(*np.diff(xy, axis=0).T)
    assert len(collisions) >= 1 and steps.max() > 1.0     # the track does jump somewhere
    segments = flight_segments(t, [c['t'] for c in collisions])
    assert len(segments) == len(collisions) + 1
    # 0.6 m/s at 30 Hz is 0.02 m a frame: within a segment nothing jumps
    for seg in segments:
        if len(seg) > 1:
            assert np.hypot(*np.diff(xy[seg], axis=0).T).max() < 0.2


def _log(out, name):
    with open(os.path.join(out, 'logs', f'{name}.log'), errors='replace') as f:
        return f.read()


def test_kill_9_of_optic_flow_in_lock_step_hands_the_rudder_back(tmp_path):
    """The stale-input path in the closed loop: the flight goes on with the pilot."""
    own = kill_optic_flow_in_lock_step(tmp_path)
    # the killed process's own shared memory, left behind, goes once its peers stopped
    # (they mapped it to the end), and nothing but its own files and their companions
    removed = sweep_killed()
    assert any(name.startswith('fastrtps_port') for name in removed), removed
    assert set(removed) <= own | {f'{n}_el' for n in own} | {f'sem.{n}_mutex' for n in own}


def kill_optic_flow_in_lock_step(tmp_path):
    opts = demo.parser().parse_args(['--room', ROOM, '--seed', str(SEED), '--duration',
                                     '600', '--lockstep', '--output', str(tmp_path)])
    env = demo.run_env()
    procs = demo.start_nodes(opts, str(tmp_path), env)
    try:
        assert demo.wait_for_first_frame(procs, str(tmp_path)) is None
        # flying under our commands: the vehicle end holds the ground station's override
        assert demo.wait_for_line(procs, str(tmp_path), f'{RUDDER_FROM} ground station',
                                  120.0) is None
        victim = dict(procs)['optic_flow']
        own = mapped_shm_files(victim.pid)
        kill_and_clean(victim)
        rest = [(n, p) for n, p in procs if n != 'optic_flow']
        # the frame nobody answers counts as "no answer" and the flight goes on ...
        assert demo.wait_for_line(rest, str(tmp_path), 'no answer to the frame', 60.0) is None
        # ... the bridge releases the rudder, and the vehicle end has the pilot fly it
        assert demo.wait_for_line(rest, str(tmp_path), 'rudder released to the pilot', 60.0,
                                  name='mavlink_bridge') is None
        assert demo.wait_for_line(rest, str(tmp_path), f'{RUDDER_FROM} pilot', 60.0) is None
        assert all(p.poll() is None for _n, p in rest), {
            n: _log(str(tmp_path), n)[-1500:] for n, _p in rest}
    finally:
        codes = demo.stop_nodes(procs)
    assert {n: c for n, c in codes.items() if n != 'optic_flow'} == {
        n: 0 for n, _p in procs if n != 'optic_flow'}, codes
    summary = json.dumps(codes)
    assert codes['optic_flow'] == -signal.SIGKILL, summary
    return own


def test_the_first_lockstep_frame_waits_for_the_truth_subscribers():
    """
    With truth_subscribers = 1 the start waits for every ground-truth topic's subscriber.

    A recorder matched after a short flight has ended would miss all of sim/* (seen in 2 s
    flights: the bag had the cues and no pose), so the simulator's start waits for a
    subscriber on every ground-truth topic, not only for the camera.
    """
    import time
    from delfly_avoid import topics as T
    from delfly_avoid.nodes.delfly_sim import DelflySimNode
    from delfly_avoid.nodes.messages import history_qos, sensor_qos
    from mav_peer import free_port
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image

    def spin_until(executor, condition, timeout=30.0):
        end = time.monotonic() + timeout
        while not condition() and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        return condition()

    rclpy.init(args=['--ros-args', '-p', 'lockstep:=true', '-p', 'truth_subscribers:=1',
                     '-p', f'mavlink_connection:=udpin:127.0.0.1:{free_port()}'])
    executor = SingleThreadedExecutor()
    try:
        sim = DelflySimNode()
        probe = rclpy.create_node('truth_probe')
        frames = []
        probe.create_subscription(Image, T.CAMERA, frames.append, sensor_qos())
        executor.add_node(sim)
        executor.add_node(probe)
        assert spin_until(executor, lambda: sim.count_subscribers(T.CAMERA) > 0)
        assert sim._truth_readers() == 0
        later = time.monotonic() + 100.0        # as if any time had passed: still waiting
        assert not sim._ready(later) and not sim._ready(later + 10.0)
        assert frames == [] and sim.stats.counts.get('published', 0) == 0
        for topic in (T.SIM_POSE, T.SIM_TIME_TO_IMPACT, T.SIM_DISTANCE_AHEAD,
                      T.SIM_COLLISION, T.SIM_RUDDER):
            probe.create_subscription(T.message_class(T.TYPES[topic]), topic,
                                      lambda _m: None, history_qos(topic))
        assert spin_until(executor, lambda: sim._truth_readers() >= 1)
        now = time.monotonic()
        assert not sim._ready(now) and sim._ready(now + 1.0)   # then the 1 s of start-up
        assert spin_until(executor, lambda: len(frames) > 0)   # and the first frame comes
    finally:
        executor.shutdown()
        for node in executor.get_nodes():
            getattr(node, 'on_shutdown', lambda: None)()
            node.destroy_node()
        rclpy.try_shutdown()


def test_a_mavlink_port_taken_before_the_simulator_binds_it_starts_the_flight_again(
        tmp_path, monkeypatch, capsys):
    import socket
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(('127.0.0.1', 0))                  # another process's socket on "the" port
    ports = [taken.getsockname()[1]]
    monkeypatch.setattr(demo, 'free_udp_port', lambda: ports.pop() if ports else _free())
    try:
        opts = demo.parser().parse_args(['--room', ROOM, '--seed', str(SEED), '--cues',
                                         'none', '--duration', '2', '--lockstep',
                                         '--output', str(tmp_path / 'flight')])
        summary = demo.run(opts)
    finally:
        taken.close()
    out = capsys.readouterr().out
    logs = tmp_path / 'flight' / 'logs'
    told = out + ''.join(f'\n--- {name}.log ---\n' + (logs / f'{name}.log').read_text()[-2000:]
                         for name in ('delfly_sim', 'bag_recorder')
                         if (logs / f'{name}.log').exists())
    assert out.count('its MAVLink port was taken before it bound it') == 1, told
    assert summary['flight_time_s'] == pytest.approx(2 - 1 / 30, abs=0.01), told
    assert all(code == 0 for code in summary['exit_codes'].values()), told


def _free():
    # a port below the ephemeral range and the DDS ports (7400 and up): no bind(0) of
    # another process (the flight's own DDS sockets among them) can take it before the
    # simulator binds it, so the retry the test asks for is the only one
    import random
    import socket
    for port in random.Random().sample(range(2000, 7400), 500):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(('127.0.0.1', port))
            except OSError:
                continue
            return port
    raise RuntimeError('no free UDP port in 2000-7399')


def bag_of(summary):
    return os.path.join(os.path.dirname(summary['figure']), 'bag')


def newest(bag, topic):
    """Return the last message recorded on ``topic`` (rclpy), and how many there were."""
    found = [msg for name, _t, msg in read_bag(bag) if name == topic]
    return (found[-1] if found else None), len(found)


def test_the_room_markers_are_the_room_file(flights):
    from delfly_avoid.sim.world import load_room
    doc = load_room(ROOM).doc
    markers, _n = newest(bag_of(flights['adaptive'][0]), '/sim/room')
    assert markers is not None
    cubes = [m for m in markers.markers if m.action == m.ADD]
    walls = sorted((m for m in cubes if m.ns == 'walls'), key=lambda m: m.id)
    boxes = sorted((m for m in cubes if m.ns == 'boxes'), key=lambda m: m.id)
    assert len(walls) == len(doc['walls']) and len(boxes) == len(doc['boxes'])
    for m, w in zip(walls, doc['walls']):
        assert m.header.frame_id == 'map' and m.type == m.CUBE
        yaw = 2 * math.atan2(m.pose.orientation.z, m.pose.orientation.w)
        half = np.array([math.cos(yaw), math.sin(yaw)]) * m.scale.x / 2
        centre = np.array([m.pose.position.x, m.pose.position.y])
        ends = sorted([tuple(np.round(centre - half, 9)), tuple(np.round(centre + half, 9))])
        assert np.allclose(ends, sorted([tuple(w['from']), tuple(w['to'])]), atol=1e-9), w
        assert m.scale.z == pytest.approx(doc.get('height', 2.6))
    for m, b in zip(boxes, doc['boxes']):
        assert (m.pose.position.x, m.pose.position.y) == pytest.approx(tuple(b['center']))
        assert (m.scale.x, m.scale.y) == pytest.approx(tuple(b['size']))
        yaw = 2 * math.atan2(m.pose.orientation.z, m.pose.orientation.w)
        assert yaw == pytest.approx(math.radians(b.get('yaw_deg', 0.0)))


def test_the_path_is_the_flights_poses(flights):
    s, pose, _turns, _collisions = flights['adaptive']
    path, n = newest(bag_of(s), '/sim/path')
    assert n >= SECONDS / 0.5 - 1           # every 0.5 s of sim time, and at the end
    assert path.header.frame_id == 'map'
    got = np.array([(p.header.stamp.sec + p.header.stamp.nanosec * 1e-9, p.pose.position.x,
                     p.pose.position.y, 2 * math.atan2(p.pose.orientation.z,
                                                       p.pose.orientation.w))
                    for p in path.poses])
    # the last path holds the whole flight at 10 Hz: every third pose of sim/pose (30 Hz),
    # from the first, each the same pose at the same stamp
    want = pose[::3]
    assert got.shape == want.shape
    assert np.array_equal(got[:, :3], want[:, :3])
    assert np.allclose(got[:, 3], want[:, 3], atol=1e-12)


def test_the_collision_markers_are_the_collisions(flights):
    s, _pose, _turns, collisions = flights['none']
    markers, _n = newest(bag_of(s), '/sim/collision_markers')
    assert len(collisions) >= 1 and markers is not None
    got = np.array([(m.pose.position.x, m.pose.position.y) for m in markers.markers])
    want = np.array([(c['x'], c['y']) for c in collisions])
    assert got.shape == want.shape and np.allclose(got, want, atol=1e-3)   # JSON: 3 places


def test_the_flight_video_has_the_flights_frames_size_and_duration(flights):
    import cv2
    s = flights['adaptive'][0]
    video = s['video']
    assert video['path'].endswith('flight.mp4')
    cap = cv2.VideoCapture(video['path'])
    try:
        frames = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            if frames == 0:
                first = frame
            frames += 1
        fps = cap.get(cv2.CAP_PROP_FPS)
    finally:
        cap.release()
    assert fps == pytest.approx(video['fps'])
    assert frames == video['frames'] == round(s['flight_time_s'] * fps)
    assert frames / fps == pytest.approx(s['flight_time_s'], abs=1.0 / fps)
    assert first.shape[1::-1] == tuple(video['size'])
    # the overlay (2 x 160 px wide, 2 x 120 + 52 high) beside a square top view
    assert tuple(video['size']) == (320 + 292, 292)
