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

"""The appearance per column: the TMG's own samples binned by the optic flow's columns."""

import math

from delfly_avoid import cues as C
from delfly_avoid.sim import textures
from delfly_avoid.vision import textons as T
from delfly_avoid.vision.lens import column_bearings, column_of
from delfly_avoid.vision.texton_columns import column_entropies, column_histograms
import numpy as np
import pytest


@pytest.fixture(scope='module')
def dictionary():
    return T.TextonDictionary.load(T.default_dictionary_path())


def test_each_sample_counts_in_the_column_of_its_centre():
    width, w = 160, 5
    xs = np.array([0, 10, 60, 77, 78, 100, 155])
    labels = np.array([3, 3, 1, 2, 2, 0, 4])
    got = column_histograms(xs, labels, 6, 5, width, w)
    want = np.zeros((5, 6), int)
    for x, label in zip(xs, labels):
        want[column_of(x + 2, width, 5), label] += 1
    assert np.array_equal(got, want) and got.sum() == len(xs)
    assert got[0, 3] == 2 and got[4, 4] == 1        # the left edge left, the right right


def test_column_entropies_are_the_entropy_of_each_row():
    counts = np.array([[5, 5, 5, 5], [7, 0, 0, 0], [0, 0, 0, 0], [3, 1, 0, 4]])
    got = column_entropies(counts)
    assert got[0] == pytest.approx(2.0, abs=1e-12) and got[1] == 0.0 and math.isnan(got[2])
    assert got[3] == pytest.approx(T.entropy_bits(counts[3]), abs=1e-12)


def test_the_columns_leave_the_tmg_as_it_was_with_samples_of_their_own_or_its_own(
        dictionary):
    frame = textures.make('poster', 400, seed=7)[:120, :160].astype(np.uint8)
    without = T.TextonEntropy(dictionary, samples=100, seed=3, columns=0).output(frame, 100)
    assert without.column_counts is None
    for column_samples in (1000, 0):
        out = T.TextonEntropy(dictionary, samples=100, seed=3,
                              column_samples=column_samples).output(frame, 100)
        assert out.entropy == without.entropy and out.halves == without.halves
        assert out.column_counts.shape == (5, dictionary.n)
        assert out.column_counts.sum() == (column_samples or 100)
    # the TMG's own samples at every position: the columns add up to the whole frame
    full = T.TextonEntropy(dictionary, samples=0, column_samples=0)
    out = full.output(frame)
    assert np.array_equal(out.column_counts.sum(0), full.histogram(frame, samples=0))
    assert out.column_counts.sum() == full.positions


def test_a_plain_left_side_has_a_low_tmg_in_its_columns_and_a_textured_right_a_high(
        dictionary):
    frame = textures.make('noise', 400, seed=5)[:120, :160].astype(np.uint8)
    frame[:, :64] = 128                          # the two left columns (of five) plain
    out = T.TextonEntropy(dictionary, samples=0, column_samples=0).output(frame)
    h = column_entropies(out.column_counts)
    assert h[0] == 0.0 and 0.0 < h[1] < min(h[2:]) and min(h[2:]) > 2.5   # one texton


def test_the_appearance_columns_row_runs_right_to_left_at_the_flows_bearings(dictionary):
    frame = textures.make('poster', 400, seed=7)[:120, :160].astype(np.uint8)
    out = T.TextonEntropy(dictionary, samples=0, fov_horizontal_deg=61.3).output(frame)
    ranges, samples, lo, hi, step = C.TABLE['appearance_columns'].compute(out)
    left_to_right = column_entropies(out.column_counts)
    assert np.array_equal(ranges, left_to_right[::-1])
    assert np.array_equal(samples, out.column_counts.sum(1)[::-1])
    b = column_bearings(5, 61.3)
    assert (lo, hi, step) == (float(b[0]), float(b[-1]), float(b[1] - b[0]))
    assert C.TABLE['appearance_columns'].sync == 'with:appearance'
    assert C.TABLE['appearance_columns'].compute(
        T.TextonEntropy(dictionary, columns=0).output(frame)) is None
