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
Labelled approach sequences (the material of secs. 2.3 and 3.2), and their cues.

Frames with their time and true time-to-contact, from an image folder
(:func:`images_folder`, :func:`labelled_folder`), a video (:func:`video_sequence`) or a
rosbag2 bag (:func:`bag_sequences`); the simulator's sources (zoom approaches into
photographs, straight flights at walls) live in ``sim/`` and give the same
:class:`Sequence`. :func:`compute_cues` runs the cores on one: per frame tau_OF, sigma_OF,
yaw rate and the TMG entropy with all positions and with s samples; the frames table
goes to and from CSV. No rclpy.
"""

import csv
from dataclasses import dataclass, field
import math
import os
import re

import numpy as np

from .. import topics as T
from ..vision.capture import image_files

FRAME_COLUMNS = ('source', 'sequence', 'frame', 'file', 't', 'ttc_true', 'distance', 'tau',
                 'tau_sigma', 'yaw_rate', 'entropy_all', 'entropy_s100', 'shipped_fires')
TEXT_COLUMNS = ('source', 'sequence', 'file')
VIDEO_EXTENSIONS = ('.avi', '.mp4', '.mkv', '.mov', '.webm', '.mpg', '.mpeg', '.m4v')


@dataclass
class Sequence:
    """One labelled approach: gray frames, their times (s) and true time-to-contact (s)."""

    source: str
    name: str
    frames: list
    t: np.ndarray
    ttc: np.ndarray
    info: dict = field(default_factory=dict)
    numbers: list = None          # each frame's number (the labels' numbering); default 0..
    files: list = None            # each frame's file name, where it has one
    distance: np.ndarray = None   # m, each frame's distance to the wall ahead (NaN: unknown)

    def __post_init__(self):
        self.t = np.asarray(self.t, np.float64)
        self.ttc = np.asarray(self.ttc, np.float64)
        if not len(self.frames) == len(self.t) == len(self.ttc):
            raise ValueError(f'{self.name}: {len(self.frames)} frames, {len(self.t)} times, '
                             f'{len(self.ttc)} labels')
        if self.numbers is None:
            self.numbers = list(range(len(self.frames)))
        if self.files is None:
            self.files = [''] * len(self.frames)
        self.distance = (np.full(len(self.frames), np.nan) if self.distance is None else
                         np.asarray(self.distance, np.float64))
        if len(self.distance) != len(self.frames):
            raise ValueError(f'{self.name}: {len(self.frames)} frames, '
                             f'{len(self.distance)} distances')


def frame_numbers(names):
    """
    Return each file's frame number.

    The last number in the file name when every name has one and they are distinct
    (``image_1 .. image_99`` are frames 1 .. 99), else the position in natural order from 0.
    """
    nums = []
    for n in names:
        found = re.findall(r'\d+', os.path.splitext(n)[0])
        nums.append(int(found[-1]) if found else None)
    if None not in nums and len(set(nums)) == len(nums):
        return nums
    return list(range(len(names)))


def read_gray(path):
    """Read an image file as uint8 gray; raise ValueError when it cannot be read."""
    import cv2
    img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise ValueError(f'cannot read image {path!r}')
    return img


def images_folder(folder, fps, contact_frame, source=None):
    """
    Read an approach from an image folder: frame i has t = i / fps and ttc = (N - i) / fps.

    N is ``contact_frame``; the frame numbers come from :func:`frame_numbers`.
    """
    if fps <= 0:
        raise ValueError('fps must be positive')
    names = image_files(folder)
    numbers = frame_numbers(names)
    check_contact(f'--contact-frame {contact_frame:g}', contact_frame, max(numbers),
                  f'frame {max(numbers)}', folder)
    nums = np.array(numbers, np.float64)
    frames = [read_gray(os.path.join(folder, n)) for n in names]
    return Sequence(source or os.path.basename(os.path.normpath(folder)),
                    os.path.basename(os.path.normpath(folder)), frames, nums / fps,
                    (contact_frame - nums) / fps, {'files': len(names)}, numbers, names)


def check_contact(option, contact, last, last_text, where):
    """Refuse a contact before the last image: its frames would get a negative ttc."""
    if contact < last:
        raise ValueError(f'{option} lies before the last image of {where!r} ({last_text}): '
                         'the frames after it would get a negative time-to-contact. Give '
                         'the moment of contact, at or after the last image (cut the '
                         'sequence there if the camera filmed on)')


def video_sequence(path, contact_time=None, contact_frame=None, source=None):
    """
    Read an approach from a video file, labelled from the video's own timestamps.

    Frame k (from 0) has t = its CAP_PROP_POS_MSEC / 1000 and ttc = contact - t, where the
    contact is ``contact_time`` (s into the video) or the time of frame ``contact_frame``:
    a frame of the video, or one after its end at the mean frame interval of its
    timestamps. No frame rate is assumed.
    """
    import cv2
    if not os.path.isfile(path):
        raise ValueError(f'no video file {path!r} (a video such as '
                         f'{", ".join(VIDEO_EXTENSIONS[:3])}, ... was expected)')
    if (contact_time is None) == (contact_frame is None):
        raise ValueError(f'{path!r}: give the contact as --contact-time or --contact-frame')
    cap = cv2.VideoCapture(path)
    frames, times = [], []
    try:
        while True:
            ok, img = cap.read()
            if not ok or img is None:
                break
            times.append(cap.get(cv2.CAP_PROP_POS_MSEC) / 1000.0)
            frames.append(img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    finally:
        cap.release()
    if len(frames) < 2:
        raise ValueError(f'cannot read {path!r} as a video (OpenCV found {len(frames)} '
                         'frames in it)')
    t = np.array(times)
    if contact_frame is not None:
        last = len(frames) - 1
        check_contact(f'--contact-frame {contact_frame:g}', contact_frame, last,
                      f'frame {last}', path)
        step = (t[-1] - t[0]) / last
        k = int(contact_frame)
        contact_time = (t[k] if k == contact_frame and k <= last
                        else t[-1] + (contact_frame - last) * step)
    check_contact(f'--contact-time {contact_time:g}', contact_time, t[-1],
                  f'{t[-1]:.3f} s', path)
    name = os.path.basename(path)
    return Sequence(source or f'video:{os.path.splitext(name)[0]}', name, frames, t,
                    contact_time - t, {'files': 1, 'contact_s': round(float(contact_time), 6)})


def labelled_folder(folder, labels_csv, source=None):
    """
    Read an approach from an image folder and a CSV with columns t and ttc (s) per frame.

    With a ``file`` column each row names its image; without, rows follow the images in
    natural name order. An optional ``distance`` column (m, to the wall ahead, e.g. from
    stereo) goes into frames.csv and the TMG-by-distance table.
    """
    if not os.path.isfile(labels_csv):
        raise ValueError(f'no labels file {labels_csv!r} (a CSV with columns t and ttc, '
                         'and optionally file, was expected)')
    with open(labels_csv, newline='', encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    if not rows or not {'t', 'ttc'} <= set(rows[0]):
        raise ValueError(f'{labels_csv!r} needs a header with columns t and ttc')
    if 'file' in rows[0]:
        names = [r['file'] for r in rows]
    else:
        names = image_files(folder)
        if len(names) != len(rows):
            raise ValueError(f'{len(names)} images but {len(rows)} label rows')
    frames = [read_gray(os.path.join(folder, n)) for n in names]
    name = os.path.basename(os.path.normpath(folder))
    dist = ([float(r['distance']) if r['distance'] not in ('', None) else math.nan
             for r in rows] if 'distance' in rows[0] else None)
    return Sequence(source or name, name, frames, [float(r['t']) for r in rows],
                    [float(r['ttc']) for r in rows], {'files': len(names)},
                    frame_numbers(names), names, dist)


def bag_sequences(bag, topic=T.CAMERA, ttc_topic=T.SIM_TIME_TO_IMPACT,
                  split_jump=1.0, source=None):
    """
    Labelled sequences from a rosbag2 bag: images on ``topic``, true ttc on ``ttc_topic``.

    Each image gets the newest ttc received at or before it (bag time); images before the
    first ttc are skipped. A new sequence starts where the true ttc jumps up by more than
    ``split_jump`` s (a turn away, or a relaunch after a collision). Image times are the
    header stamps (bag time when unset).
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    from ..vision.images import ImageError, to_gray
    if not os.path.exists(os.path.join(bag, 'metadata.yaml')) and not os.path.isfile(bag):
        raise ValueError(f'no rosbag2 bag {bag!r} (a bag folder with metadata.yaml, as '
                         'ros2 bag record or bag_recorder write it, was expected)')
    ts = get_typestore(Stores.ROS2_JAZZY)
    want = {topic.strip('/'), ttc_topic.strip('/')}
    frames, times, labels = [], [], []
    ttc = None
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic.strip('/') in want]
        if not any(c.topic.strip('/') == topic.strip('/') for c in conns):
            raise ValueError(f'{bag!r} has no topic {topic!r}')
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            if conn.topic.strip('/') == ttc_topic.strip('/'):
                ttc = float(msg.data)
                continue
            if ttc is None:
                continue
            try:
                gray = to_gray(msg)
            except ImageError:
                continue
            st = msg.header.stamp
            t = st.sec + st.nanosec * 1e-9 or t_ns * 1e-9
            frames.append(gray)
            times.append(t)
            labels.append(ttc)
    if not frames:
        raise ValueError(f'{bag!r}: no image with a ttc label ({ttc_topic!r})')
    labels = np.array(labels)
    cuts = [0] + [k for k in range(1, len(labels))
                  if labels[k] - labels[k - 1] > split_jump] + [len(labels)]
    name = os.path.basename(os.path.normpath(bag))
    return [Sequence(source or name, f'{name}#{i}', frames[a:b], times[a:b], labels[a:b])
            for i, (a, b) in enumerate(zip(cuts, cuts[1:])) if b - a >= 2]


def compute_cues(seq, dictionary, flow_config=None, samples=100, seed=0):
    """
    Run the cores on one sequence: the cues of every frame.

    Optic flow runs over the sequence in order (tracking starts at its first frame); the
    entropy is computed on every frame with all positions and with ``samples`` random ones.

    Parameters
    ----------
    seq : Sequence
        The frames, their times (s) and true time-to-contact (s).
    dictionary : TextonDictionary
        The textons of the TMG.
    flow_config : FlowConfig, optional
        The optic flow's settings (default: the package's).
    samples, seed : int
        The TMG's random samples per frame (the paper: 100) and their seed.

    Returns
    -------
    dict of ndarray
        Per-frame arrays by FRAME_COLUMNS: t, ttc_true (s), distance (m, NaN where not
        known), tau, tau_sigma (s), yaw_rate (rad/s), entropy_all, entropy_s100 (bit), and
        shipped_fires: 1 where the shipped controller's detection fires on the frame,
        whatever its form (``RudderController.detects``: the flight's synchroniser and
        the default policy with its defaults, fed frame by frame as the in-process engine
        feeds it), else 0.

    """
    from ..control import ControlConfig, RudderController
    from ..cues import feed
    from ..vision.optic_flow import OpticFlow
    from ..vision.textons import TextonConfig, TextonEntropy
    flow = OpticFlow(flow_config)
    full = TextonEntropy(dictionary, samples=0)
    sampled = TextonEntropy(dictionary, samples=samples, seed=seed)
    shipped = RudderController(ControlConfig())     # the shipped controller's detection
    cols = {k: np.full(len(seq.frames), np.nan) for k in
            ('tau', 'tau_sigma', 'yaw_rate', 'entropy_all', 'entropy_s100', 'shipped_fires')}
    for k, (gray, t) in enumerate(zip(seq.frames, seq.t)):
        est = flow.update(gray, float(t))
        cols['tau'][k], cols['tau_sigma'][k], cols['yaw_rate'][k] = \
            est.tau, est.tau_sigma, est.yaw_rate
        cols['entropy_all'][k] = full.entropy(gray)
        # the TMG and its halves on every frame, as both engines hand them on (cues.feed)
        appearance = sampled.output(gray, TextonConfig.half_samples)
        cols['entropy_s100'][k] = appearance.entropy
        feed(shipped, float(t), 'optic_flow', flow.output(gray, est))
        feed(shipped, float(t), 'appearance', appearance)
        cols['shipped_fires'][k] = float(bool(shipped.detects(float(t))))
    n = len(seq.frames)
    return {'source': [seq.source] * n, 'sequence': [seq.name] * n,
            'frame': np.asarray(seq.numbers), 'file': list(seq.files), 't': seq.t,
            'ttc_true': seq.ttc, 'distance': seq.distance, **cols}


def column(table, k):
    """Return a table's column ``k``; a numeric column it lacks (distance) is NaN."""
    if k in table:
        return np.asarray(table[k])
    return np.full(len(table['t']), np.nan)


def concat(tables):
    """Join per-sequence cue tables into one."""
    if not tables:
        return {k: np.array([]) for k in FRAME_COLUMNS}
    return {k: np.concatenate([column(t, k) for t in tables]) for k in FRAME_COLUMNS}


def write_frames_csv(path, table):
    """Write frames.csv (one row per frame, FRAME_COLUMNS)."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(FRAME_COLUMNS)
        for row in zip(*(column(table, k) for k in FRAME_COLUMNS)):
            w.writerow([_cell(v) for v in row])


def read_frames_csv(path):
    """Read frames.csv back into a table."""
    with open(path, newline='', encoding='utf-8') as f:
        rows = list(csv.DictReader(f))
    out = {}
    for k in FRAME_COLUMNS:
        vals = [r.get(k, '') for r in rows]    # a frames.csv from before the file column
        out[k] = np.array(vals if k in TEXT_COLUMNS else
                          [float(v) if v != '' else math.nan for v in vals])
    return out


def _cell(v):
    if isinstance(v, (float, np.floating)):
        return '' if math.isnan(v) else f'{float(v):.6g}'
    return v
