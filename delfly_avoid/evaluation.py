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
The paper's evaluation (secs. 2.3 and 3.2) and the calibration of the thresholds.

* Labelled approach sequences: frames with their time and true time-to-contact, from an
  image folder (``images_folder``, ``labelled_folder``) or a rosbag2 bag (``bag_sequences``);
  the simulator's sources (zoom approaches into photographs, straight flights at walls)
  live in ``sim/`` and give the same :class:`Sequence`.
* :func:`compute_cues`: per frame tau_OF, sigma_OF, yaw rate (the optic-flow core) and the
  TMG entropy with all positions and with s = 100 samples (the texton core).
* Sec. 2.3: :func:`entropy_slopes`, one least-squares line per sequence.
* Sec. 3.2: :func:`roc` and :func:`auc_table` for the paper's five rules at the six tau*.
* :func:`calibrate`: the thresholds of the flight rule at a documented operating point.

How a rule with several thresholds is swept (the paper does not say):
each cue is replaced by its quantile rank over the evaluated frames (in (0, 1], equal
values sharing the lowest; a frame on which a cue cannot fire, NaN or tau_OF < 0, gets
rank +inf). Every
threshold is then the same quantile q of its own cue: ``x < quantile_q(x)`` is
``rank(x) < q``, so ``A and B`` fires when ``max(rank_A, rank_B) < q`` and ``A or B``
when ``min(rank_A, rank_B) < q``. Sweeping q from 0 to 1 gives one ROC curve per rule,
computed with scikit-learn's ``roc_curve``; for one cue it is that cue's ordinary ROC.
Beside it, the *envelope* AUC is the area under the best true-positive rate reachable at
each false-positive rate by any combination of thresholds on a grid of quantiles of each
cue (points joined by straight lines): what the best tuning of that rule can reach, an
optimistic figure since it is chosen on the data it is scored on.

A frame is positive when its true time-to-contact is below tau* (and not negative). The
rules use tau_OF's detection form of the controller, 0 <= tau_OF < threshold.
No rclpy in this module.
"""

import csv
from dataclasses import dataclass, field
import math
import os
import re

import numpy as np

from . import topics as T

TAU_STARS = (1 / 3, 2 / 3, 1.0, 4 / 3, 5 / 3, 2.0)
TAU_STAR_NAMES = {1 / 3: '1/3', 2 / 3: '2/3', 1.0: '1', 4 / 3: '4/3', 5 / 3: '5/3', 2.0: '2'}
# the paper's five rules, in the order of its tables
RULES = ('tau', 'tmg', 'tau_and_sigma', 'tau_or_tmg', 'tau_and_sigma_or_tmg')
RULE_LABELS = {'tau': 'tau_OF', 'tmg': 'TMG', 'tau_and_sigma': 'tau_OF and sigma_OF',
               'tau_or_tmg': 'tau_OF or TMG',
               'tau_and_sigma_or_tmg': '(tau_OF and sigma_OF) or TMG'}
RULE_SHORT = {'tau': 'tau', 'tmg': 'TMG', 'tau_and_sigma': 'tau&sigma',
              'tau_or_tmg': 'tau|TMG', 'tau_and_sigma_or_tmg': '(tau&sigma)|TMG'}
# the cues each rule thresholds
RULE_CUES = {'tau': ('tau',), 'tmg': ('tmg',), 'tau_and_sigma': ('tau', 'sigma'),
             'tau_or_tmg': ('tau', 'tmg'), 'tau_and_sigma_or_tmg': ('tau', 'sigma', 'tmg')}
FRAME_COLUMNS = ('source', 'sequence', 'frame', 'file', 't', 'ttc_true', 'tau', 'tau_sigma',
                 'yaw_rate', 'entropy_all', 'entropy_s100')
TEXT_COLUMNS = ('source', 'sequence', 'file')
VIDEO_EXTENSIONS = ('.avi', '.mp4', '.mkv', '.mov', '.webm', '.mpg', '.mpeg', '.m4v')
IMAGE_EXTENSIONS = ('.png', '.jpg', '.jpeg', '.bmp', '.tif', '.tiff', '.pgm', '.ppm')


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


def natural_key(name):
    """Sort key for natural name order: ``image_2`` before ``image_10``."""
    return [int(p) if p.isdigit() else p.lower() for p in re.split(r'(\d+)', name)]


def image_files(folder):
    """Return the image files of a folder in natural name order."""
    if not os.path.isdir(folder):
        raise ValueError(f'no folder {folder!r}: a folder of image files '
                         f'({", ".join(IMAGE_EXTENSIONS)}) was expected')
    names = [n for n in os.listdir(folder) if n.lower().endswith(IMAGE_EXTENSIONS)]
    if not names:
        raise ValueError(f'no images in {folder!r} (files ending in '
                         f'{", ".join(IMAGE_EXTENSIONS)} were expected)')
    return sorted(names, key=natural_key)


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
    natural name order.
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
    return Sequence(source or name, name, frames, [float(r['t']) for r in rows],
                    [float(r['ttc']) for r in rows], {'files': len(names)},
                    frame_numbers(names), names)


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
    from .images import ImageError, to_gray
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
    Run the cores on one sequence; return a dict of per-frame arrays (FRAME_COLUMNS).

    Optic flow runs over the sequence in order (tracking starts at its first frame); the
    entropy is computed on every frame with all positions and with ``samples`` random ones.
    """
    from .optic_flow import OpticFlow
    from .textons import TextonEntropy
    flow = OpticFlow(flow_config)
    full = TextonEntropy(dictionary, samples=0)
    sampled = TextonEntropy(dictionary, samples=samples, seed=seed)
    cols = {k: np.full(len(seq.frames), np.nan) for k in
            ('tau', 'tau_sigma', 'yaw_rate', 'entropy_all', 'entropy_s100')}
    for k, (gray, t) in enumerate(zip(seq.frames, seq.t)):
        est = flow.update(gray, float(t))
        cols['tau'][k], cols['tau_sigma'][k], cols['yaw_rate'][k] = \
            est.tau, est.tau_sigma, est.yaw_rate
        cols['entropy_all'][k] = full.entropy(gray)
        cols['entropy_s100'][k] = sampled.entropy(gray)
    n = len(seq.frames)
    return {'source': [seq.source] * n, 'sequence': [seq.name] * n,
            'frame': np.asarray(seq.numbers), 'file': list(seq.files), 't': seq.t,
            'ttc_true': seq.ttc, **cols}


def concat(tables):
    """Join per-sequence cue tables into one."""
    if not tables:
        return {k: np.array([]) for k in FRAME_COLUMNS}
    out = {}
    for k in FRAME_COLUMNS:
        parts = [np.asarray(t[k]) for t in tables]
        out[k] = np.concatenate(parts)
    return out


def write_frames_csv(path, table):
    """Write frames.csv (one row per frame, FRAME_COLUMNS)."""
    with open(path, 'w', newline='', encoding='utf-8') as f:
        w = csv.writer(f)
        w.writerow(FRAME_COLUMNS)
        for row in zip(*(table[k] for k in FRAME_COLUMNS)):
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


# ----------------------------------------------------------------------- sec. 2.3 slopes
def entropy_slopes(table, column='entropy_all'):
    """Return one row per sequence: source, sequence, frames, slope (bit/s), intercept."""
    rows = []
    seqs = np.asarray(table['sequence'])
    for name in dict.fromkeys(seqs.tolist()):
        sel = seqs == name
        t, h = np.asarray(table['t'])[sel], np.asarray(table[column])[sel]
        ok = np.isfinite(h) & np.isfinite(t)
        if ok.sum() < 2:
            continue
        slope, icpt = np.polyfit(t[ok], h[ok], 1)
        rows.append({'source': str(np.asarray(table['source'])[sel][0]), 'sequence': name,
                     'frames': int(ok.sum()), 'slope': float(slope),
                     'intercept': float(icpt)})
    return rows


def negative_share(slopes):
    """Return the proportion of negative slopes (nan when there are none)."""
    return float(np.mean([r['slope'] < 0 for r in slopes])) if slopes else math.nan


# ------------------------------------------------------------------- sec. 3.2 ROC / AUC
def cue_values(table, entropy='entropy_s100'):
    """Return the thresholded cue arrays; a value at which the cue cannot fire is NaN."""
    tau = np.asarray(table['tau'], np.float64).copy()
    tau[~(tau >= 0)] = np.nan                              # 0 <= tau_OF: receding never fires
    return {'tau': tau, 'sigma': np.asarray(table['tau_sigma'], np.float64),
            'tmg': np.asarray(table[entropy], np.float64)}


LABEL_EPS = 1e-9      # s: times-to-contact are compared at 1 ns


def labels(table, tau_star):
    """
    Return the positives: 0 <= true time-to-contact < tau_star, at 1 ns resolution.

    A frame 1 s before contact at 30 Hz is (N - i) / 30 = 1.0 in a folder and
    t_N - t_i = 0.9999999999999996 from a video's timestamps: compared at 1 ns, both are
    the same frame at the boundary (not positive at tau* = 1 s).
    """
    ttc = np.asarray(table['ttc_true'], np.float64)
    return (ttc > -LABEL_EPS) & (ttc < tau_star - LABEL_EPS)


def ranks(x):
    """
    Quantile rank of each finite value, (1 + number of smaller values) / n; NaN -> +inf.

    Equal values share the lowest rank: ``x < threshold`` fires on all of them at once.
    """
    from scipy.stats import rankdata
    x = np.asarray(x, np.float64)
    out = np.full(len(x), np.inf)
    ok = np.isfinite(x)
    if ok.any():
        out[ok] = rankdata(x[ok], method='min') / ok.sum()
    return out


def rule_score(rule, cues):
    """
    Return the quantile q above which a frame fires under the equal-quantile sweep (+inf: never).

    ``and`` is the max of the cues' ranks, ``or`` the min.
    """
    r = {k: ranks(cues[k]) for k in RULE_CUES[rule]}
    if rule in ('tau', 'tmg'):
        return r[rule]
    if rule == 'tau_and_sigma':
        return np.maximum(r['tau'], r['sigma'])
    if rule == 'tau_or_tmg':
        return np.minimum(r['tau'], r['tmg'])
    return np.minimum(np.maximum(r['tau'], r['sigma']), r['tmg'])


def roc(rule, cues, y):
    """Return (fpr, tpr, auc) of a rule's equal-quantile sweep (scikit-learn)."""
    from sklearn.metrics import auc, roc_curve
    score = rule_score(rule, cues)
    # a frame that can never fire is ranked below every frame that can
    s = np.where(np.isfinite(score), -score, -2.0)
    fpr, tpr, _ = roc_curve(y, s)
    return fpr, tpr, float(auc(fpr, tpr))


def threshold_grid(x, levels=24, extra=()):
    """Candidate thresholds of a cue: its quantiles, just above its maximum, and extras."""
    x = np.asarray(x, np.float64)
    x = x[np.isfinite(x)]
    if not len(x):
        return np.array(sorted(set(extra)), np.float64)
    q = np.quantile(x, np.linspace(0, 1, levels + 1)[1:])
    top = np.nextafter(x.max(), np.inf)
    return np.unique(np.concatenate([q, [top], np.asarray(extra, np.float64)]))


def _fires_lt(x, thresholds):
    """Boolean matrix (thresholds x frames) of x < threshold (NaN never)."""
    x = np.asarray(x, np.float64)
    with np.errstate(invalid='ignore'):
        return x[None, :] < np.asarray(thresholds)[:, None]


def rule_points(rule, cues, y, grids):
    """
    Every threshold combination of a rule on the grids: (thresholds, tp, fp).

    ``thresholds`` is an array of shape (combinations, cues of the rule) in RULE_CUES order.
    """
    names = RULE_CUES[rule]
    masks = [_fires_lt(cues[k], grids[k]) for k in names]
    y = np.asarray(y, bool)
    if len(names) == 1:
        fire = masks[0]
        idx = np.arange(len(grids[names[0]]))[:, None]
    elif rule == 'tau_and_sigma':
        fire = (masks[0][:, None, :] & masks[1][None, :, :]).reshape(-1, len(y))
        idx = np.stack(np.meshgrid(*[np.arange(len(grids[k])) for k in names],
                                   indexing='ij'), -1).reshape(-1, 2)
    elif rule == 'tau_or_tmg':
        fire = (masks[0][:, None, :] | masks[1][None, :, :]).reshape(-1, len(y))
        idx = np.stack(np.meshgrid(*[np.arange(len(grids[k])) for k in names],
                                   indexing='ij'), -1).reshape(-1, 2)
    else:
        return _points_and_or(cues, y, grids, masks)
    tp = (fire & y).sum(1)
    fp = (fire & ~y).sum(1)
    th = np.stack([np.asarray(grids[k])[idx[:, i]] for i, k in enumerate(names)], 1)
    return th, tp, fp


def _points_and_or(cues, y, grids, masks):
    """(tau and sigma) or tmg over the grids, one (tau, sigma) pair at a time."""
    gt, gs, gm = (np.asarray(grids[k]) for k in ('tau', 'sigma', 'tmg'))
    tmg = masks[2]                                     # (len gm, frames)
    th, tps, fps = [], [], []
    for i in range(len(gt)):
        ab = masks[0][i][None, :] & masks[1]           # (len gs, frames)
        for j in range(len(gs)):
            fire = ab[j][None, :] | tmg                # (len gm, frames)
            tps.append((fire & y).sum(1))
            fps.append((fire & ~y).sum(1))
            th.append(np.stack([np.full(len(gm), gt[i]), np.full(len(gm), gs[j]), gm], 1))
    return np.concatenate(th), np.concatenate(tps), np.concatenate(fps)


def envelope(fpr, tpr):
    """
    Return the upper envelope of ROC points, from (0, 0) to (1, 1): (fpr, tpr, auc).

    At each false-positive rate, the best true-positive rate of any point at or below it;
    the points are joined by straight lines, as a ROC curve's are (scikit-learn's ``auc``).
    """
    from sklearn.metrics import auc
    order = np.lexsort((-np.asarray(tpr), np.asarray(fpr)))
    f = np.concatenate([[0.0], np.asarray(fpr)[order], [1.0]])
    t = np.maximum.accumulate(np.concatenate([[0.0], np.asarray(tpr)[order], [1.0]]))
    keep = np.concatenate([np.diff(f) > 0, [True]])      # one point per FPR: the best
    return f[keep], t[keep], float(auc(f[keep], t[keep]))


def default_grids(cues, levels=24):
    """Threshold grids of every cue (quantiles), with the paper's literal values added."""
    from .control.paper import LITERAL
    return {'tau': threshold_grid(cues['tau'], levels, [LITERAL['tau_max']]),
            'sigma': threshold_grid(cues['sigma'], levels,
                                    [LITERAL['tau_sigma_max']]),
            'tmg': threshold_grid(cues['tmg'], levels,
                                  [LITERAL['entropy_threshold']])}


def auc_table(table, tau_stars=TAU_STARS, rules=RULES, entropy='entropy_s100', levels=24):
    """Return rows: rule, tau_star, auc (equal-quantile sweep), auc_envelope, n_pos, n_neg."""
    cues = cue_values(table, entropy)
    grids = default_grids(cues, levels)
    rows = []
    for ts in tau_stars:
        y = labels(table, ts)
        n_pos, n_neg = int(y.sum()), int((~y).sum())
        for rule in rules:
            if n_pos == 0 or n_neg == 0:
                a = ae = math.nan
            else:
                a = roc(rule, cues, y)[2]
                _, tp, fp = rule_points(rule, cues, y, grids)
                ae = envelope(fp / n_neg, tp / n_pos)[2]
            rows.append({'rule': rule, 'tau_star': ts, 'auc': a, 'auc_envelope': ae,
                         'n_pos': n_pos, 'n_neg': n_neg})
    return rows


def format_auc_table(rows, key='auc'):
    """Return a text table like the paper's tables 1-2: one row per tau*, one column per rule."""
    rules = list(dict.fromkeys(r['rule'] for r in rows))
    head = f'{"tau*":>5} ' + ''.join(f'{RULE_SHORT[r]:>17}' for r in rules)
    lines = [head]
    for ts in dict.fromkeys(r['tau_star'] for r in rows):
        vals = {r['rule']: r[key] for r in rows if r['tau_star'] == ts}
        best = max((v for v in vals.values() if math.isfinite(v)), default=math.nan)
        cells = ''.join(f'{(f"{vals[r]:.3f}" + ("*" if vals[r] == best else " ")):>17}'
                        for r in rules)
        lines.append(f'{TAU_STAR_NAMES.get(ts, f"{ts:.3g}"):>5} {cells}')
    lines.append('(* the best rule at that tau*)')
    return '\n'.join(lines)


# --------------------------------------------------------------------------- calibration
# the paper policy's parameter each cue's threshold is (paper.<name> on rudder_controller)
CALIBRATED = {'tau_max': 'tau', 'tau_sigma_max': 'sigma', 'entropy_threshold': 'tmg'}


@dataclass
class Calibration:
    """Thresholds of the flight rule at an operating point, and how they were found."""

    tau_max: float
    tau_sigma_max: float
    entropy_threshold: float
    tau_star: float
    max_fpr: float
    tpr: float
    fpr: float
    n_pos: int
    n_neg: int

    def thresholds(self):
        """Return the three thresholds by name (the paper policy's parameter names)."""
        return {'tau_max': float(self.tau_max), 'tau_sigma_max': float(self.tau_sigma_max),
                'entropy_threshold': float(self.entropy_threshold)}

    def params(self, policy='paper'):
        """Return the rudder_controller parameters: the thresholds of ``policy``."""
        return {f'{policy}.{k}': v for k, v in self.thresholds().items()}


def calibrate(table, tau_star=4 / 3, max_fpr=0.05, entropy='entropy_s100', levels=24,
              grids=None):
    """
    Pick (tau_max, tau_sigma_max, entropy_threshold) of ``(tau and sigma) or TMG``.

    The operating point: the most true positives among the combinations on the grids
    whose false-positive rate is at most ``max_fpr``; ties go to fewer false positives,
    then to the first combination in grid order (tau, sigma, TMG ascending).
    """
    cues = cue_values(table, entropy)
    grids = grids or default_grids(cues, levels)
    y = labels(table, tau_star)
    n_pos, n_neg = int(y.sum()), int((~y).sum())
    if n_pos == 0 or n_neg == 0:
        raise ValueError(f'calibration needs positives and negatives at tau* = {tau_star}')
    th, tp, fp = rule_points('tau_and_sigma_or_tmg', cues, y, grids)
    ok = fp <= max_fpr * n_neg
    if not ok.any():
        raise ValueError(f'no threshold combination has a false-positive rate <= {max_fpr}')
    cand = np.flatnonzero(ok)
    # lexsort: last key first; the first combination in grid order among equals
    best = cand[np.lexsort((cand, fp[cand], -tp[cand]))[0]]
    return Calibration(*(float(v) for v in th[best]), tau_star=tau_star, max_fpr=max_fpr,
                       tpr=float(tp[best] / n_pos), fpr=float(fp[best] / n_neg),
                       n_pos=n_pos, n_neg=n_neg)


def params_yaml(cal, comment=''):
    """Return a params file with the calibrated rudder_controller section (any namespace)."""
    lines = [f'# {c}' for c in comment.splitlines()] if comment else []
    lines += ['/**/rudder_controller:', '  ros__parameters:']
    lines += [f'    {k}: {v!r}' for k, v in cal.params().items()]
    return '\n'.join(lines) + '\n'
