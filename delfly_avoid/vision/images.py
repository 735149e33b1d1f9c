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
sensor_msgs/Image and CompressedImage <-> numpy, for every encoding the package accepts.

The only module that knows image encodings. Messages are duck-typed (any
object with ``height``, ``width``, ``encoding``, ``is_bigendian``, ``step``,
``data``; a compressed image: ``format`` and ``data``, JPEG or PNG as image_transport's
compressed plugin writes them), so this module needs neither rclpy nor cv_bridge.
:data:`INPUT_PARAMS` is the cue nodes' choice of raw or compressed images.
"""

import cv2
import numpy as np

from ..base.configs import quote
from ..base.spec import Param

# the cue nodes' input: camera/image_raw (sensor_msgs/Image), or image_transport's
# compressed stream of it, camera/image_raw/compressed (sensor_msgs/CompressedImage)
TRANSPORTS = ('raw', 'compressed')
# the message types of a camera stream in a bag
IMAGE_MSGTYPES = ('sensor_msgs/msg/Image', 'sensor_msgs/msg/CompressedImage')
INPUT_PARAMS = (
    Param('image_transport', 'raw',
          'The camera stream read: raw = camera/image_raw (sensor_msgs/Image); compressed = '
          'camera/image_raw/compressed (sensor_msgs/CompressedImage, JPEG or PNG, as '
          "image_transport's compressed plugin publishes it; a bag recorded on a real "
          'ROS 2 system often holds only that). Read at start.', choices=TRANSPORTS,
          read_only=True),
)


class ImageError(ValueError):
    """A message that cannot be turned into an image."""


# encoding -> (bytes per pixel, channels, numpy dtype)
_LAYOUT = {
    'mono8': (1, 1, np.uint8), '8uc1': (1, 1, np.uint8),
    'mono16': (2, 1, np.uint16), '16uc1': (2, 1, np.uint16),
    'rgb8': (3, 3, np.uint8), 'bgr8': (3, 3, np.uint8), '8uc3': (3, 3, np.uint8),
    'rgba8': (4, 4, np.uint8), 'bgra8': (4, 4, np.uint8), '8uc4': (4, 4, np.uint8),
    'yuv422': (2, 2, np.uint8), 'uyvy': (2, 2, np.uint8),
    'yuv422_yuy2': (2, 2, np.uint8), 'yuyv': (2, 2, np.uint8),
}
ENCODINGS = tuple(sorted(_LAYOUT))


def _pixels(msg):
    """Return the message's pixels as an (H, W[, C]) array view, validated."""
    enc = str(msg.encoding).lower()
    if enc not in _LAYOUT:
        raise ImageError(f'unsupported encoding {quote(str(msg.encoding))} (supported: '
                         f'{", ".join(ENCODINGS)})')
    bpp, channels, dtype = _LAYOUT[enc]
    height, width, step = int(msg.height), int(msg.width), int(msg.step)
    if height <= 0 or width <= 0:
        raise ImageError(f'empty image {width}x{height}')
    if step < width * bpp:
        raise ImageError(f'step {step} is smaller than width x {bpp} bytes = {width * bpp}')
    if channels == 2 and width % 2:
        raise ImageError(f'{enc} needs an even width, got {width}')
    data = msg.data
    buf = np.frombuffer(data if isinstance(data, (bytes, bytearray, memoryview))
                        else memoryview(data), dtype=np.uint8)
    if buf.size < step * height:
        raise ImageError(f'data has {buf.size} bytes, step x height needs {step * height}')
    rows = buf[:step * height].reshape(height, step)[:, :width * bpp]
    if dtype == np.uint16:
        order = '>' if msg.is_bigendian else '<'
        px = np.ascontiguousarray(rows).view(np.dtype(order + 'u2')).reshape(height, width)
        return enc, px
    if channels == 1:
        return enc, rows
    return enc, rows.reshape(height, width, channels)


def to_gray(msg):
    """
    Return the message as a 2-D uint8 gray image (a copy, safe to keep).

    Parameters
    ----------
    msg : sensor_msgs.msg.Image or sensor_msgs.msg.CompressedImage
        mono8, mono16, rgb8, bgr8, rgba8, bgra8, yuv422 or yuv422_yuy2; or a JPEG or PNG
        compressed image (:func:`from_compressed`).

    Returns
    -------
    ndarray, shape (height, width), uint8

    Raises
    ------
    ImageError
        An encoding it does not know, or a size that does not match the data.

    """
    if is_compressed(msg):
        return from_compressed(msg)
    enc, px = _pixels(msg)
    if enc in ('mono8', '8uc1'):
        return np.array(px, dtype=np.uint8)
    if enc in ('mono16', '16uc1'):
        return (px >> 8).astype(np.uint8)
    if enc in ('rgb8',):
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_RGB2GRAY)
    if enc in ('bgr8', '8uc3'):
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_BGR2GRAY)
    if enc == 'rgba8':
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_RGBA2GRAY)
    if enc in ('bgra8', '8uc4'):
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_BGRA2GRAY)
    if enc in ('yuv422', 'uyvy'):          # U Y V Y: luma at odd bytes
        return np.ascontiguousarray(px.reshape(px.shape[0], -1)[:, 1::2])
    return np.ascontiguousarray(px.reshape(px.shape[0], -1)[:, 0::2])  # Y U Y V


def to_bgr(msg):
    """
    Return the message as a BGR uint8 image (a copy): bgr8 and rgb8 in colour, the rest gray.

    Parameters
    ----------
    msg : sensor_msgs.msg.Image
        Any encoding :func:`to_gray` takes.

    Returns
    -------
    ndarray, shape (height, width, 3), uint8

    """
    enc, px = _pixels(msg)
    if enc in ('bgr8', '8uc3'):
        return np.array(px, dtype=np.uint8)
    if enc == 'rgb8':
        return cv2.cvtColor(np.ascontiguousarray(px), cv2.COLOR_RGB2BGR)
    return cv2.cvtColor(to_gray(msg), cv2.COLOR_GRAY2BGR)


def resize_gray(gray, width, height):
    """
    Resize a gray image to width x height (area filter when shrinking).

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W)
        The image.
    width, height : int
        The size wanted (px).

    Returns
    -------
    ndarray of uint8, shape (height, width)
        The image (``gray`` itself at that size).

    """
    if gray.shape[1] == width and gray.shape[0] == height:
        return gray
    shrink = gray.shape[1] > width or gray.shape[0] > height
    return cv2.resize(gray, (width, height),
                      interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def from_gray(gray, encoding='mono8'):
    """
    Encode a uint8 gray image as (encoding, step, bytes) for a sensor_msgs/Image.

    Parameters
    ----------
    gray : array_like of uint8, shape (H, W)
        The image.
    encoding : str
        A sensor_msgs/Image encoding (mono8, mono16, rgb8, bgr8, rgba8, bgra8, the YUV 4:2:2
        ones).

    Returns
    -------
    tuple
        (encoding, step in bytes, data bytes); ImageError for an encoding it cannot write.

    """
    gray = np.ascontiguousarray(gray, dtype=np.uint8)
    h, w = gray.shape
    enc = encoding.lower()
    if enc == 'mono8':
        img = gray
    elif enc == 'mono16':
        img = (gray.astype('<u2') * 257)
    elif enc in ('rgb8', 'bgr8'):
        img = np.repeat(gray[:, :, None], 3, axis=2)
    elif enc in ('rgba8', 'bgra8'):
        img = np.dstack([gray, gray, gray, np.full_like(gray, 255)])
    elif enc in ('yuv422', 'uyvy', 'yuv422_yuy2', 'yuyv'):
        if w % 2:
            raise ImageError(f'{enc} needs an even width, got {w}')
        img = np.empty((h, w * 2), np.uint8)
        chroma = np.full((h, w), 128, np.uint8)
        y_first = enc in ('yuv422_yuy2', 'yuyv')
        img[:, 0::2] = gray if y_first else chroma
        img[:, 1::2] = chroma if y_first else gray
    else:
        raise ImageError(f'cannot encode {encoding!r}')
    return encoding, img.strides[0], img.tobytes()


def from_frame(frame, encoding='mono8'):
    """
    Encode a uint8 frame, gray (H, W) or BGR (H, W, 3) as OpenCV reads it, as an image.

    Returns (encoding, step, bytes). A BGR frame goes out as bgr8 or rgb8 as it is, and
    as its luminance in every other encoding; a gray frame as :func:`from_gray` does.

    Parameters
    ----------
    frame : array_like of uint8, shape (H, W) or (H, W, 3)
        A gray or BGR frame.
    encoding : str
        The image encoding to write.

    Returns
    -------
    tuple
        (encoding, step in bytes, data bytes).

    """
    frame = np.asarray(frame, dtype=np.uint8)
    if frame.ndim == 2:
        return from_gray(frame, encoding)
    if frame.ndim != 3 or frame.shape[2] != 3:
        raise ImageError(f'a frame is gray (H, W) or BGR (H, W, 3), not {frame.shape}')
    enc = encoding.lower()
    if enc in ('bgr8', 'rgb8'):
        img = np.ascontiguousarray(frame if enc == 'bgr8' else frame[:, :, ::-1])
        return encoding, img.strides[0], img.tobytes()
    return from_gray(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), encoding)


def fill_image_msg(msg, gray, encoding='mono8', stamp=None, frame_id='camera'):
    """
    Fill an already constructed sensor_msgs/Image from a gray (or BGR) uint8 frame.

    Parameters
    ----------
    msg : sensor_msgs.msg.Image
        The message to fill.
    gray : ndarray of uint8
        A gray (H, W) or BGR (H, W, 3) frame.
    encoding : str
        The encoding to write.
    stamp : builtin_interfaces.msg.Time, optional
        The capture stamp.
    frame_id : str
        The header's frame.

    Returns
    -------
    sensor_msgs.msg.Image
        ``msg``.

    """
    encoding, step, data = from_frame(gray, encoding)
    msg.height, msg.width = int(gray.shape[0]), int(gray.shape[1])
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = int(step)
    msg.data = data
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def is_compressed(msg):
    """
    Return whether a message is a compressed image (it has ``format``, no ``encoding``).

    Parameters
    ----------
    msg : object
        A sensor_msgs/Image or sensor_msgs/CompressedImage (duck-typed).

    Returns
    -------
    bool
        True for a compressed image.

    """
    return hasattr(msg, 'format') and not hasattr(msg, 'encoding')


MAX_COMPRESSED_PIXELS = 4096 * 4096     # a compressed frame larger than this is refused


def from_compressed(msg):
    """
    Decode a sensor_msgs/CompressedImage (JPEG or PNG, any depth) to uint8 gray.

    Parameters
    ----------
    msg : sensor_msgs.msg.CompressedImage
        Its ``data`` holds the file's bytes; ``format`` is image_transport's text
        (``"mono8; jpeg compressed mono8"``, ``"bgr8; png compressed bgr8"``, ``"jpeg"``);
        the bytes say what they are, the format is only quoted in a refusal.

    Returns
    -------
    ndarray, shape (height, width), uint8

    Raises
    ------
    ImageError
        No data, bytes that are neither a JPEG nor a PNG, a corrupt file, or a frame
        larger than :data:`MAX_COMPRESSED_PIXELS`.

    """
    data = msg.data
    buf = np.frombuffer(data if isinstance(data, (bytes, bytearray, memoryview))
                        else memoryview(data), dtype=np.uint8)
    what = quote(str(msg.format))
    if buf.size == 0:
        raise ImageError(f'empty compressed image (format {what})')
    head = bytes(buf[:8])
    if not (head.startswith(b'\xff\xd8') or head.startswith(b'\x89PNG\r\n\x1a\n')):
        raise ImageError(f'a compressed image that is neither a JPEG nor a PNG '
                         f'(format {what})')
    img = cv2.imdecode(buf, cv2.IMREAD_UNCHANGED)
    if img is None or img.size == 0:
        raise ImageError(f'a corrupt compressed image ({buf.size} bytes, format {what})')
    if img.shape[0] * img.shape[1] > MAX_COMPRESSED_PIXELS:
        raise ImageError(f'a compressed image of {img.shape[1]}x{img.shape[0]} pixels, '
                         f'more than {MAX_COMPRESSED_PIXELS}')
    # the same gray as the raw encodings give (to_gray): mono16's high byte, BGR's luma
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    if img.ndim == 3 and img.shape[2] == 2:              # gray and alpha
        img = img[:, :, 0]
    elif img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGRA2GRAY if img.shape[2] == 4 else
                           cv2.COLOR_BGR2GRAY)
    return np.ascontiguousarray(img, dtype=np.uint8)


def to_compressed(gray, kind='jpeg', quality=95):
    """
    Encode a uint8 gray frame as a compressed image's (format, data).

    Parameters
    ----------
    gray : ndarray of uint8, shape (H, W)
        The frame.
    kind : str
        'jpeg' or 'png'.
    quality : int
        The JPEG quality, 0-100 (image_transport's default: 95).

    Returns
    -------
    tuple
        (format text as image_transport writes it, data bytes).

    """
    if kind not in ('jpeg', 'png'):
        raise ImageError(f'cannot compress as {kind!r} (jpeg, png)')
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality)] if kind == 'jpeg' else []
    ok, buf = cv2.imencode('.jpg' if kind == 'jpeg' else '.png',
                           np.ascontiguousarray(gray, dtype=np.uint8), params)
    if not ok:
        raise ImageError(f'{kind} encoding failed')
    return f'mono8; {kind} compressed mono8', buf.tobytes()
