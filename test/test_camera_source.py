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
camera_source and video approaches: OpenCV's VideoCapture behind the pipeline.

* The capture core: a video written with cv2.VideoWriter (MJPG/AVI) reads back with its
  own timestamps, a folder in natural name order, a missing camera as a SourceError.
* The node: a video flows through camera_source into texton_entropy and optic_flow and
  every frame is answered, with stamps spaced at the file's frame rate; a folder replays
  in natural order; a missing device gives the error and the retry, never a crash.
* evaluate_cues --video: a rendered approach written to a video gives the labels and AUCs
  of the same frames read as a folder, within the codec's loss.
"""

import math
import os
import time

import cv2
from delfly_avoid import evaluation as E
from delfly_avoid import topics as T
from delfly_avoid.vision.capture import Backoff, FolderSource, open_source, SourceError
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from harness import diagnostic_values, NodeProcess
import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Image

FPS = 5.0              # slow enough that no loaded machine drops a frame at depth 1


def write_video(path, frames, fps=FPS, codec='MJPG'):
    """Write gray frames as an AVI with cv2.VideoWriter (MJPG, or lossless FFV1)."""
    h, w = frames[0].shape
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*codec), fps, (w, h))
    assert out.isOpened()
    for f in frames:
        out.write(cv2.cvtColor(f, cv2.COLOR_GRAY2BGR))
    out.release()
    return str(path)


def textured(n, seed=0):
    rng = np.random.default_rng(seed)
    base = cv2.GaussianBlur((rng.random((240, 320)) * 255).astype(np.uint8), (5, 5), 1.5)
    # a slow zoom: an approach, so optic flow has something to say
    return [cv2.resize(base[8 + k:232 - k, 10 + k:310 - k], (160, 120)) for k in range(n)]


def test_a_video_reads_back_with_its_own_timestamps(tmp_path):
    path = write_video(tmp_path / 'v.avi', textured(12), fps=20.0)
    src = open_source(path)
    assert src.kind == 'file' and src.rate == pytest.approx(20.0)
    times = []
    while True:
        frame, t = src.read()
        if frame is None:
            break
        assert frame.shape[:2] == (120, 160)
        times.append(t)
    assert len(times) == 12 and np.allclose(np.diff(times), 0.05, atol=1e-6)
    assert times[0] == 0.0 and src.rewind() and src.read()[1] == 0.0


def test_a_folder_reads_in_natural_name_order(tmp_path):
    for k in (10, 2, 1, 33, 3):
        cv2.imwrite(str(tmp_path / f'image_{k}.png'), np.full((12, 16), k, np.uint8))
    src = open_source(str(tmp_path))
    assert isinstance(src, FolderSource)
    values = []
    while True:
        frame, t = src.read()
        if frame is None:
            break
        values.append((int(frame[0, 0]), t))
    assert values == [(1, 0.0), (2, 1 / 30), (3, 2 / 30), (10, 3 / 30), (33, 4 / 30)]


def test_missing_sources_say_what_was_expected(tmp_path):
    with pytest.raises(SourceError, match='no camera device .*plugged in'):
        open_source('/dev/video_delfly_missing')
    with pytest.raises(SourceError, match='no such file or folder'):
        open_source(str(tmp_path / 'nothing.avi'))
    (tmp_path / 'junk.avi').write_bytes(b'not a video at all' * 100)
    with pytest.raises(SourceError, match='cannot read .* as a video'):
        open_source(str(tmp_path / 'junk.avi'))
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(SourceError, match='no images in the folder'):
        open_source(str(empty))
    b = Backoff(0.5, 3.0)
    assert [b.next_delay() for _ in range(5)] == [0.5, 1.0, 2.0, 3.0, 3.0]
    b.reset()
    assert b.next_delay() == 0.5


def stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_a_video_flows_through_camera_source_and_every_frame_is_answered(tester, tmp_path):
    n = 15
    video = write_video(tmp_path / 'approach.avi', textured(n))
    flow = tester.collect(T.FLOW, Vector3Stamped)
    tmg = tester.collect(T.APPEARANCE, Vector3Stamped)
    seen = tester.collect(T.CAMERA, Image, qos_profile_sensor_data)
    # texton_entropy answers every frame here (its rate above the video's)
    with NodeProcess('texton_entropy', params={'rate_hz': 100.0}) as te, \
            NodeProcess('optic_flow') as of, \
            NodeProcess('camera_source', params={'source': video, 'loop': True}) as cs:
        # the first pass may start before every subscription has matched; the second is
        # whole
        assert tester.wait_for(lambda: len(flow) >= 2.5 * n, 60), cs.output()
        got = {name: sorted({round(stamp(m), 6) for m in c.msgs})
               for name, c in (('flow', flow), ('tmg', tmg), ('camera', seen))}
        assert all(p.alive() for p in (te, of, cs))
    s0 = got['flow'][0]
    for name, stamps in got.items():
        k = (np.array(stamps) - s0) * FPS
        # every stamp on the video's own time grid: the start plus k / 5 Hz
        assert np.allclose(k, np.round(k), atol=1e-4), name
    answered = {int(round((s - s0) * FPS)) for s in set(got['flow']) & set(got['tmg'])}
    # a whole pass of the video (n consecutive frames) answered by both nodes
    first = min(answered)
    window = next(a for a in sorted(answered) if a >= first + 1)
    whole = [a for a in range(window, window + 2 * n) if
             all(b in answered for b in range(a, a + n))]
    assert whole, sorted(answered)
    # the cues answer the frames they come from: optic flow says the view expands
    taus = [m.vector.x for m in flow.msgs if math.isfinite(m.vector.x)]
    assert len(taus) > n and np.median(taus) > 0


def test_a_folder_replays_in_natural_order(tester, tmp_path):
    for k in range(1, 12):                       # image_1 .. image_11, values 10 k
        cv2.imwrite(str(tmp_path / f'image_{k}.png'), np.full((120, 160), 10 * k, np.uint8))
    seen = tester.collect(T.CAMERA, Image, qos_profile_sensor_data)
    with NodeProcess('camera_source', params={'source': str(tmp_path), 'rate_hz': 10.0,
                                              'loop': True}) as cs:
        assert tester.wait_for(lambda: len(seen) >= 25, 30), cs.output()
    values = [m.data[0] // 10 for m in seen.msgs]
    steps = {(b - a) % 11 for a, b in zip(values, values[1:])}
    assert steps == {1}, values                  # 1, 2, ..., 11, 1, 2, ...: never 1, 10, 11
    gaps = np.diff([stamp(m) for m in seen.msgs])
    assert np.allclose(gaps, 0.1, atol=1e-6)


def test_a_missing_camera_is_an_error_and_a_retry_never_a_crash(tester):
    diag = tester.collect(T.DIAGNOSTICS, DiagnosticArray)
    with NodeProcess('camera_source', params={'source': '/dev/video_delfly_missing',
                                              'reconnect_max_interval': 0.5}) as cs:
        def failures():
            values = list(diagnostic_values(diag, 'camera_source'))
            return int(values[-1]['open_failures']) if values else 0
        assert tester.wait_for(lambda: failures() >= 3, 30), cs.output()
        assert cs.alive()
        states = [s.message for m in diag.msgs for s in m.status
                  if s.name.endswith('camera_source')]
        assert any(s.startswith('retrying') and 'plugged in' in s for s in states), states
        assert 'no camera device' in cs.output()
        # a change to a file that cannot be read is refused, with the reason
        (ok, reason), = tester.set_parameters('/camera_source', {'source': '/no/such.avi'})
        assert not ok and 'no such file or folder' in reason
    assert cs.proc.returncode == 0


@pytest.fixture
def approach(tmp_path):
    """Render a straight flight at a wall, 3 s to 0.3 s at 30 Hz, as a folder and a video."""
    from delfly_avoid.sim.sequences import wall_approach
    seq = wall_approach(tau_start=3.0, tau_end=0.3, speed=1.0, degradation=0.5, seed=4)
    folder = tmp_path / 'frames'
    folder.mkdir()
    for k, f in enumerate(seq['frames']):
        cv2.imwrite(str(folder / f'image_{k}.png'), f)
    video = write_video(tmp_path / 'approach.avi', seq['frames'], fps=30.0)
    return str(folder), video, seq


# the largest AUC difference each codec may make: FFV1 is lossless, MJPG smooths the
# DelFly's sensor noise (0.065 measured on this approach, 2.2 gray levels per pixel)
CODECS = {'FFV1': 0.0, 'MJPG': 0.1}


@pytest.mark.parametrize('codec', sorted(CODECS))
def test_a_video_approach_gives_the_folders_labels_and_aucs(approach, tmp_path, codec):
    folder, _, seq = approach
    video = write_video(tmp_path / f'{codec}.avi', seq['frames'], fps=30.0, codec=codec)
    contact = 90                                  # tau 3 s at 30 Hz from frame 0
    a = E.images_folder(folder, 30.0, contact)
    b = E.video_sequence(video, contact_frame=contact)
    c = E.video_sequence(video, contact_time=3.0)
    assert len(a.frames) == len(b.frames) == len(seq['frames'])
    assert np.allclose(a.ttc, b.ttc, atol=1e-6) and np.allclose(b.ttc, c.ttc, atol=1e-6)
    assert np.allclose(a.ttc, seq['tau'], atol=1e-6)
    assert np.allclose(a.t, b.t, atol=1e-6)
    dictionary = E_dictionary()
    ta, tb = (E.compute_cues(s, dictionary) for s in (a, b))
    auc_a = {(r['rule'], r['tau_star']): r['auc'] for r in E.auc_table(ta)}
    auc_b = {(r['rule'], r['tau_star']): r['auc'] for r in E.auc_table(tb)}
    assert auc_a.keys() == auc_b.keys()
    worst = max(abs(auc_a[k] - auc_b[k]) for k in auc_a if math.isfinite(auc_a[k]))
    print(f'\nvideo ({codec}) vs folder, {len(auc_a)} AUCs: largest difference {worst:.3f}')
    assert worst <= CODECS[codec]
    # frames.csv: the file each frame came from, numbered as the labels number it
    assert list(ta['file'][:3]) == ['image_0.png', 'image_1.png', 'image_2.png']
    assert list(ta['frame'][:3]) == [0, 1, 2]


def E_dictionary():
    from delfly_avoid.vision.textons import default_dictionary_path, TextonDictionary
    return TextonDictionary.load(default_dictionary_path())


def test_evaluate_cues_takes_videos_and_refuses_a_contact_before_the_end(approach, tmp_path):
    from delfly_avoid.tools import evaluate_cues
    folder, video, _ = approach
    out = tmp_path / 'out'
    assert evaluate_cues.main(['--out', str(out), '--video', video, video,
                               '--contact-time', '3.0', '--quiet']) == 0
    frames = E.read_frames_csv(str(out / 'frames.csv'))
    assert len(frames['t']) == 2 * 82 and set(frames['source']) == {'video:approach'}
    with pytest.raises(SystemExit, match='lies before the last image'):
        evaluate_cues.main(['--out', str(out), '--video', video, '--contact-time', '1.0'])
    with pytest.raises(SystemExit, match='lies before the last image'):
        evaluate_cues.main(['--out', str(out), '--images', folder, '--fps', '30',
                            '--contact-frame', '50'])
    with pytest.raises(SystemExit, match='no folder .*folder of image files'):
        evaluate_cues.main(['--out', str(out), '--images', str(tmp_path / 'nope'),
                            '--fps', '30', '--contact-frame', '100'])
    with pytest.raises(SystemExit, match='no video file'):
        evaluate_cues.main(['--out', str(out), '--video', str(tmp_path / 'x.mp4'),
                            '--contact-frame', '100'])
    assert os.path.exists(out / 'auc.csv')


def test_a_replay_waits_for_its_subscriber_and_arrives_whole(tester, tmp_path):
    n = 30
    frames = [np.full((120, 160), 8 * k + 4, np.uint8) for k in range(n)]
    video = write_video(tmp_path / 'short.avi', frames, fps=15.0, codec='FFV1')
    with NodeProcess('camera_source', params={'source': video}) as cs:
        # no subscriber yet: it holds the first frame
        assert tester.wait_for(lambda: 'waiting for a subscriber' in cs.output(), 30), \
            cs.output()
        seen = tester.collect(T.CAMERA, Image, qos_profile_sensor_data)
        assert tester.wait_for(lambda: 'end of' in cs.output(), 60), cs.output()
        assert tester.wait_for(lambda: len(seen) >= n, 10), (len(seen), cs.output())
        assert cs.alive() and 'starting anyway' not in cs.output()
    assert [int(m.data[0]) for m in seen.msgs] == [8 * k + 4 for k in range(n)]
    gaps = np.diff([stamp(m) for m in seen.msgs])
    assert np.allclose(gaps, 1 / 15.0, atol=1e-3)


def test_a_replay_without_a_subscriber_starts_after_its_timeout(tmp_path):
    video = write_video(tmp_path / 'short.avi', textured(3), fps=15.0)
    with NodeProcess('camera_source', params={'source': video,
                                              'wait_for_subscriber_timeout': 0.5}) as cs:
        deadline = time.monotonic() + 30
        while 'end of' not in cs.output() and time.monotonic() < deadline:
            time.sleep(0.05)
        out = cs.output()
    assert 'no subscriber on /camera/image_raw after 0.5 s: starting anyway' in out, out
    assert 'after 3 frames' in out, out


def test_the_calibration_path_from_videos_to_a_running_controller(approach, tester, tmp_path):
    """docs/evaluation.md's path: approaches on video, the contact, calibrate, --params-file."""
    import yaml
    from delfly_avoid.sim.sequences import wall_approach
    from delfly_avoid.vision.textons import TextonDictionary
    from delfly_avoid.tools import evaluate_cues
    _, video, _ = approach
    other = wall_approach(tau_start=3.0, tau_end=0.3, speed=1.0, degradation=0.5, seed=7)
    second = write_video(tmp_path / 'second.avi', other['frames'], fps=30.0)
    out = tmp_path / 'calibration'
    assert evaluate_cues.main(['--out', str(out), '--video', video, second,
                               '--contact-time', '3.0', '--calibrate', '--max-fpr', '0.2',
                               '--quiet']) == 0
    path = out / 'calibrated_params.yaml'
    section = yaml.safe_load(path.read_text())['/**/rudder_controller']['ros__parameters']
    record = TextonDictionary.load(str(out / 'textons_calibrated.json')).calibration
    assert section == {'paper': record['thresholds'], 'adaptive': record['thresholds']}
    assert record['operating_point']['fpr'] <= 0.2 and record['operating_point']['tpr'] > 0.5
    names = [f'{p}.{k}' for p in section for k in section[p]]
    with NodeProcess('rudder_controller', params_file=str(path)):
        got = tester.get_parameters('/rudder_controller', names)
    assert got == {f'{p}.{k}': v for p in section for k, v in section[p].items()}
