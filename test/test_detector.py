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
The fused detector: its features, its model, its file, the policy that flies it, its fit.

Known answers: the averages and the trend of a stepped cue stream, the logistic
probability of chosen weights, the file's round trip and refusals, a detector that fires
on a falling TMG turning the adaptive policy where its own rule is off, and the fit
recovering the one feature that separates synthetic near and far images.
"""

import json
import math
import subprocess

from delfly_avoid.control import ControlConfig, RudderController
from delfly_avoid.control.decisions import Image
from delfly_avoid.control.detector import (CueHistory, DetectorError, FEATURES, FusedDetector,
                                           load_cached, nearness, resolve)
from delfly_avoid.tools import train_detector
from harness import exe_path, ros_env
import numpy as np
import pytest

N = len(FEATURES)
COL = {name: k for k, name in enumerate(FEATURES)}


def one_hot(name, value):
    w = [0.0] * N
    w[COL[name]] = value
    return tuple(w)


def detector(weights=None, bias=0.0, threshold=0.5, mean=None, scale=None):
    return FusedDetector(weights or one_hot('entropy', 1.0), bias, mean or (0.0,) * N,
                         scale or (1.0,) * N, threshold, 2.0, {'by': 'test'})


def test_nearness_is_one_over_tau_clipped_and_zero_for_a_receding_view():
    assert nearness(0.5) == 2.0 and nearness(0.01) == 10.0
    assert nearness(-3.0) == 0.0 and math.isnan(nearness(math.nan))


def test_the_averages_and_trend_of_a_stepped_stream_are_the_exponential_ones():
    h = CueHistory()
    f0 = h.add(Image(0.0, tau=0.5, tau_sigma=1.0, yaw_rate=-0.2, entropy=4.0,
                     tau_left=1.0, tau_right=0.25, entropy_left=3.0, entropy_right=3.5))
    assert f0[COL['entropy_avg']] == 4.0 and f0[COL['entropy_trend']] == 0.0
    assert f0[COL['entropy_half_min']] == 3.0 and f0[COL['entropy_half_diff']] == 0.5
    assert f0[COL['nearness_half_max']] == 4.0 and f0[COL['nearness']] == 2.0
    assert f0[COL['log_tau_sigma']] == pytest.approx(math.log(2.0))
    assert f0[COL['yaw_rate_abs']] == pytest.approx(0.2) and f0[COL['flow_missing']] == 0.0
    f1 = h.add(Image(0.5, entropy=2.0))                   # no optic flow for this one
    fast = 4.0 - (1 - math.exp(-0.5 / 0.5)) * 2.0        # 2.7358 bit
    slow = 4.0 - (1 - math.exp(-0.5 / 2.0)) * 2.0        # 3.5576 bit
    assert f1[COL['entropy_avg']] == pytest.approx(fast)
    assert f1[COL['entropy_trend']] == pytest.approx(fast - slow)
    assert f1[COL['flow_missing']] == 1.0 and math.isnan(f1[COL['nearness']])
    assert f1[COL['nearness_avg']] == 2.0                # a missing cue leaves its average
    again = h.add(Image(0.4, entropy=0.0))                # older: the averages stay
    assert again[COL['entropy_avg']] == pytest.approx(fast) and again[COL['entropy']] == 0.0
    h.reset()
    assert h.add(Image(9.0, entropy=1.0))[COL['entropy_avg']] == 1.0


def test_the_probability_is_the_logistic_of_the_standardised_features():
    det = detector(one_hot('entropy', -2.0), bias=1.0, mean=one_hot('entropy', 3.0),
                   scale=(2.0,) * N)
    x = np.full(N, np.nan)
    assert det.probability(x) == pytest.approx(1 / (1 + math.exp(-1.0)))   # all missing
    x[COL['entropy']] = 1.0                               # z = -1: -2 * -1 + 1 = 3
    assert det.probability(x) == pytest.approx(1 / (1 + math.exp(-3.0)))
    rows = np.vstack([x, x])
    assert det.probability(rows) == pytest.approx([0.952574] * 2, abs=1e-6)
    assert det.fires(x) and not det.fires(x, threshold=0.96)


def test_the_file_round_trips_and_resolves_default_to_the_packaged_one(tmp_path):
    det = detector(tuple(np.linspace(-1, 1, N)), bias=0.25, threshold=0.7)
    path = tmp_path / 'det.json'
    det.save(str(path))
    back = FusedDetector.load(str(path))
    assert back == det and back.made_by == {'by': 'test'}
    x = np.linspace(0, 3, N)
    assert back.probability(x) == det.probability(x)
    assert load_cached(str(path)) == det
    packaged = FusedDetector.load(resolve('default'))     # the shipped file is a valid one
    assert 0 < packaged.threshold < 1 and packaged.made_by['tool'] == 'train_detector'


@pytest.mark.parametrize('change, reason', [
    ({'format': 'something_else'}, 'is not a delfly_avoid.fused_detector file'),
    ({'version': 2}, 'unsupported version 2'),
    ({'features': list(FEATURES[:-1])}, "are not this release's"),
    ({'fast_s': 0.1}, 'fitted on averages'),
    ({'weights': [1.0] * (N - 1)}, 'weights must be'),
    ({'weights': 'heavy'}, 'weights must be a list of numbers'),
    ({'scale': [0.0] * N}, 'scale must be positive'),
    ({'threshold': 1.0}, 'threshold must lie in (0, 1)'),
    ({'threshold': True}, 'threshold must be a number'),
    ({'made_by': [1]}, 'made_by must be an object'),
])
def test_a_bad_file_is_refused_with_the_reason(tmp_path, change, reason):
    doc = {**detector().to_json(), **change}
    path = tmp_path / 'bad.json'
    path.write_text(json.dumps(doc))
    with pytest.raises(DetectorError, match=reason.replace('(', r'\(').replace(')', r'\)')):
        FusedDetector.load(str(path))


def test_unreadable_files_are_refused_with_the_reason(tmp_path):
    nan = tmp_path / 'nan.json'
    nan.write_text(json.dumps(detector().to_json()).replace('0.0', 'NaN', 1))
    big = tmp_path / 'big.json'
    big.write_text(' ' * (1 << 17))
    for path, reason in ((nan, 'NaN is not a number'), (big, 'more than the'),
                         (tmp_path / 'none.json', 'cannot read detector')):
        with pytest.raises(DetectorError, match=reason):
            FusedDetector.load(str(path))


def test_the_controller_refuses_a_bad_detector_file_and_names_it(tmp_path):
    path = tmp_path / 'bad.json'
    path.write_text('{"format": "delfly_avoid.fused_detector", "version": 7}')
    cfg = ControlConfig.of('adaptive', **{'learned.file': str(path)})
    assert cfg.check().startswith('adaptive.learned.file: ') and 'version 7' in cfg.check()
    assert ControlConfig.of('adaptive', **{'learned.file': ''}).check() is None


# the adaptive policy with its own rule off: only the fused detector can start a turn
RULE_OFF = {'side_rule': 'right', 'tau_max': 0.0, 'entropy_threshold': 0.0,
            'half.tau_max': 0.0, 'half_appearance.entropy_threshold': 0.0,
            'flow_lost.after_s': 0.0,
            'turn_min_s': 0.5, 'turn_max_s': 0.5, 'yaw_rate_gate_deg_s': 12.0}


def fly_entropy_ramp(cfg):
    """TMG falls from 4 to 1 bit over 3 s at 30 images a second; return the turn events."""
    ctl = RudderController(cfg)
    events = []
    for t in np.arange(90) / 30:
        h = 4.0 - float(t)
        ctl.update('flow_halves', t, (5.0, 5.0))
        ctl.update('flow', t, (5.0, 1.0, 0.0))
        ctl.update('appearance_halves', t, (h, h))
        ctl.update('appearance', t, (h,))
        d = ctl.step(t)
        if d.event is not None:
            events.append(d.event)
    return events


def test_a_detector_that_fires_on_a_falling_tmg_turns_where_the_rule_is_off(tmp_path):
    # p = 0.5 at an entropy average of 2.5 bit: falling through it fires
    det = detector(one_hot('entropy_avg', -4.0), bias=0.0, mean=one_hot('entropy_avg', 2.5))
    path = tmp_path / 'det.json'
    det.save(str(path))
    assert fly_entropy_ramp(ControlConfig.of('adaptive', **RULE_OFF)) == []
    events = fly_entropy_ramp(ControlConfig.of('adaptive', **RULE_OFF,
                                               **{'learned.file': str(path)}))
    assert events and all(e.cues == ['learned'] for e in events)
    # the average lags the ramp: it reaches 2.5 bit 0.5 s after TMG itself (1.5 s)
    assert events[0].stamp == pytest.approx(2.0, abs=1 / 30 + 1e-9)
    later = fly_entropy_ramp(ControlConfig.of('adaptive', **RULE_OFF,
                                              **{'learned.file': str(path),
                                                 'learned.threshold': 0.9}))
    assert later[0].stamp > events[0].stamp + 0.2          # a higher threshold fires later


def test_labels_split_near_far_and_leave_out_the_band_between():
    y = train_detector.labels([0.5, 1.99, 2.0, 3.0, 4.0, 4.01, math.inf], 2.0, 4.0)
    assert y.tolist() == [1, 1, -1, -1, -1, 0, 0]


def test_the_features_of_rows_are_the_histories_image_by_image():
    rng = np.random.default_rng(3)
    rows = {k: rng.uniform(0.5, 4.0, 20) for k in train_detector.IMAGE_KEYS}
    rows['t'] = np.arange(20) / 30
    rows['tau'][5] = np.nan
    h = CueHistory()
    expect = [h.add(Image(rows['t'][k], **{c: rows[c][k] for c in train_detector.IMAGE_KEYS}))
              for k in range(20)]
    np.testing.assert_array_equal(train_detector.features_of_rows(rows), np.array(expect))


def test_the_fit_finds_the_feature_that_separates_and_sets_the_false_alarm_rate():
    rng = np.random.default_rng(7)
    x = rng.normal(0.0, 1.0, (4000, N))
    y = (rng.uniform(size=4000) < 0.3).astype(int)
    x[:, COL['nearness_avg']] += 3.0 * y                  # the near images: nearer
    x[rng.uniform(size=4000) < 0.1, COL['entropy']] = np.nan
    det = train_detector.fit(x, y, false_alarm=0.05)
    w = np.abs(det.weights)
    assert int(np.argmax(w)) == COL['nearness_avg'] and det.weights[COL['nearness_avg']] > 0
    s = train_detector.scores(det, x, y)
    assert s['auc'] > 0.95 and s['false_alarm_rate'] == pytest.approx(0.05, abs=0.002)
    assert s['hit_rate'] > 0.8


def test_the_tool_refuses_the_test_range(capsys):
    assert train_detector.main(['--rooms', 'generated:20000', '--out', 'x.json']) == 1
    assert 'test range' in capsys.readouterr().err


def test_flights_too_short_for_both_labels_are_refused_without_a_file(tmp_path):
    out = tmp_path / 'd.json'
    p = subprocess.run([exe_path('train_detector'), '--rooms', 'plain', '--duration', '0.5',
                        '--cues', 'none', '--jobs', '1', '--out', str(out)],
                       capture_output=True, text=True, env=ros_env(), cwd=str(tmp_path),
                       timeout=170, stdin=subprocess.DEVNULL)
    assert p.returncode == 1 and 'labelled images of one label or none' in p.stderr
    assert not out.exists()


def test_the_tool_fits_on_flights_and_writes_a_file_the_controller_takes(tmp_path):
    # as a user runs it, in a process of its own (this one has run scikit-learn's fit, and
    # a worker forked from it can hang in BLAS or OpenMP)
    out = tmp_path / 'fused.json'
    p = subprocess.run([exe_path('train_detector'), '--rooms', 'plain', '--cues', 'none',
                        '--duration', '12', '--validation', 'office', '--jobs', '1',
                        '--out', str(out)], capture_output=True, text=True, env=ros_env(),
                       cwd=str(tmp_path), timeout=170, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr[-2000:]
    det = FusedDetector.load(str(out))
    made = det.made_by
    assert made['rooms'] == ['plain'] and made['seeds'] == '1,' and made['cues'] == ['none']
    # flown straight into the walls: both labels, and the near ones told from the far
    assert made['training']['near'] > 30 and made['training']['auc'] > 0.8
    assert made['training']['false_alarm_rate'] <= 0.06 and 'validation' in made
    assert ControlConfig.of('adaptive', **{'learned.file': str(out)}).check() is None
    assert 'threshold' in p.stdout
