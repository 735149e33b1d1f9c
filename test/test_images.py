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

"""sensor_msgs/Image <-> numpy for every encoding, and the refusal of bad frames."""

from types import SimpleNamespace

from delfly_avoid.vision import images
import numpy as np
import pytest

ENCODINGS = ['mono8', 'mono16', 'rgb8', 'bgr8', 'rgba8', 'bgra8', 'yuv422', 'yuv422_yuy2']


def msg(gray, encoding, pad=0):
    enc, step, data = images.from_gray(gray, encoding)
    h = gray.shape[0]
    if pad:
        rows = np.frombuffer(data, np.uint8).reshape(h, step)
        rows = np.hstack([rows, np.full((h, pad), 7, np.uint8)])
        step, data = step + pad, rows.tobytes()
    return SimpleNamespace(height=h, width=gray.shape[1], encoding=enc, is_bigendian=0,
                           step=step, data=data)


@pytest.fixture
def gray():
    return np.random.default_rng(3).integers(0, 256, (24, 32)).astype(np.uint8)


@pytest.mark.parametrize('encoding', ENCODINGS)
@pytest.mark.parametrize('pad', [0, 6])
def test_round_trip_every_encoding(gray, encoding, pad):
    out = images.to_gray(msg(gray, encoding, pad))
    assert out.dtype == np.uint8 and out.shape == gray.shape
    # colour conversions of a gray pixel give the same gray level (+-1 rounding)
    assert np.abs(out.astype(int) - gray).max() <= 1


def test_mono16_scaling_and_big_endian():
    v = np.array([[0, 256, 65535, 4660]], np.uint16)
    little = SimpleNamespace(height=1, width=4, encoding='mono16', is_bigendian=0, step=8,
                             data=v.astype('<u2').tobytes())
    big = SimpleNamespace(height=1, width=4, encoding='mono16', is_bigendian=1, step=8,
                          data=v.astype('>u2').tobytes())
    for m in (little, big):
        assert images.to_gray(m).tolist() == [[0, 1, 255, 0x12]]


def test_yuv_orders_take_luma():
    uyvy = SimpleNamespace(height=1, width=2, encoding='yuv422', is_bigendian=0, step=4,
                           data=bytes([10, 100, 20, 200]))
    yuyv = SimpleNamespace(height=1, width=2, encoding='yuv422_yuy2', is_bigendian=0, step=4,
                           data=bytes([100, 10, 200, 20]))
    assert images.to_gray(uyvy).tolist() == [[100, 200]]
    assert images.to_gray(yuyv).tolist() == [[100, 200]]


def test_rgb_and_bgr_differ_by_channel_order():
    px = np.zeros((1, 1, 3), np.uint8)
    px[..., 0] = 255     # first byte
    rgb = SimpleNamespace(height=1, width=1, encoding='rgb8', is_bigendian=0, step=3,
                          data=px.tobytes())
    bgr = SimpleNamespace(**{**rgb.__dict__, 'encoding': 'bgr8'})
    assert images.to_gray(rgb)[0, 0] == 76     # 0.299 * 255 (red)
    assert images.to_gray(bgr)[0, 0] == 29     # 0.114 * 255 (blue)


@pytest.mark.parametrize('bad, words', [
    ({'encoding': 'jpeg'}, 'unsupported encoding'),
    ({'height': 0}, 'empty image'),
    ({'width': 0, 'step': 0}, 'empty image'),
    ({'step': 10}, 'smaller than width'),
    ({'data': bytes(100)}, 'data has 100 bytes'),
])
@pytest.mark.faults
def test_bad_frames_are_refused_with_a_reason(gray, bad, words):
    m = msg(gray, 'mono8')
    for k, v in bad.items():
        setattr(m, k, v)
    with pytest.raises(images.ImageError, match=words):
        images.to_gray(m)


def test_yuv_odd_width_refused():
    m = SimpleNamespace(height=1, width=3, encoding='yuv422', is_bigendian=0, step=6,
                        data=bytes(6))
    with pytest.raises(images.ImageError, match='even width'):
        images.to_gray(m)


def test_resize_any_size():
    big = np.random.default_rng(0).integers(0, 256, (480, 640)).astype(np.uint8)
    assert images.resize_gray(big, 160, 120).shape == (120, 160)
    small = big[:60, :80]
    assert images.resize_gray(small, 160, 120).shape == (120, 160)


@pytest.mark.faults
def test_a_huge_unknown_encoding_is_quoted_briefly():
    from sensor_msgs.msg import Image
    from delfly_avoid.vision.images import fill_image_msg, ImageError, to_gray
    msg = fill_image_msg(Image(), np.zeros((4, 4), np.uint8), 'mono8')
    msg.encoding = 'z' * 5000
    with pytest.raises(ImageError) as e:
        to_gray(msg)
    assert 'unsupported encoding' in str(e.value) and len(str(e.value)) < 400


def test_to_bgr_keeps_colour_and_turns_the_rest_gray(gray):
    bgr = np.random.default_rng(4).integers(0, 256, (4, 6, 3)).astype(np.uint8)
    enc, step, data = images.from_frame(bgr, 'bgr8')
    m = SimpleNamespace(height=4, width=6, encoding=enc, is_bigendian=0, step=step, data=data)
    assert np.array_equal(images.to_bgr(m), bgr)
    enc, step, data = images.from_frame(bgr, 'rgb8')
    m = SimpleNamespace(height=4, width=6, encoding=enc, is_bigendian=0, step=step,
                        data=np.frombuffer(data, np.uint8))      # numpy data, as rosbags gives
    assert np.array_equal(images.to_bgr(m), bgr)
    out = images.to_bgr(msg(gray, 'mono8', pad=6))
    assert out.shape == gray.shape + (3,)
    assert all(np.array_equal(out[:, :, c], gray) for c in range(3))


@pytest.mark.parametrize('kind', ['png', 'jpeg'])
def test_a_compressed_image_decodes_to_its_gray_frame(gray, kind):
    fmt, data = images.to_compressed(gray, kind)
    assert fmt == f'mono8; {kind} compressed mono8'
    got = images.to_gray(SimpleNamespace(format=fmt, data=data))
    assert got.shape == gray.shape and got.dtype == np.uint8
    diff = np.abs(got.astype(int) - gray.astype(int))
    assert diff.max() == 0 if kind == 'png' else diff.mean() < 3.0


def test_a_colour_compressed_image_is_its_luminance(gray):
    import cv2
    bgr = np.dstack([gray, gray // 2, 255 - gray])
    ok, buf = cv2.imencode('.png', bgr)
    got = images.to_gray(SimpleNamespace(format='bgr8; png compressed bgr8', data=buf.tobytes()))
    assert np.array_equal(got, cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY))


@pytest.mark.parametrize('data, words', [
    (b'', 'empty compressed image'),
    (b'GIF89a' + bytes(50), 'neither a JPEG nor a PNG'),
    (b'\xff\xd8\xff\xe0' + bytes(60), 'corrupt compressed image'),
])
def test_a_bad_compressed_image_is_refused_with_a_reason(data, words):
    with pytest.raises(images.ImageError, match=words):
        images.to_gray(SimpleNamespace(format='jpeg', data=data))


def test_a_lossless_stream_gives_the_raw_decisions_and_the_raw_replay_the_flights_own():
    """bench.compressed on a short flight: PNG is raw to the bit; raw is the flight's turns."""
    from delfly_avoid.tools.bench.compressed import compare
    rows = {r['encoding']: r for r in compare(['office'], [1], duration=6.0, qualities=(95,))}
    assert rows['raw']['own'] and rows['raw']['turns'] == rows['raw']['raw_turns'] > 0
    png = rows['png']
    assert (png['tau_rel'], png['entropy_bit'], png['same_state']) == (0.0, 0.0, 1.0)
    assert png['turns'] == png['raw_turns']
    jpeg = rows['jpeg 95']
    assert 0.0 < jpeg['entropy_bit'] < 0.1            # lossy, and only a little
