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

"""learn_textons from a folder of images, a video file and an image topic in a bag."""

import json

import cv2
from delfly_avoid.sim import textures
from delfly_avoid.tools import learn_textons
from delfly_avoid.vision.textons import TextonDictionary
from harness import image_msg, write_bag
import pytest


@pytest.fixture(scope='module')
def images():
    return [textures.make(k, 256, seed=40 + i) for i, k in
            enumerate(('bricks', 'wood', 'poster', 'plain', 'noise', 'bookshelf'))]


def check(path, n_sources, n=12):
    d = TextonDictionary.load(str(path))
    assert (d.n, d.w, d.h) == (n, 5, 5)
    info = d.made_by
    assert info['units_used'] == n
    assert info['quantisation_error_final'] < info['quantisation_error_initial']
    assert len(info['sources']) == n_sources and 'learn_textons' in info['command']
    doc = json.loads(path.read_text())
    assert doc['format'] == 'delfly_avoid/texton-dictionary'


def test_from_a_folder(tmp_path, images):
    folder = tmp_path / 'imgs'
    folder.mkdir()
    for i, img in enumerate(images):
        cv2.imwrite(str(folder / f'{i}.png'), img)
    (folder / 'notes.txt').write_text('not an image')
    out = tmp_path / 'd.json'
    assert learn_textons.main(['--images', str(folder), '-o', str(out), '-n', '12',
                               '--iterations', '2000']) == 0
    check(out, len(images))


def test_from_a_video(tmp_path, images):
    path = str(tmp_path / 'v.avi')
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*'MJPG'), 30, (256, 256), False)
    if not w.isOpened():
        pytest.skip('this OpenCV build cannot write MJPG video')
    for img in images:
        for _ in range(5):
            w.write(img)
    w.release()
    out = tmp_path / 'd.json'
    assert learn_textons.main(['--video', path, '-o', str(out), '-n', '12',
                               '--iterations', '2000']) == 0
    check(out, len(images))                    # every 5th frame of 30


def test_from_a_bag_topic(tmp_path, images):
    msgs = [('/camera/image_raw', int((1 + k) * 1e9), image_msg(img, 1 + k, 'rgb8'))
            for k, img in enumerate(images * 5)]
    msgs += [('/other/image', int(50e9), image_msg(images[0], 50.0))]
    bag = write_bag(str(tmp_path / 'bag'), msgs)
    out = tmp_path / 'd.json'
    assert learn_textons.main(['--bag', bag, '--topic', '/camera/image_raw', '-o', str(out),
                               '-n', '12', '--iterations', '2000']) == 0
    check(out, 6)                              # 30 frames, every 5th
