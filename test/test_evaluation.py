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

"""The evaluation core against known answers: labels, slopes, ROC/AUC, calibration."""

import itertools
import math

import cv2
from delfly_avoid import evaluation as E
import numpy as np
import pytest


def table(ttc, tau=None, sigma=None, tmg=None, seq=None):
    n = len(ttc)
    nan = np.full(n, np.nan)
    return {'source': np.array(['s'] * n), 'sequence': np.array(seq if seq is not None
                                                                else ['a'] * n),
            'frame': np.arange(n), 'file': np.array([''] * n), 't': np.arange(n) / 30.0,
            'ttc_true': np.asarray(ttc),
            'tau': nan if tau is None else np.asarray(tau, float),
            'tau_sigma': nan if sigma is None else np.asarray(sigma, float),
            'yaw_rate': nan, 'entropy_all': nan if tmg is None else np.asarray(tmg, float),
            'entropy_s100': nan if tmg is None else np.asarray(tmg, float)}


def test_images_folder_labels(tmp_path):
    img = np.zeros((120, 160), np.uint8)
    for k in range(1, 100):                   # image_1 .. image_99, written out of order
        cv2.imwrite(str(tmp_path / f'image_{(k * 37) % 99 + 1}.png'), img + k % 7)
    seq = E.images_folder(str(tmp_path), fps=30.0, contact_frame=100)
    assert len(seq.frames) == 99
    k = np.arange(1, 100)
    assert np.allclose(seq.ttc, (100 - k) / 30.0) and np.allclose(seq.t, k / 30.0)
    assert seq.ttc[0] == pytest.approx(99 / 30) and seq.ttc[-1] == pytest.approx(1 / 30)
    # frames.csv numbers a frame as the labels do, and names its file: image_1 is frame 1
    assert seq.numbers[:3] == [1, 2, 3] and seq.files[:2] == ['image_1.png', 'image_2.png']
    # natural order: image_2 before image_10
    assert E.natural_key('image_2.png') < E.natural_key('image_10.png')
    assert E.frame_numbers(['a.png', 'b.png']) == [0, 1]          # no numbers: positions


def test_labelled_folder(tmp_path):
    img = np.zeros((12, 16), np.uint8)
    for name in ('b.png', 'a.png', 'c.png'):
        cv2.imwrite(str(tmp_path / name), img)
    (tmp_path / 'labels.csv').write_text('file,t,ttc\nc.png,0.0,3.0\na.png,0.5,2.5\n')
    seq = E.labelled_folder(str(tmp_path), str(tmp_path / 'labels.csv'))
    assert list(seq.ttc) == [3.0, 2.5] and list(seq.t) == [0.0, 0.5]
    (tmp_path / 'plain.csv').write_text('t,ttc\n0,3\n1,2\n2,1\n')
    seq = E.labelled_folder(str(tmp_path), str(tmp_path / 'plain.csv'))
    assert list(seq.ttc) == [3.0, 2.0, 1.0] and np.all(np.isnan(seq.distance))
    (tmp_path / 'stereo.csv').write_text('t,ttc,distance\n0,3,3.1\n1,2,\n2,1,0.9\n')
    seq = E.labelled_folder(str(tmp_path), str(tmp_path / 'stereo.csv'))
    assert seq.distance[[0, 2]].tolist() == [3.1, 0.9] and math.isnan(seq.distance[1])
    (tmp_path / 'bad.csv').write_text('time,contact\n0,3\n')
    with pytest.raises(ValueError):
        E.labelled_folder(str(tmp_path), str(tmp_path / 'bad.csv'))


def test_slopes_are_least_squares_lines():
    t = np.arange(90) / 30.0
    tab = table(np.zeros(180), tmg=np.concatenate([4.0 - 0.5 * t, 2.0 + 0.25 * t]),
                seq=['a'] * 90 + ['b'] * 90)
    tab['t'] = np.concatenate([t, t])
    rows = E.entropy_slopes(tab)
    assert [r['sequence'] for r in rows] == ['a', 'b']
    assert rows[0]['slope'] == pytest.approx(-0.5) and rows[1]['slope'] == pytest.approx(0.25)
    assert rows[0]['intercept'] == pytest.approx(4.0)
    assert E.negative_share(rows) == 0.5


@pytest.mark.parametrize('tau_star', E.TAU_STARS)
def test_a_cue_falling_with_the_true_ttc_gives_auc_1(tau_star):
    ttc = np.linspace(3.0, 0.0, 91)
    tab = table(ttc, tau=ttc * 1.1 + 0.05, sigma=np.full(91, 0.5), tmg=2.0 + ttc)
    for row in E.auc_table(tab, tau_stars=[tau_star]):
        assert row['auc'] == pytest.approx(1.0), row
        # the envelope is over a grid of 24 quantiles: near, not at, the exact threshold
        assert 0.98 <= row['auc_envelope'] <= 1.0, row


def test_a_random_cue_gives_auc_one_half():
    rng = np.random.default_rng(7)
    ttc = rng.uniform(0, 3, 20000)
    tab = table(ttc, tau=rng.uniform(0, 5, 20000), sigma=rng.uniform(0, 3, 20000),
                tmg=rng.uniform(1, 4, 20000))
    rows = E.auc_table(tab, tau_stars=[4 / 3])
    for row in rows:
        assert abs(row['auc'] - 0.5) <= 0.05, row
        assert abs(row['auc_envelope'] - 0.5) <= 0.05, row


def test_the_roc_is_scikit_learns_and_the_rules_combine_ranks():
    from sklearn.metrics import roc_auc_score
    rng = np.random.default_rng(3)
    ttc = rng.uniform(0, 3, 500)
    tmg = ttc + rng.normal(0, 1, 500)
    tab = table(ttc, tau=rng.uniform(0, 5, 500), sigma=rng.uniform(0, 3, 500), tmg=tmg)
    cues, y = E.cue_values(tab), E.labels(tab, 1.0)
    assert E.roc('tmg', cues, y)[2] == pytest.approx(roc_auc_score(y, -tmg))
    r = {k: E.ranks(cues[k]) for k in ('tau', 'sigma', 'tmg')}
    assert np.array_equal(E.rule_score('tau_and_sigma_or_tmg', cues),
                          np.minimum(np.maximum(r['tau'], r['sigma']), r['tmg']))


def test_negative_and_nan_tau_never_fire():
    tab = table([0.5, 0.5, 2.5, 2.5], tau=[-0.3, np.nan, 1.0, 1.5])
    cues = E.cue_values(tab)
    assert np.isnan(cues['tau'][:2]).all()
    assert np.isinf(E.rule_score('tau', cues)[:2]).all()
    # the two positives can never fire: ranked below both negatives -> AUC 0
    assert E.roc('tau', cues, E.labels(tab, 1.0))[2] == pytest.approx(0.0)


def brute_force(tab, tau_star, max_fpr, grids):
    """Plain loops over every combination: the most TPs at FPR <= max_fpr, ties as documented."""
    tau, sigma, tmg = (np.asarray(tab[k], float) for k in ('tau', 'tau_sigma', 'entropy_s100'))
    ttc = np.asarray(tab['ttc_true'])
    pos = [(0 <= c < tau_star) for c in ttc]
    n_pos, n_neg = sum(pos), len(pos) - sum(pos)
    best = None
    for a, b, c in itertools.product(grids['tau'], grids['sigma'], grids['tmg']):
        tp = fp = 0
        for k in range(len(ttc)):
            fire = (0 <= tau[k] < a and sigma[k] < b) or tmg[k] < c
            tp += fire and pos[k]
            fp += fire and not pos[k]
        if fp <= max_fpr * n_neg and (best is None or (tp, -fp) > best[0]):
            best = ((tp, -fp), (a, b, c))
    return best[1], best[0][0] / n_pos


def test_calibration_picks_what_a_brute_force_search_picks():
    rng = np.random.default_rng(11)
    n = 300
    ttc = rng.uniform(0, 3, n)
    tau = np.where(rng.random(n) < 0.1, np.nan, ttc + rng.normal(0, 0.6, n))
    sigma = np.abs(rng.normal(1.0, 0.7, n))
    tmg = 2.0 + 0.5 * ttc + rng.normal(0, 0.4, n)
    tab = table(ttc, tau=tau, sigma=sigma, tmg=tmg)
    cues = E.cue_values(tab)
    grids = E.default_grids(cues, levels=8)
    for max_fpr in (0.02, 0.1, 0.3):
        cal = E.calibrate(tab, tau_star=4 / 3, max_fpr=max_fpr, grids=grids)
        want, tpr = brute_force(tab, 4 / 3, max_fpr, grids)
        assert (cal.tau_max, cal.tau_sigma_max, cal.entropy_threshold) == want, max_fpr
        assert cal.tpr == pytest.approx(tpr) and cal.fpr <= max_fpr
    assert 'entropy_threshold: ' in E.params_yaml(cal)


def test_frames_csv_round_trip(tmp_path):
    tab = table(np.linspace(3, 0, 5), tau=[np.nan, 1, 2, 3, 4], sigma=np.ones(5),
                tmg=np.arange(5.0))
    E.write_frames_csv(str(tmp_path / 'frames.csv'), tab)
    back = E.read_frames_csv(str(tmp_path / 'frames.csv'))
    assert math.isnan(back['tau'][0]) and list(back['tau'][1:]) == [1, 2, 3, 4]
    assert np.allclose(back['ttc_true'], tab['ttc_true'])
    assert np.all(np.isnan(back['distance']))          # a table without distances


def test_entropy_by_distance_known_answer():
    d = np.array([0.5, 1.0, 1.4, 2.0, 4.0, 4.5, 6.0, np.nan])
    tab = {'distance': d, 'entropy_s100': np.array([1.0, 2.0, 3.0, 2.5, 3.0, 3.4, 3.5, 0.0])}
    rows = E.entropy_by_distance(tab, thresholds=[2.5, 3.2])
    assert [(r['lo'], r['frames'], r['median']) for r in rows] == \
        [(0.0, 3, 2.0), (1.5, 1, 2.5), (3.0, 2, 3.2), (5.0, 1, 3.5)]
    assert rows[0]['below'] == pytest.approx([2 / 3, 1.0]) and rows[2]['below'] == [0.0, 0.5]
    assert rows[0]['p10'] == pytest.approx(1.2) and rows[0]['p90'] == pytest.approx(2.8)
    text = E.format_distance_table(rows, [2.5, 3.2])
    assert '0-1.5' in text and '>= 5' in text and '66.7%' in text


def test_photo_approach_stops_at_native_resolution_and_labels_a_constant_pace():
    from delfly_avoid.sim.approach import photo_approach
    rng = np.random.default_rng(0)
    big = (rng.random((2304, 3072)) * 255).astype(np.uint8)       # the paper's photo size
    frames, ttc, zoom = photo_approach(big)
    assert len(frames) == 90 and frames[0].shape == (120, 160)
    assert zoom == pytest.approx(12.5)                              # 2000 px -> 160 px
    assert np.allclose(np.diff(ttc), -1 / 30.0)                     # one frame per 1/30 s
    small = big[:480, :640]
    _, ttc_s, zoom_s = photo_approach(small)
    assert zoom_s == pytest.approx(min(640 * 2000 / 3072, 640) / 160)   # stops at 160 px
    _, _, past = photo_approach(small, native=False)
    assert past == pytest.approx(12.5)
    assert np.allclose(np.diff(ttc_s), -1 / 30.0) and ttc_s[-1] > ttc[-1]


def test_evaluate_cues_cli_writes_every_output_and_calibrates(tmp_path, capsys):
    import json
    from delfly_avoid.sim import textures
    from delfly_avoid.vision.textons import TextonDictionary
    from delfly_avoid.tools import evaluate_cues
    import yaml
    photos = tmp_path / 'photos'
    photos.mkdir()
    cv2.imwrite(str(photos / 'scene_1.png'), textures.collage(1200, 900, seed=3))
    cv2.imwrite(str(photos / 'scene_2.png'), textures.collage(1200, 900, seed=4))
    out = tmp_path / 'out'
    assert evaluate_cues.main(['--out', str(out), '--photos', str(photos), '--past-native',
                               '--calibrate', '--max-fpr', '0.2', '--quiet']) == 0
    text = capsys.readouterr().out
    for name in ('frames.csv', 'slopes.csv', 'slopes.png', 'auc.csv', 'roc.png',
                 'calibrated_params.yaml', 'textons_calibrated.json'):
        assert (out / name).stat().st_size > 0, name
    frames = E.read_frames_csv(str(out / 'frames.csv'))
    assert len(frames['t']) == 180 and set(frames['sequence']) == {'scene_1.png#0',
                                                                   'scene_2.png#0'}
    assert 'negative slopes' in text and '(tau&sigma)|TMG' in text
    params = yaml.safe_load((out / 'calibrated_params.yaml').read_text())
    got = params['/**/rudder_controller']['ros__parameters']
    record = TextonDictionary.load(str(out / 'textons_calibrated.json')).calibration
    assert got == {'paper': record['thresholds'], 'adaptive': record['thresholds']}
    assert record['tau_star'] == pytest.approx(4 / 3)
    assert record['operating_point']['fpr'] <= 0.2
    assert set(record['auc']) == set(E.RULES)
    # what the file says is what the core picks from the same frames (frames.csv keeps
    # 6 significant digits)
    cal = E.calibrate(frames, 4 / 3, 0.2)
    assert cal.thresholds() == pytest.approx(got['paper'], rel=1e-5)
    json.dumps(record)


def test_evaluate_cues_sim_writes_tmg_by_distance(tmp_path, capsys):
    import csv
    from delfly_avoid.tools import evaluate_cues
    out = tmp_path / 'out'
    assert evaluate_cues.main(['--out', str(out), '--sim', 'plain', '--seeds', '7',
                               '--approaches', '1', '--start-distance', '3.2',
                               '--quiet']) == 0
    text = capsys.readouterr().out
    assert 'by distance to the wall ahead' in text
    assert 'paper.entropy_threshold/adaptive.entropy_threshold' in text
    rows = list(csv.DictReader(open(out / 'distance.csv', encoding='utf-8')))
    assert [(r['lo'], r['hi']) for r in rows] == [('0', '1.5'), ('1.5', '3'), ('3', '5')]
    frames = E.read_frames_csv(str(out / 'frames.csv'))
    assert frames['distance'][0] == pytest.approx(3.2)
    assert sum(int(r['frames']) for r in rows) == len(frames['t'])


def test_bag_sequences_label_each_image_with_the_newest_ttc_and_split_at_jumps(tmp_path):
    from harness import image_msg, write_bag
    from std_msgs.msg import Float32
    img = np.zeros((120, 160), np.uint8)
    msgs, t = [], 10.0
    for ttc in list(np.arange(3.0, 0.0, -0.5)) + list(np.arange(4.0, 2.9, -0.5)):
        msgs.append(('/sim/time_to_impact', int(t * 1e9), Float32(data=float(ttc))))
        msgs.append(('/camera/image_raw', int((t + 0.01) * 1e9), image_msg(img, t + 0.01)))
        t += 0.5
    bag = write_bag(str(tmp_path / 'flight'), msgs)
    seqs = E.bag_sequences(bag)
    assert [len(s.frames) for s in seqs] == [6, 3]            # a jump up of 3.5 s splits
    assert np.allclose(seqs[0].ttc, [3.0, 2.5, 2.0, 1.5, 1.0, 0.5])
    assert np.allclose(seqs[1].ttc, [4.0, 3.5, 3.0])
    assert seqs[0].t[0] == pytest.approx(10.01) and seqs[0].frames[0].shape == (120, 160)
    with pytest.raises(ValueError):
        E.bag_sequences(bag, topic='other/image')


def test_room_approaches_fly_straight_at_a_wall_with_true_ttc():
    from delfly_avoid.sim.sequences import room_approaches
    a, b = room_approaches('plain', seed=5, count=2, degradation=0.0)
    again = room_approaches('plain', seed=5, count=1, degradation=0.0)[0]
    assert np.array_equal(a.frames[10], again.frames[10])              # seeded
    for s in (a, b):
        assert s.ttc[0] == pytest.approx(5.5 / 0.6)                     # 5.5 m at 0.6 m/s
        assert np.allclose(s.distance, 0.6 * s.ttc)                     # m to the wall ahead
        assert np.allclose(np.diff(s.ttc), -1 / 30.0, atol=1e-9)        # straight, no yaw
        assert 0 < s.ttc[-1] < s.ttc[0] and len(s.frames) > 100
        assert s.frames[0].shape == (120, 160)


@pytest.mark.parametrize('texture, far_most', [('noise', 0.1), ('plain', 1.0)])
def test_frames_say_where_the_shipped_detection_fires(texture, far_most):
    """
    A straight approach at 1 m/s: the shipped rule fires near the wall.

    Far out it stays quiet before a textured wall; before plain paint its absolute TMG
    threshold fires on some far frames too (a third, here: the issue of cues relative to
    the room), so only the near frames are held there.
    """
    from delfly_avoid.evaluation.sequences import compute_cues, Sequence
    from delfly_avoid.sim.sequences import wall_approach
    from delfly_avoid.vision.textons import default_dictionary_path, TextonDictionary
    a = wall_approach(tau_start=7.0, tau_end=0.3, degradation=0.5, seed=2, texture=texture,
                      scale=2.0)
    seq = Sequence('sim', texture, a['frames'], a['t'], a['tau'])
    tab = compute_cues(seq, TextonDictionary.load(default_dictionary_path()))
    fires, ttc = np.asarray(tab['shipped_fires']), np.asarray(tab['ttc_true'])
    assert set(np.unique(fires)) <= {0.0, 1.0}
    assert fires[ttc < 1.0].mean() >= 0.8                  # within 1 m of the wall
    assert fires[ttc > 5.0].mean() <= far_most             # more than 5 m out


def test_a_sqlite3_bag_of_compressed_images_gives_the_raw_bags_sequences(tmp_path):
    """A real system's bag: image_transport's compressed stream, rosbag2's sqlite3 storage."""
    from harness import image_msg, write_bag
    from delfly_avoid.nodes.messages import time_msg
    from delfly_avoid.sim import textures
    from delfly_avoid.vision.images import to_compressed
    from sensor_msgs.msg import CompressedImage
    from std_msgs.msg import Float32
    img = textures.make('bricks', 240, seed=3)[:120, :160]
    raw, packed, t = [], [], 10.0
    for ttc in np.arange(3.0, 0.0, -0.5):
        label = ('/sim/time_to_impact', int(t * 1e9), Float32(data=float(ttc)))
        fmt, data = to_compressed(img, 'png')
        c = CompressedImage(format=fmt, data=data)
        c.header.stamp = time_msg(t + 0.01)
        raw += [label, ('/camera/image_raw', int((t + 0.01) * 1e9), image_msg(img, t + 0.01))]
        packed += [label, ('/camera/image_raw/compressed', int((t + 0.01) * 1e9), c)]
        t += 0.5
    want = E.bag_sequences(write_bag(str(tmp_path / 'raw'), raw))
    got = E.bag_sequences(write_bag(str(tmp_path / 'packed'), packed, storage='sqlite3'),
                          topic='camera/image_raw/compressed')
    assert (tmp_path / 'packed' / 'packed.db3').exists()
    assert len(got) == len(want) == 1 and np.allclose(got[0].ttc, want[0].ttc)
    assert np.allclose(got[0].t, want[0].t)
    assert all(np.array_equal(a, b) for a, b in zip(got[0].frames, want[0].frames))  # PNG
