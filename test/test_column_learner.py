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

"""The flow teaches the appearance: RLS from a column's textons to its nearness, known answers."""

import math

from delfly_avoid.vision.column_learner import ColumnLearner
import numpy as np
import pytest


def histograms(rng, kinds, samples=200, textons=30):
    """Texton counts of columns whose texture is ``kinds`` (0: textons 0-9, 1: 10-29)."""
    out = np.zeros((len(kinds), textons))
    for k, kind in enumerate(kinds):
        lo, hi = (0, 10) if kind == 0 else (10, 30)
        out[k] = np.bincount(rng.integers(lo, hi, samples), minlength=textons)
    return out


def test_it_learns_each_textures_nearness_from_the_flow_alone():
    """Texture 0 is 0.25 s/s near (4 s away), texture 1 is 1.0: the flow's taus teach it."""
    rng, learner = np.random.default_rng(1), ColumnLearner(30)
    assert learner.predict(histograms(rng, [0, 1]))[1] == 0.0      # nothing learned yet
    for _ in range(200):
        kinds = rng.integers(0, 2, 5)
        taus = np.where(kinds == 0, 4.0, 1.0) * rng.uniform(0.95, 1.05, 5)
        learner.learn(histograms(rng, kinds), taus, np.full(5, 20), 0.0)
    near, confidence = learner.predict(histograms(rng, [0, 1, 1, 0, 0]))
    assert near == pytest.approx([0.25, 1.0, 1.0, 0.25, 0.25], abs=0.05)
    assert learner.samples == 1000 and confidence > 0.9


def test_the_flow_teaches_only_in_straight_flight_with_enough_vectors():
    learner = ColumnLearner(30, max_yaw_rate=0.2, min_vectors=5, max_nearness=4.0)
    taus = np.array([2.0, -3.0, 0.1, np.nan, 1.0])
    vectors = np.array([20, 20, 20, 20, 4])
    assert np.allclose(learner.targets(taus, vectors, 0.0)[:3], [0.5, 0.0, 4.0])
    assert np.isnan(learner.targets(taus, vectors, 0.0)[3:]).all()   # no tau; 4 vectors
    assert np.isnan(learner.targets(taus, vectors, 0.3)).all()       # turning
    assert np.isnan(learner.targets(taus, vectors, math.nan)).all()  # no yaw estimate
    counts = histograms(np.random.default_rng(2), [0, 1, 0, 1, 0])
    assert learner.learn(counts, taus, vectors, 0.3) == 0 and learner.samples == 0
    assert learner.learn(counts, taus, vectors, 0.0) == 3
    counts[1] = 0                                   # a column without samples
    assert learner.learn(counts, taus, vectors, 0.0) == 2
    assert np.isnan(learner.predict(counts)[0][1])


def test_a_new_room_is_learned_again_after_reset_and_forgetting_follows_a_change():
    rng, learner = np.random.default_rng(3), ColumnLearner(30, forgetting=0.99)
    for near in (0.5, 2.0):                          # the same texture, nearer later
        for _ in range(150):
            learner.learn(histograms(rng, [0] * 5), np.full(5, 1 / near), np.full(5, 20),
                          0.0)
        assert learner.predict(histograms(rng, [0]))[0][0] == pytest.approx(near, abs=0.1)
    learner.reset()
    assert learner.samples == 0 and learner.predict(histograms(rng, [0]))[1] == 0.0


def test_the_probes_score_is_right_on_rows_of_known_answers():
    from delfly_avoid.tools.bench.column_learner import score
    truth = np.array([1.0, 3.0, 0.5, 8.0, -2.0])          # s: near are 1.0 and 0.5
    near = np.array([1.0, 1 / 3, 2.0, 0.125, 0.0])
    rows = [(t, near, 0.9, near[::-1], truth, near[::-1] * 4, near, t >= 5)
            for t in np.arange(0, 10, 0.5)]
    got = score(rows, 0, 10)
    assert got['learned_err'] == 0.0 and got['auc_learned'] == 1.0
    assert got['auc_entropy'] == 1.0 - got['auc_flow']    # -entropy ranks as flow reversed
    assert got['untaught'] == 0.0 and got['confidence'] == 0.9
    assert score(rows, 20, 30) is None
