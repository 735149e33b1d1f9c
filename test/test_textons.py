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

"""The texton core: exact entropies, full sampling, SOM learning, the dictionary file."""

import json
import math

from delfly_avoid.sim import textures
from delfly_avoid.sim.approach import zoom_approach
from delfly_avoid.vision import som
from delfly_avoid.vision import textons as T
import numpy as np
import pytest


@pytest.fixture(scope='module')
def dictionary():
    return T.TextonDictionary.load(T.default_dictionary_path())


def brute_force_labels(img, d, ys, xs):
    out = []
    for y, x in zip(ys, xs):
        patch = img[y:y + d.h, x:x + d.w].reshape(-1).astype(np.float64)
        out.append(int(np.argmin(((d.textons - patch) ** 2).sum(1))))
    return np.array(out)


def test_packaged_dictionary_is_the_papers_shape(dictionary):
    assert (dictionary.n, dictionary.w, dictionary.h) == (30, 5, 5)
    assert dictionary.made_by['units_used'] == 30
    assert 'learn_textons' in dictionary.made_by['command']


def test_packaged_dictionary_is_learned_from_photographs_the_evaluation_never_sees(
        dictionary):
    """No room texture, generator or held-out photo is in the default training set."""
    from delfly_avoid.sim.world import builtin_rooms, load_room
    sources = dictionary.made_by['sources']
    assert sources == textures.TRAINING_PHOTOS
    assert all(s.partition(':')[0] in textures.PHOTO_PACKAGES for s in sources)
    assert not set(sources) & (set(textures.WALL_PHOTOS) | set(textures.HELDOUT_PHOTOS))
    used = set()
    for name in builtin_rooms():
        doc = load_room(name).doc
        for spec in [doc['floor'], doc['ceiling'], *doc['walls'], *doc.get('boxes', [])]:
            used.add(spec['texture'])
    photos = {u for u in used if u.partition(':')[0] in textures.PHOTO_PACKAGES}
    assert photos and photos <= set(textures.WALL_PHOTOS), used
    assert not used & set(sources)


@pytest.mark.parametrize('level', [0, 77, 255])
@pytest.mark.parametrize('samples', [0, 100])
def test_uniform_image_has_zero_entropy(dictionary, level, samples):
    te = T.TextonEntropy(dictionary, samples=samples)
    assert te.entropy(np.full((120, 160), level, np.uint8)) == 0.0


@pytest.mark.parametrize('k', [1, 2, 3, 5, 8, 16, 30])
def test_tiled_textons_give_log2_k(dictionary, k):
    """An image tiled from k textons in equal proportion, sampled at tile corners."""
    rows, cols = 24, 30                       # 120 x 150 pixels of 5 x 5 tiles
    ids = np.arange(rows * cols) % k
    np.random.default_rng(k).shuffle(ids)
    tiles = dictionary.textons[ids].reshape(rows, cols, 5, 5)
    img = tiles.transpose(0, 2, 1, 3).reshape(rows * 5, cols * 5)
    te = T.TextonEntropy(dictionary, width=cols * 5, height=rows * 5)
    usable = (rows * cols) // k * k           # equal proportions exactly
    ty, tx = np.divmod(np.arange(usable), cols)
    labels = te.labels_at(img.astype(np.float32), ty * 5, tx * 5)
    assert np.array_equal(labels, ids[:usable])
    h = T.entropy_bits(np.bincount(labels, minlength=30))
    assert h == pytest.approx(math.log2(k), abs=1e-12)


def test_full_sampling_counts_every_position_and_matches_brute_force(dictionary):
    img = textures.make('poster', 400, seed=900)
    te = T.TextonEntropy(dictionary, samples=0)
    g = te.histogram(img)
    # (W-w+1)(H-h+1) = 156 x 116; the paper's 155 x 115 = 17825 leaves out one row/column
    assert g.sum() == te.positions == (160 - 5 + 1) * (120 - 5 + 1) == 18096
    prepared = te.prepare(img)
    labels = te.labels_all(prepared)
    rng = np.random.default_rng(1)
    ys, xs = rng.integers(0, 116, 300), rng.integers(0, 156, 300)
    assert np.array_equal(labels[ys, xs], brute_force_labels(prepared, dictionary, ys, xs))
    assert np.array_equal(labels[ys, xs], te.labels_at(prepared, ys, xs))
    assert np.array_equal(np.bincount(labels.ravel(), minlength=30), g)


def test_random_samples_count_s_and_are_seeded(dictionary):
    img = textures.make('bricks', 300, seed=901)
    a = T.TextonEntropy(dictionary, samples=100, seed=5)
    b = T.TextonEntropy(dictionary, samples=100, seed=5)
    ga, gb = a.histogram(img), b.histogram(img)
    assert ga.sum() == 100 and np.array_equal(ga, gb)
    assert T.TextonEntropy(dictionary, samples=1).entropy(img) == 0.0


def test_one_resize_gives_the_frame_and_its_halves_the_numbers_of_two_calls(dictionary):
    img = textures.make('poster', 300, seed=902)           # 300 x 300: resized to 160 x 120
    a = T.TextonEntropy(dictionary, samples=100, seed=5)
    b = T.TextonEntropy(dictionary, samples=100, seed=5)
    for _ in range(3):
        h, halves = a.appearance(img, 50)
        assert h == b.entropy(img) and halves == b.half_entropies(img, 50)
    assert a.appearance(img, 0)[1] is None and 0 < h <= math.log2(30)


def test_entropy_formula():
    assert T.entropy_bits([5, 5]) == 1.0
    assert T.entropy_bits([1, 1, 2]) == pytest.approx(1.5)
    assert T.entropy_bits([0, 0, 9]) == 0.0
    assert math.isnan(T.entropy_bits([0, 0]))


def test_som_learning_lowers_error_and_uses_every_unit():
    kinds = (('bricks', 31), ('wood', 32), ('poster', 33), ('plain', 34))
    imgs = [textures.make(k, 256, seed=s) for k, s in kinds]
    patches = som.extract_patches(imgs, seed=2, crops_per_image=4, patches_per_crop=200)
    units, info = som.learn_som(patches, n=30, iterations=4000, seed=2)
    assert units.shape == (30, 25)
    assert info['quantisation_error_final'] < 0.8 * info['quantisation_error_initial']
    qe, bmu = som.quantisation_error(patches, units)
    assert len(np.unique(bmu)) == 30
    assert qe == pytest.approx(info['quantisation_error_final'], rel=1e-6)
    # a real SOM: neighbouring lattice units are more alike than distant ones
    grid = np.array(info['lattice'])
    u = units.reshape(grid[0], grid[1], 25)
    near = np.linalg.norm(u[:, 1:] - u[:, :-1], axis=-1).mean()
    far = np.linalg.norm(u[:, :, None] - u[:, None, :], axis=-1).mean()
    assert near < far


def test_dictionary_file_round_trip_and_refusals(tmp_path, dictionary):
    p = tmp_path / 'd.json'
    dictionary.save(str(p))
    again = T.TextonDictionary.load(str(p))
    assert np.array_equal(again.textons, dictionary.textons)
    doc = json.loads(p.read_text())
    assert doc['n'] == 30 and doc['w'] == doc['h'] == 5 and 'made_by' in doc
    for bad in ['not json', json.dumps({'format': 'other'}),
                json.dumps({**doc, 'n': 29}), json.dumps({**doc, 'textons': [[300] * 25] * 30})]:
        p.write_text(bad)
        with pytest.raises(T.DictionaryError):
            T.TextonDictionary.load(str(p))
    with pytest.raises(T.DictionaryError):
        T.TextonDictionary.load(str(tmp_path / 'missing.json'))


def approach_slopes(dictionary, image, samples):
    frames = zoom_approach(image, frames=90)
    te = T.TextonEntropy(dictionary, samples=samples, seed=0)
    h = np.array([te.entropy(f) for f in frames])
    t = np.arange(len(frames)) / 30.0
    return np.polyfit(t, h, 1)[0], h


@pytest.mark.parametrize('scene', ['collage', 'photo'])
@pytest.mark.parametrize('samples', [0, 100])
def test_simulated_approach_entropy_decreases(dictionary, scene, samples):
    """Paper sec. 2.2: zooming into a scene (not in the training set) over 90 frames."""
    image = (textures.collage(seed=100) if scene == 'collage'
             else textures.photograph(textures.TEST_PHOTOS[0]))
    slope, h = approach_slopes(dictionary, image, samples)
    print(f'approach {scene} s={samples}: slope {slope:.3f} bit/s, '
          f'H {h[0]:.2f} -> {h[-1]:.2f}')
    assert slope < 0
    assert h[-10:].mean() < h[:10].mean()


@pytest.mark.faults
def test_hostile_dictionary_files_are_refused_with_a_reason(tmp_path, dictionary):
    """Issue 12, row 1 and 7: every bad file is a DictionaryError, fast, never a crash."""
    import json
    import time
    good = dictionary.to_json()

    def variant(**changes):
        return json.dumps({**good, **changes})
    cases = {
        'made_by_number': variant(made_by=5), 'lattice_number': variant(lattice=5),
        'nested': '[' * 200000, 'huge_n': variant().replace('"n": 30', '"n": 1e400'),
        'negative_side': variant(w=-5, h=-5), 'odd_side': variant(w=-1, h=-25),
        'bool_n': variant(n=True), 'nan': variant().replace('"w": 5', '"w": NaN'),
        'text_texton': variant(textons=[['a'] * 25] * 30), 'not_json': 'textons!',
        'wrong_rows': variant(textons=good['textons'][:5]), 'list': '[1, 2, 3]',
    }
    for name, text in cases.items():
        path = tmp_path / f'{name}.json'
        path.write_text(text)
        with pytest.raises(T.DictionaryError) as e:
            T.TextonDictionary.load(str(path))
        assert len(str(e.value)) < 400, name                   # inputs quoted, not echoed
    big = tmp_path / 'big.json'                                  # 1 GB, sparse
    with open(big, 'wb') as f:
        f.truncate(1 << 30)
    t0 = time.perf_counter()
    with pytest.raises(T.DictionaryError, match='bytes'):
        T.TextonDictionary.load(str(big))
    assert time.perf_counter() - t0 < 1.0                        # refused unread
    # a good file with a calibration record still loads, and keeps it
    path = tmp_path / 'ok.json'
    path.write_text(variant(calibration={'thresholds': {'entropy_threshold': 1.0}}))
    assert T.TextonDictionary.load(str(path)).calibration['thresholds'] == {
        'entropy_threshold': 1.0}
