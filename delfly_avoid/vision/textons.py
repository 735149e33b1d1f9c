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
The appearance variation cue, "TMG" (paper section 2): textons and entropy.

* :class:`TextonDictionary` is the dictionary and its JSON file (in
  :mod:`~delfly_avoid.vision.texton_dictionary`, imported here).
* :class:`TextonEntropy` turns a gray frame into the Shannon entropy (bits) of
  its texton histogram from s random samples, or from every position (s = 0).

Textons are stored as integer gray levels. With integer pixels every squared
distance is then an exact integer, so the nearest texton is exact (ties go to
the lower index, as ``numpy.argmin``) and the all-positions search can pack the
texton index into the low bits of the score.
The dictionary is learned apart, in :mod:`delfly_avoid.vision.som` (training, not
run time). No rclpy in this module.
"""

from dataclasses import dataclass
import math

import numpy as np

from .images import resize_gray
from .texton_columns import column_histograms
# the dictionary and its file live in texton_dictionary; imported from here as ever
from .texton_dictionary import (  # noqa: F401
    default_dictionary_path, DictionaryError, MAX_FILE_BYTES, TextonDictionary)
from ..base.configs import field_default
from ..base.spec import Param, path_exists_or_empty, RATE
from ..cues import AppearanceOutput


@dataclass
class TextonConfig:
    """
    The appearance cue's settings: the texton_entropy node's parameters the core uses.

    The paper's values: 13 Hz, s = 100 samples in flight, 160 x 120 frames. ``seed`` seeds
    the sample positions (-1: from the OS); ``half_samples`` the samples of each image
    half for the entropy of the halves (0 = none); ``profile_columns`` the columns of the
    appearance per column (the optic flow's columns; 0 = none) over ``fov_horizontal_deg``,
    from ``column_samples`` samples over the frame drawn apart from the TMG's (0 = the
    TMG's own, binned by column: about 20 a column at s = 100, too few; docs/evaluation.md).
    """

    rate_hz: float = 13.0          # Hz
    samples: int = 100
    image_width: int = 160         # px
    image_height: int = 120        # px
    random_seed: int = 0
    half_samples: int = 100
    profile_columns: int = 5       # columns of the appearance per column (0 = none)
    column_samples: int = 1000     # their samples over the frame (0 = the TMG's own)
    fov_horizontal_deg: float = 61.3   # deg: the lens's, for the columns' bearings


HALF_STREAM = 1          # the seed sequence of the halves' sample generator
COLUMN_STREAM = 2        # ... and of the columns'
BLOCK = 100              # patches matched in one product (labels_at)


def entropy_bits(counts):
    """
    Return the Shannon entropy of a histogram: H = -sum p log2 p, p = g / s.

    Parameters
    ----------
    counts : array_like of int
        The texton histogram g (one count per texton); s is its sum.

    Returns
    -------
    float
        H in bits; 0 for an empty histogram or a single texton.

    """
    g = np.asarray(counts, dtype=np.float64)
    s = g.sum()
    if s <= 0:
        return float('nan')
    p = g[g > 0] / s
    return float(max(0.0, -(p * np.log2(p)).sum()))


class TextonEntropy:
    """Texton histogram and entropy of gray frames (the TMG cue)."""

    def __init__(self, dictionary, samples=TextonConfig.samples, width=TextonConfig.image_width,
                 height=TextonConfig.image_height, seed=TextonConfig.random_seed,
                 columns=TextonConfig.profile_columns,
                 fov_horizontal_deg=TextonConfig.fov_horizontal_deg,
                 column_samples=TextonConfig.column_samples):
        self.dictionary = dictionary
        self.columns, self.fov_horizontal_deg = int(columns), float(fov_horizontal_deg)
        self.column_samples = int(column_samples)
        self.width, self.height = int(width), int(height)
        if self.width < dictionary.w or self.height < dictionary.h:
            raise ValueError('the frame is smaller than a texton')
        self.samples = int(samples)
        self.rng = np.random.default_rng(None if seed is None or seed < 0 else seed)
        # the halves draw from a generator of their own: TMG's samples stay as they were
        self.half_rng = np.random.default_rng(
            None if seed is None or seed < 0 else [int(seed), HALF_STREAM])
        self.column_rng = np.random.default_rng(
            None if seed is None or seed < 0 else [int(seed), COLUMN_STREAM])
        w, h = dictionary.w, dictionary.h
        self.out_h, self.out_w = self.height - h + 1, self.width - w + 1
        t = dictionary.textons.astype(np.float64)
        # score_i(a) = ||b_i||^2 - 2 a.b_i  (= ||a - b_i||^2 - ||a||^2): exact integers
        self._a = np.ascontiguousarray(
            np.concatenate([-2.0 * t, (t ** 2).sum(1)[:, None]], 1).astype(np.float32))
        dy, dx = np.divmod(np.arange(w * h), w)
        self._offsets = (dy * self.width + dx).astype(np.intp)
        self._cols = None
        self._bits = max(1, int(math.ceil(math.log2(dictionary.n))))
        max_abs = 3 * 255 ** 2 * w * h            # bound of |score|
        self._key_dtype = np.int32 if (max_abs << self._bits) < 2 ** 31 else np.int64
        self._idx = np.arange(dictionary.n, dtype=self._key_dtype)[:, None]

    @property
    def positions(self):
        """Return the number of patch positions, (W - w + 1)(H - h + 1)."""
        return self.out_h * self.out_w

    def prepare(self, gray):
        """
        Resize a uint8 gray frame to W x H; return it as float32.

        Parameters
        ----------
        gray : ndarray of uint8
            A gray frame, any size.

        Returns
        -------
        ndarray of float32, shape (H, W)
            The frame at the entropy's size.

        """
        g = resize_gray(np.asarray(gray), self.width, self.height)
        return g.astype(np.float32)

    def labels_all(self, img):
        """
        Return the nearest-texton index at every position, shape (H-h+1, W-w+1).

        Parameters
        ----------
        img : ndarray of float32, shape (H, W)
            A :meth:`prepare`'d frame.

        Returns
        -------
        ndarray of int, shape (H - h + 1, W - w + 1)
            The nearest texton of the patch at each top-left corner.

        """
        n, (w, h) = self.dictionary.n, (self.dictionary.w, self.dictionary.h)
        oh, ow, npos = self.out_h, self.out_w, self.positions
        if self._cols is None:
            self._cols = np.ones((w * h + 1, oh, ow), np.float32)
            self._scores = np.empty((n, npos), np.float32)
            self._keys = np.empty((n, npos), self._key_dtype)
        cols = self._cols
        for k in range(w * h):           # im2col: one shifted copy per texton pixel
            dy, dx = divmod(k, w)
            cols[k] = img[dy:dy + oh, dx:dx + ow]
        np.matmul(self._a, cols.reshape(w * h + 1, npos), out=self._scores)
        keys = self._keys
        np.copyto(keys, self._scores, casting='unsafe')   # exact: integer-valued floats
        np.left_shift(keys, self._bits, out=keys)   # pack the index into the low bits
        np.add(keys, self._idx, out=keys)
        return (keys.min(axis=0) & ((1 << self._bits) - 1)).reshape(oh, ow)

    def labels_at(self, img, ys, xs):
        """
        Return the nearest-texton index of the patches whose top-left corners are given.

        Parameters
        ----------
        img : ndarray of float32, shape (H, W)
            A :meth:`prepare`'d frame.
        ys, xs : ndarray of int
            The patches' top-left corners (px).

        Returns
        -------
        ndarray of int
            The nearest texton of each patch.

        """
        flat = img.reshape(-1)
        base = np.asarray(ys, np.intp) * self.width + np.asarray(xs, np.intp)
        patches = flat[base[:, None] + self._offsets[None, :]]
        weights, bias = self._a[:, :-1].T, self._a[:, -1]
        # a product of BLOCK patches at a time: OpenBLAS runs a larger one on threads of
        # its own that then spin for a while (1000 patches at 13 Hz kept one busy: 100 %
        # of a core); the scores are exact integers, so the labels are the same
        labels = np.empty(len(base), np.intp)
        for k in range(0, len(base), BLOCK):
            scores = patches[k:k + BLOCK] @ weights + bias
            labels[k:k + BLOCK] = np.argmin(scores, axis=1)
        return labels

    def sample_positions(self, s):
        """
        Draw s uniformly random top-left corners (with replacement).

        Parameters
        ----------
        s : int
            The number of samples.

        Returns
        -------
        ys, xs : ndarray of int
            The top-left corners (px).

        """
        k = self.rng.integers(0, self.positions, size=s)
        return np.divmod(k, self.out_w)

    def histogram(self, gray, samples=None, prepared=None):
        """
        Return the texton histogram g of a frame (s samples, or all positions if 0).

        Parameters
        ----------
        gray : ndarray of uint8
            A gray frame.
        samples : int, optional
            Random samples (default: the entropy's own; 0 = every position).
        prepared : ndarray of float32, optional
            The frame already :meth:`prepare`'d.

        Returns
        -------
        ndarray, shape (n,)
            The texton histogram g (probabilities, summing to 1).

        """
        img = self.prepare(gray) if prepared is None else prepared
        _xs, labels = self._sampled(img, self.samples if samples is None else int(samples))
        return np.bincount(labels, minlength=self.dictionary.n)

    def _sampled(self, img, s):
        """Return the left edges (px) and nearest textons of s random samples (0: all)."""
        if s == 0:
            labels = self.labels_all(img)
            return np.broadcast_to(np.arange(self.out_w), labels.shape).ravel(), labels.ravel()
        ys, xs = self.sample_positions(s)
        return xs, self.labels_at(img, ys, xs)

    def entropy(self, gray, samples=None):
        """
        Return the appearance variation (TMG) of a frame: its texton-histogram entropy.

        Parameters
        ----------
        gray : ndarray
            The frame (uint8 gray, any size: resized to width x height first).
        samples : int, optional
            Random 5 x 5 samples (default: this engine's; 0 = every position).

        Returns
        -------
        float
            The entropy in bits, from 0 (one texton everywhere) to log2(n).

        """
        return entropy_bits(self.histogram(gray, samples))

    def half_entropies(self, gray, samples):
        """
        Return the texton-histogram entropy (bits) of the frame's left and right halves.

        ``samples`` random patches in each half (a patch is in the half of its centre),
        drawn from a generator of their own, so that the whole frame's TMG is the same
        with or without the halves. A surface that fills one side of the view close up
        has little appearance variation on that side, whatever the other side shows.

        Parameters
        ----------
        gray : ndarray
            The frame (uint8 gray, resized to width x height first).
        samples : int
            Random patches in each half.

        Returns
        -------
        tuple of float
            The entropy (bit) of the left and of the right half.

        """
        return self._halves(self.prepare(gray), samples)

    def _halves(self, img, samples):
        s, half = int(samples), (self.width - self.dictionary.w) // 2 + 1
        out = []
        for lo, hi in ((0, half), (half, self.out_w)):
            ys = self.half_rng.integers(0, self.out_h, size=s)
            xs = self.half_rng.integers(lo, hi, size=s)
            labels = self.labels_at(img, ys, xs)
            out.append(entropy_bits(np.bincount(labels, minlength=self.dictionary.n)))
        return tuple(out)

    def appearance(self, gray, half_samples=0):
        """
        Return a frame's TMG and, with ``half_samples``, its halves', resizing it once.

        The same numbers as :meth:`entropy` and :meth:`half_entropies` called one after
        the other (each draws from a generator of its own). With ``columns`` > 0 the texton
        counts per column are left in ``column_counts`` (columns x textons): of
        ``column_samples`` drawn from a generator of their own, or of the TMG's samples.

        Parameters
        ----------
        gray : ndarray of uint8
            A gray frame.
        half_samples : int
            Random samples in each image half (0 = no halves).

        Returns
        -------
        tuple
            (entropy in bits, (left, right) in bits or None without side samples).

        """
        img = self.prepare(gray)
        xs, labels = self._sampled(img, self.samples)
        h = entropy_bits(np.bincount(labels, minlength=self.dictionary.n))
        self.column_counts = self._columns(img, xs, labels) if self.columns > 0 else None
        return h, (self._halves(img, half_samples) if half_samples > 0 else None)

    def _columns(self, img, xs, labels):
        """Return the texton counts per column: of column_samples of their own, or these."""
        if self.column_samples > 0:
            k = self.column_rng.integers(0, self.positions, size=self.column_samples)
            ys, xs = np.divmod(k, self.out_w)
            labels = self.labels_at(img, ys, xs)
        return column_histograms(xs, labels, self.dictionary.n, self.columns, self.width,
                                 self.dictionary.w, self.fov_horizontal_deg)

    def output(self, gray, half_samples=0):
        """
        Return a frame's appearance as the cue table reads it (:class:`cues.AppearanceOutput`).

        What the texton_entropy node publishes and the in-process engine decides on, one
        call for both: :meth:`appearance`, with the samples and the dictionary's size.

        Parameters
        ----------
        gray : ndarray of uint8
            A gray frame.
        half_samples : int
            Random samples in each image half (0 = no halves).

        Returns
        -------
        cues.AppearanceOutput
            The frame's cue values.

        """
        h, halves = self.appearance(gray, half_samples)
        return AppearanceOutput(gray, h, halves, self.samples, half_samples,
                                math.log2(self.dictionary.n), self.column_counts,
                                self.fov_horizontal_deg)


def _default(name):
    return field_default(TextonConfig, name)


# texton_entropy's parameters (delfly_avoid.base.params indexes them)
PARAMS = (
    Param('rate_hz', _default('rate_hz'), 'Processing rate of the appearance cue (paper: 13 '
          'Hz); the newest frame is used, older ones are dropped.', **RATE),
    Param('samples', _default('samples'), 'Number of random 5x5 samples per frame (paper: '
          '100 in flight); 0 = every position, (W-w+1)(H-h+1).', lo=0, hi=1000000),
    Param('dictionary', '', 'Path of a texton dictionary file (JSON); empty = the packaged '
          'default. A bad file is refused and the old dictionary stays.',
          check=path_exists_or_empty),
    Param('image_width', _default('image_width'), 'Width W the frame is resized to before '
          'sampling (paper: 160).', lo=8, hi=4096, unit='px'),
    Param('image_height', _default('image_height'), 'Height H the frame is resized to before '
          'sampling (paper: 120).', lo=8, hi=4096, unit='px'),
    Param('random_seed', _default('random_seed'), 'Seed of the sample-position generator; '
          '-1 = seeded from the OS.', lo=-1, hi=2 ** 31 - 1),
    Param('half_samples', _default('half_samples'), 'Random 5x5 samples in each image half '
          'for the entropy of the halves (appearance/halves, for the adaptive controller), '
          "drawn apart from the TMG's own samples; 0 = no halves.", lo=0, hi=100000,
          old='side_samples'),
    Param('profile_columns', _default('profile_columns'), 'Columns of the appearance per '
          "column (appearance/columns: each column's TMG from the frame's own samples, the "
          "optic flow's columns); 0 = none.", lo=0, hi=64),
    Param('column_samples', _default('column_samples'), 'Random 5x5 samples over the frame '
          "for the appearance per column, drawn apart from the TMG's own (200 a column of "
          "five: 0.08 bit from every position's column TMG, 0.8 ms); 0 = the TMG's own "
          'samples binned by column (20 a column at samples 100: 0.52 bit).', lo=0,
          hi=100000),
    Param('fov_horizontal_deg', _default('fov_horizontal_deg'), "The camera's horizontal "
          "field of view, for the columns' bearings (the DelFly's: 61.3).", lo=1.0, hi=179.0,
          unit='deg'),
)
