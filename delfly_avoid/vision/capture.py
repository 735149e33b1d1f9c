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
Frames from a camera, a video file or an image folder, with OpenCV's VideoCapture.

The DelFly's analog video reaches the ground station through a USB frame grabber, a
V4L2 device (``/dev/video0``); the paper's own data are videos. :func:`open_source` takes
one ``source`` string and returns a :class:`FrameSource`:

* a device, by index (``0``) or path (``/dev/video0``): :class:`DeviceSource`, with a
  width, height and frame rate requested;
* an image folder, read in natural name order (``image_2`` before ``image_10``):
  :class:`FolderSource`;
* anything else is a video file: :class:`VideoFileSource`.

Every source gives :meth:`FrameSource.read` -> ``(frame, t)``: a uint8 gray or BGR
image and its time in seconds on the source's own timeline (a video's
``CAP_PROP_POS_MSEC``, a folder's frame index over its rate; None for a device, whose
frames are stamped when grabbed), or ``(None, None)`` when there is none. A missing or
unreadable source raises :class:`SourceError` with what was expected. :class:`Backoff`
spaces the retries of a device that is missing or unplugged. No rclpy.
"""

import os
import re

import cv2

from ..base.spec import Param

DEFAULT_FOLDER_RATE = 30.0     # Hz: an image folder has no rate of its own
IMAGE_EXTENSIONS = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.pgm', '.ppm')


def natural_key(name):
    """
    Sort key for natural name order: ``image_2`` before ``image_10``.

    Parameters
    ----------
    name : str
        A file name.

    Returns
    -------
    list
        Its digit runs as int, the rest lower case.

    """
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r'(\d+)', name)]


def image_files(folder):
    """
    Return the image files of a folder in natural name order.

    Parameters
    ----------
    folder : str
        The folder.

    Returns
    -------
    list of str
        The image file names (ValueError for no folder or no images).

    """
    if not os.path.isdir(folder):
        raise ValueError(f'no folder {folder!r}: a folder of image files '
                         f'({", ".join(IMAGE_EXTENSIONS)}) was expected')
    names = [n for n in os.listdir(folder) if n.lower().endswith(IMAGE_EXTENSIONS)]
    if not names:
        raise ValueError(f'no images in {folder!r} (files ending in '
                         f'{", ".join(IMAGE_EXTENSIONS)} were expected)')
    return sorted(names, key=natural_key)


class SourceError(RuntimeError):
    """A camera, video or folder that cannot be opened or read; the message says why."""


def source_kind(source):
    """
    Return 'device', 'folder' or 'file' for a source string.

    Parameters
    ----------
    source : str or int
        A device number or path, a video file or an image folder.

    Returns
    -------
    str
        'device', 'folder' or 'file'.

    """
    text = str(source).strip()
    if text.isdigit() or text.startswith('/dev/'):
        return 'device'
    if os.path.isdir(text):
        return 'folder'
    return 'file'


class FrameSource:
    """A stream of frames; see the module docstring."""

    kind = ''
    rate = None                  # Hz: the source's own frame rate, when it has one

    def read(self):
        """Return (frame, t in s on the source's timeline or None), or (None, None)."""
        raise NotImplementedError

    def rewind(self):
        """Go back to the first frame (a file or a folder); False when it cannot."""
        return False

    def close(self):
        """Release the source."""


class DeviceSource(FrameSource):
    """A V4L2 camera or frame grabber, by index or device path."""

    kind = 'device'

    def __init__(self, source, width=0, height=0, fps=0.0):
        text = str(source).strip()
        self.name = text
        if text.startswith('/dev/') and not os.path.exists(text):
            raise SourceError(f'no camera device {text!r} (is the frame grabber plugged in? '
                              'ls /dev/video*)')
        index = int(text) if text.isdigit() else text
        backend = getattr(cv2, 'CAP_V4L2', cv2.CAP_ANY)
        self.cap = cv2.VideoCapture(index, backend)
        if not self.cap.isOpened():
            self.cap.release()
            raise SourceError(f'cannot open camera {text!r} (a V4L2 device by index or '
                              'path, e.g. 0 or /dev/video0)')
        for prop, value in ((cv2.CAP_PROP_FRAME_WIDTH, width),
                            (cv2.CAP_PROP_FRAME_HEIGHT, height), (cv2.CAP_PROP_FPS, fps)):
            if value:
                self.cap.set(prop, float(value))
        rate = self.cap.get(cv2.CAP_PROP_FPS)
        self.rate = rate if rate and rate > 0 else None

    def grab(self):
        """Grab the next frame (blocks until the device has one); False when it fails."""
        return bool(self.cap.grab())

    def retrieve(self):
        """Decode the grabbed frame; return it or None."""
        ok, frame = self.cap.retrieve()
        return frame if ok and frame is not None and frame.size else None

    def read(self):
        """Return (frame, None): a device's frames are stamped when grabbed."""
        if not self.grab():
            return None, None
        frame = self.retrieve()
        return (frame, None) if frame is not None else (None, None)

    def close(self):
        """Release the device."""
        self.cap.release()


class VideoFileSource(FrameSource):
    """A video file (any container and codec OpenCV's FFmpeg reads)."""

    kind = 'file'

    def __init__(self, path):
        self.name = str(path)
        if not os.path.exists(self.name):
            raise SourceError(f'no such file or folder: {self.name!r} (a video file, an '
                              'image folder or a camera such as /dev/video0 was expected)')
        if not os.path.isfile(self.name):
            raise SourceError(f'{self.name!r} is neither a video file nor an image folder')
        self.cap = cv2.VideoCapture(self.name)
        ok = self.cap.isOpened()
        frame = None
        if ok:
            ok, frame = self.cap.read()
            self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
        if not ok or frame is None:
            self.cap.release()
            raise SourceError(f'cannot read {self.name!r} as a video (OpenCV found no frame '
                              'in it)')
        rate = self.cap.get(cv2.CAP_PROP_FPS)
        self.rate = rate if rate and rate > 0 else None

    def read(self):
        """Return the next frame and its time in the video (CAP_PROP_POS_MSEC, s)."""
        ok, frame = self.cap.read()
        if not ok or frame is None:
            return None, None
        # after a read, the position is the time of the frame just read
        return frame, self.cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0

    def rewind(self):
        """Go back to the first frame."""
        return bool(self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0))

    def close(self):
        """Release the file."""
        self.cap.release()


class FolderSource(FrameSource):
    """The images of a folder, in natural name order, at ``rate`` Hz."""

    kind = 'folder'

    def __init__(self, folder, rate=DEFAULT_FOLDER_RATE):
        self.name = str(folder)
        try:
            self.files = [os.path.join(self.name, n) for n in image_files(self.name)]
        except (OSError, ValueError) as e:
            raise SourceError(f'no images in the folder {self.name!r} ({e})') from None
        self.rate = float(rate)
        self.index = 0

    def read(self):
        """Return the next image and its time (index / rate, s); skip unreadable files."""
        while self.index < len(self.files):
            k = self.index
            self.index += 1
            frame = cv2.imread(self.files[k], cv2.IMREAD_UNCHANGED)
            if frame is not None and frame.size:
                if frame.ndim == 3 and frame.shape[2] == 4:
                    frame = cv2.cvtColor(frame, cv2.COLOR_BGRA2BGR)
                return frame, k / self.rate
        return None, None

    def rewind(self):
        """Go back to the first image."""
        self.index = 0
        return True


def open_source(source, width=0, height=0, fps=0.0, folder_rate=DEFAULT_FOLDER_RATE):
    """
    Return the FrameSource of a source string; raise SourceError when it cannot be.

    Parameters
    ----------
    source : str
        A camera index or device (0, /dev/video0), a video file or an image folder.
    width, height : int
        Camera: the frame size to request (px; 0 = the device's).
    fps : float
        Camera: the frame rate to request (Hz; 0 = the device's).
    folder_rate : float
        Folder: frames a second (Hz).

    Returns
    -------
    FrameSource

    """
    kind = source_kind(source)
    if kind == 'device':
        return DeviceSource(source, width, height, fps)
    if kind == 'folder':
        return FolderSource(source, folder_rate)
    return VideoFileSource(source)


class Backoff:
    """Retry delays that double from ``first`` up to ``most`` s; :meth:`reset` on success."""

    def __init__(self, first=0.5, most=5.0):
        self.first, self.most = float(first), float(most)
        self.delay = self.first

    def next_delay(self):
        """Return the delay before the next retry, and double the one after it."""
        delay = min(self.delay, self.most)
        self.delay = min(self.delay * 2, self.most)
        return delay

    def reset(self):
        """Start again from the first delay."""
        self.delay = self.first


def _source(value):
    return None if value.strip() else ('source must name a camera (0, /dev/video0), a video '
                                       'file or an image folder')


# camera_source's parameters (delfly_avoid.base.params indexes them)
PARAMS = (
    Param('source', '0', 'What to publish: a V4L2 camera or frame grabber by index or path '
          '(0, /dev/video0), a video file, or an image folder (natural name order).',
          check=_source),
    Param('width', 0, 'Camera: frame width to request (0 = the device default).', lo=0,
          hi=8192, unit='px'),
    Param('height', 0, 'Camera: frame height to request (0 = the device default).', lo=0,
          hi=8192, unit='px'),
    Param('fps', 0.0, 'Camera: frame rate to request (0 = the device default).', lo=0.0,
          hi=1000.0, unit='Hz'),
    Param('rate_hz', 0.0, "File or folder: publishing rate; 0 = the video's own frame "
          'rate (a folder: 30 Hz).', lo=0.0, hi=1000.0, unit='Hz'),
    Param('loop', False, 'File or folder: start again at the end (else stop there).'),
    Param('encoding', 'mono8', 'Encoding of camera/image_raw (the cues use gray).',
          choices=('mono8', 'bgr8')),
    Param('frame_id', 'camera', 'header.frame_id of the frames.'),
    Param('reconnect_max_interval', 5.0, 'Camera: upper bound of the backoff between tries '
          'to open a missing or unplugged device.', lo=0.1, hi=600.0, unit='s'),
    Param('wait_for_subscriber', True, 'File or folder: hold the first frame until '
          'camera/image_raw has a subscriber, so a replay is whole (a camera never '
          'waits).'),
    Param('wait_for_subscriber_timeout', 10.0, 'File or folder: start anyway after this '
          'long without a subscriber, and say so; 0 = wait for ever.', lo=0.0, hi=3600.0,
          unit='s'),
)
