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
A fused obstacle detector: a logistic model over an image's cues and their recent trend.

:class:`CueHistory` turns the stream of images (:class:`~.decisions.Image`) into one
feature vector per image (:data:`FEATURES`: the TMG entropy, its average and trend over
the last images, the halves, the optic flow's nearness 1 / tau and its average, sigma_OF,
the yaw rate), on the images' capture stamps. :class:`FusedDetector` is the model: the
probability that a wall is less than ``horizon_s`` ahead, p = 1 / (1 + exp(-(w . z + b)))
with z the standardised features (a missing cue counts as its training mean), and the
threshold at which it fires. It is fitted offline (``train_detector``, scikit-learn, on
generated training rooms) and stored as a small versioned JSON file that the adaptive
policy loads (``adaptive.learned.file``); the file is checked before anything is built
from it (:class:`DetectorError` says why not). No rclpy.
"""

from dataclasses import dataclass, field
import math
import os

import numpy as np

from ..base.configs import quote
from ..base.jsonfiles import read_capped, write_atomic
from ..base.paths import config_path

FORMAT = 'delfly_avoid.fused_detector'
VERSION = 1
MAX_FILE_BYTES = 1 << 16
DEFAULT_FILE = 'fused_detector.json'     # in config/ (share/delfly_avoid/config installed)
# the features, in the order of the model's weights (units: bit, 1/s, rad/s, 0/1)
FEATURES = (
    'entropy',             # bit: the image's TMG
    'entropy_avg',         # bit: its exponential average, time constant FAST_S
    'entropy_trend',       # bit: the FAST_S average minus the SLOW_S one (< 0: falling)
    'entropy_half_min',    # bit: the plainer half's TMG
    'entropy_half_diff',   # bit: |left - right| TMG
    'nearness',            # 1/s: 1 / tau_OF (0 receding, at most MAX_NEARNESS)
    'nearness_avg',        # 1/s: its exponential average, time constant FAST_S
    'nearness_half_max',   # 1/s: the nearer half's 1 / tau
    'log_tau_sigma',       # log(1 + sigma_OF / 1 s)
    'flow_missing',        # 1 when the image has no tau_OF
    'yaw_rate_abs',        # rad/s: |yaw rate| of the optic flow
)
FAST_S, SLOW_S = 0.5, 2.0          # s: the averages' time constants
MAX_NEARNESS = 10.0                # 1/s: a tau_OF under 0.1 s counts as 0.1 s


class DetectorError(ValueError):
    """A detector file that cannot be used, with the reason."""


def nearness(tau):
    """
    Return 1 / tau (1/s) clipped to MAX_NEARNESS, 0 for tau <= 0 (receding), NaN if NaN.

    Parameters
    ----------
    tau : float
        A time-to-impact (s).

    Returns
    -------
    float
        The nearness (1/s).

    """
    if not math.isfinite(tau):
        return math.nan
    return min(1.0 / tau, MAX_NEARNESS) if tau > 0 else 0.0


class _Average:
    """An exponential average on time stamps (NaN samples are skipped)."""

    def __init__(self, window):
        self.window, self.value, self.stamp = window, math.nan, None

    def add(self, stamp, x):
        if not math.isfinite(x):
            return self.value
        if self.stamp is None or not math.isfinite(self.value):
            self.value = x
        else:
            a = 1.0 - math.exp(-max(stamp - self.stamp, 0.0) / self.window)
            self.value += a * (x - self.value)
        self.stamp = stamp
        return self.value


class CueHistory:
    """
    The feature vector of each image, from the images so far (capture stamps).

    :meth:`add` takes the images in stamp order (an image not newer than the last one
    gets the features of its own cues and leaves the averages as they are);
    :meth:`reset` forgets them (after a jump back in time).
    """

    def __init__(self):
        self.reset()

    def reset(self):
        """Forget the images so far."""
        self._h_fast, self._h_slow = _Average(FAST_S), _Average(SLOW_S)
        self._n_fast = _Average(FAST_S)
        self.stamp = None

    def add(self, image):
        """
        Return the features of ``image`` (a float array in FEATURES' order, NaN = missing).

        Parameters
        ----------
        image : Image
            One image's cues (:class:`~.decisions.Image`; times s, nearness 1/s, TMG bits).

        Returns
        -------
        ndarray
            The features.

        """
        h, near = image.entropy, nearness(image.tau)
        newer = self.stamp is None or image.stamp > self.stamp
        if newer:
            self.stamp = image.stamp
            h_avg, h_slow = self._h_fast.add(image.stamp, h), self._h_slow.add(image.stamp, h)
            n_avg = self._n_fast.add(image.stamp, near)
        else:
            h_avg, h_slow, n_avg = self._h_fast.value, self._h_slow.value, self._n_fast.value
        halves = [x for x in (image.entropy_left, image.entropy_right) if math.isfinite(x)]
        near_halves = [x for x in map(nearness, (image.tau_left, image.tau_right))
                       if math.isfinite(x)]
        sigma = image.tau_sigma
        return np.array([
            h, h_avg, h_avg - h_slow,
            min(halves) if halves else math.nan,
            abs(halves[0] - halves[1]) if len(halves) == 2 else math.nan,
            near, n_avg,
            max(near_halves) if near_halves else math.nan,
            math.log1p(sigma) if math.isfinite(sigma) and sigma >= 0 else math.nan,
            0.0 if math.isfinite(image.tau) else 1.0,
            abs(image.yaw_rate) if math.isfinite(image.yaw_rate) else math.nan,
        ])


def standardise(features, mean, scale):
    """
    Return (features - mean) / scale, a missing (non-finite) feature at 0: its mean.

    Parameters
    ----------
    features : ndarray
        Feature vectors (last axis: FEATURES).
    mean, scale : ndarray
        Each feature's mean and scale, in its unit.

    Returns
    -------
    ndarray
        The standardised features (no unit).

    """
    z = (np.asarray(features, dtype=float) - mean) / scale
    return np.where(np.isfinite(z), z, 0.0)


@dataclass(frozen=True)
class FusedDetector:
    """
    The logistic model: weights over the standardised FEATURES, its bias and threshold.

    ``mean`` and ``scale`` standardise the features (z = (x - mean) / scale; a missing
    feature gives z = 0); p = 1 / (1 + exp(-(weights . z + bias))) is the probability of a
    wall less than ``horizon_s`` ahead, and the detector fires at p >= ``threshold``.
    ``made_by`` records how it was fitted (rooms, seeds, scores).
    """

    weights: tuple
    bias: float
    mean: tuple
    scale: tuple
    threshold: float
    horizon_s: float
    made_by: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(FEATURES)
        for key in ('weights', 'mean', 'scale'):
            values = getattr(self, key)
            if len(values) != n or not all(math.isfinite(v) for v in values):
                raise DetectorError(f'{key} must be {n} finite numbers, one per feature')
        if not all(v > 0 for v in self.scale):
            raise DetectorError('scale must be positive')
        if not math.isfinite(self.bias):
            raise DetectorError('bias must be finite')
        if not 0.0 < self.threshold < 1.0:
            raise DetectorError(f'threshold must lie in (0, 1), not {quote(self.threshold)}')
        if not 0.0 < self.horizon_s <= 60.0:
            raise DetectorError('horizon_s must lie in (0, 60] s')
        object.__setattr__(self, '_w', np.asarray(self.weights, dtype=float))
        object.__setattr__(self, '_m', np.asarray(self.mean, dtype=float))
        object.__setattr__(self, '_s', np.asarray(self.scale, dtype=float))

    def probability(self, features):
        """
        Return p for feature rows.

        Parameters
        ----------
        features : array_like, shape (len(FEATURES),) or (n, len(FEATURES))
            Feature vectors (:meth:`CueHistory.add`); NaN = missing.

        Returns
        -------
        float or ndarray
            The probability of a wall within ``horizon_s``, per row.

        """
        z = standardise(features, self._m, self._s)
        return 1.0 / (1.0 + np.exp(-(z @ self._w + self.bias)))

    def threshold_of(self, threshold=0.0):
        """
        Return the probability threshold in use: ``threshold``, or the file's when 0.

        Parameters
        ----------
        threshold : float
            A probability in [0, 1); 0 = the file's.

        Returns
        -------
        float
            The threshold.

        """
        return threshold or self.threshold

    def fires(self, features, threshold=0.0):
        """
        Return whether p >= threshold (0 = the file's) for one feature vector.

        Parameters
        ----------
        features : ndarray
            One feature vector (FEATURES' order).
        threshold : float
            A probability threshold; 0 = the file's.

        Returns
        -------
        bool
            Whether the probability of a wall within the horizon reaches it.

        """
        return bool(self.probability(features) >= self.threshold_of(threshold))

    def to_json(self):
        """Return the file's document."""
        return {
            'format': FORMAT, 'version': VERSION,
            'description': 'Fused obstacle detector of delfly_avoid: a logistic model, '
                           'p = 1 / (1 + exp(-(weights . (x - mean) / scale + bias))) over '
                           'the features, in their order; it fires at p >= threshold.',
            'features': list(FEATURES), 'fast_s': FAST_S, 'slow_s': SLOW_S,
            'weights': [float(v) for v in self.weights], 'bias': float(self.bias),
            'mean': [float(v) for v in self.mean], 'scale': [float(v) for v in self.scale],
            'threshold': float(self.threshold), 'horizon_s': float(self.horizon_s),
            'made_by': self.made_by,
        }

    def save(self, path):
        """
        Write the file atomically (temp file, then rename).

        Parameters
        ----------
        path : str
            The detector file (JSON).

        """
        write_atomic(path, self.to_json())

    @classmethod
    def from_json(cls, doc, name='the document'):
        """
        Build from a document; raise DetectorError naming what is wrong.

        Parameters
        ----------
        doc : dict
            The parsed file.
        name : str
            What to call it in a reason.

        Returns
        -------
        FusedDetector
            The detector.

        """
        if not isinstance(doc, dict) or doc.get('format') != FORMAT:
            raise DetectorError(f'{name} is not a {FORMAT} file')
        if doc.get('version') != VERSION:
            raise DetectorError(f'{name}: unsupported version {quote(doc.get("version"))} '
                                f'(this release reads version {VERSION})')
        if doc.get('features') != list(FEATURES):
            raise DetectorError(f'{name}: its features {quote(doc.get("features"))} are not '
                                f"this release's {list(FEATURES)}")
        if doc.get('fast_s') != FAST_S or doc.get('slow_s') != SLOW_S:
            raise DetectorError(f'{name}: fitted on averages of {quote(doc.get("fast_s"))} '
                                f'and {quote(doc.get("slow_s"))} s, not {FAST_S} and {SLOW_S}')
        values = {}
        for key in ('weights', 'mean', 'scale'):
            v = doc.get(key)
            if not isinstance(v, list) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise DetectorError(f'{name}: {key} must be a list of numbers')
            values[key] = tuple(float(x) for x in v)
        for key in ('bias', 'threshold', 'horizon_s'):
            v = doc.get(key)
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise DetectorError(f'{name}: {key} must be a number')
            values[key] = float(v)
        made_by = doc.get('made_by') or {}
        if not isinstance(made_by, dict):
            raise DetectorError(f'{name}: made_by must be an object')
        try:
            return cls(made_by=made_by, **values)
        except DetectorError as e:
            raise DetectorError(f'{name}: {e}') from None

    @classmethod
    def load(cls, path):
        """
        Read and check a detector file; raise DetectorError when unusable.

        Parameters
        ----------
        path : str
            The detector file (JSON).

        Returns
        -------
        FusedDetector
            The detector.

        """
        doc = read_capped(path, MAX_FILE_BYTES, DetectorError, 'detector')
        return cls.from_json(doc, quote(str(path)))


def resolve(path):
    """
    Return the file an ``adaptive.learned.file`` value names: 'default' is the packaged one.

    Parameters
    ----------
    path : str
        'default' or a path.

    Returns
    -------
    str
        The file's path.

    """
    return config_path(DEFAULT_FILE) if path == 'default' else os.path.expanduser(path)


_cache = {}


def load_cached(path):
    """
    Return the FusedDetector of an ``adaptive.learned.file`` value, read once while it stands.

    Raises DetectorError with the reason when it cannot be used.

    Parameters
    ----------
    path : str
        'default' or a path.

    Returns
    -------
    FusedDetector
        The detector (the same object while the file's stamp and size stand).

    """
    full = resolve(path)
    try:
        st = os.stat(full)
        key = (full, st.st_mtime_ns, st.st_size)
    except OSError as e:
        raise DetectorError(f'cannot read detector {quote(full)}: {quote(str(e))}') from None
    if key not in _cache:
        _cache.clear()                   # one file in use at a time
        _cache[key] = FusedDetector.load(full)
    return _cache[key]
