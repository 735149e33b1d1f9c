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
The flow teaches the appearance, in flight: each column's nearness from its texton histogram.

A linear regressor, shared by the columns (one room, one map from texture to distance),
from a column's appearance features (its texton histogram as proportions, its entropy and
a constant) to that column's nearness, 1 / tau (1/s), trained online by recursive least
squares with forgetting on the optic flow's own column nearness, never on the truth.
After Ho et al. (2016), van Hecke et al. (2018) and de Croon et al. (2021): the flow is
the teacher, and only where it is to be trusted: straight flight (|yaw rate| below
``max_yaw_rate``, rad/s), a column with at least ``min_vectors`` flow vectors, a finite
tau. A receding column teaches nearness 0; nearness is capped at ``max_nearness``.

:meth:`ColumnLearner.predict` gives each column's nearness and its confidence, from the
learner's running residual (the exponentially weighted mean squared error of its
predictions before each update, 1/s squared): confidence = 1 / (1 + residual / scale**2)
once it has learned ``min_samples``, 0 before. No rclpy.
"""

import math

import numpy as np

from .texton_columns import column_entropies


class ColumnLearner:
    """
    Recursive least squares from a column's appearance to its nearness (1/s), online.

    Parameters
    ----------
    textons : int
        The dictionary's size (the histogram's bins).
    forgetting : float
        RLS forgetting factor in (0, 1]: the weight of the past per update.
    ridge : float
        The prior's spread: P starts as identity / ridge (a larger ridge, a slower start).
    max_yaw_rate : float
        The flow teaches only while |yaw rate| is below this (rad/s).
    min_vectors : int
        ... and a column has at least this many flow vectors.
    max_nearness : float
        Nearness is capped at this (1/s).
    min_samples : int
        The confidence is 0 until the learner has had this many samples.
    scale : float
        The nearness (1/s) whose squared error halves the confidence.

    """

    def __init__(self, textons, forgetting=0.999, ridge=1.0, max_yaw_rate=0.2,
                 min_vectors=5, max_nearness=4.0, min_samples=50, scale=0.25):
        self.dim = int(textons) + 2                    # proportions, entropy, constant
        self.forgetting, self.ridge = float(forgetting), float(ridge)
        self.max_yaw_rate, self.min_vectors = float(max_yaw_rate), int(min_vectors)
        self.max_nearness, self.min_samples = float(max_nearness), int(min_samples)
        self.scale = float(scale)
        self.reset()

    def reset(self):
        """Forget what was learned (a new room, a new dictionary)."""
        self.w = np.zeros(self.dim)
        self.P = np.eye(self.dim) / self.ridge
        self.samples, self.residual = 0, math.nan

    def features(self, counts):
        """
        Return each column's features: texton proportions, entropy (bit / 8), 1.

        Parameters
        ----------
        counts : ndarray, shape (columns, textons)
            Texton counts per column (``TextonEntropy.column_counts``).

        Returns
        -------
        ndarray, shape (columns, textons + 2)
            The features (a column with no samples: NaN).

        """
        c = np.asarray(counts, float)
        total = c.sum(axis=1, keepdims=True)
        with np.errstate(invalid='ignore', divide='ignore'):
            p = c / total
        h = column_entropies(c)[:, None] / 8.0
        return np.hstack([p, h, np.ones_like(h)])

    def targets(self, taus, vectors, yaw_rate):
        """
        Return the flow's nearness per column (1/s) where it teaches, NaN where it does not.

        Parameters
        ----------
        taus : ndarray, shape (columns,)
            The flow's column time-to-impact (s; negative = receding, NaN = none), in the
            appearance's column order.
        vectors : ndarray, shape (columns,)
            The flow vectors in each column.
        yaw_rate : float
            The flow's yaw rate (rad/s).

        Returns
        -------
        ndarray, shape (columns,)
            1 / tau capped at ``max_nearness``, 0 receding, NaN untrusted.

        """
        taus = np.asarray(taus, float)
        out = np.full(len(taus), np.nan)
        if not (math.isfinite(yaw_rate) and abs(yaw_rate) < self.max_yaw_rate):
            return out
        ok = np.isfinite(taus) & (np.asarray(vectors, float) >= self.min_vectors)
        with np.errstate(divide='ignore'):
            near = np.where(taus > 0, np.minimum(1.0 / taus, self.max_nearness), 0.0)
        out[ok] = near[ok]
        return out

    def learn(self, counts, taus, vectors, yaw_rate):
        """
        Update on one frame: each column the flow teaches is one RLS sample.

        Parameters
        ----------
        counts : ndarray, shape (columns, textons)
            The frame's texton counts per column.
        taus, vectors, yaw_rate
            The same frame's flow, as :meth:`targets` takes them.

        Returns
        -------
        int
            The columns learned from.

        """
        x, y = self.features(counts), self.targets(taus, vectors, yaw_rate)
        used = 0
        for xi, yi in zip(x, y):
            if not (np.all(np.isfinite(xi)) and math.isfinite(yi)):
                continue
            err = yi - float(xi @ self.w)
            self.residual = err * err if math.isnan(self.residual) else \
                0.98 * self.residual + 0.02 * err * err
            px = self.P @ xi
            gain = px / (self.forgetting + float(xi @ px))
            self.w = self.w + gain * err
            self.P = (self.P - np.outer(gain, px)) / self.forgetting
            self.samples += 1
            used += 1
        return used

    def predict(self, counts):
        """
        Return each column's nearness (1/s) from its appearance, and the confidence.

        Parameters
        ----------
        counts : ndarray, shape (columns, textons)
            Texton counts per column.

        Returns
        -------
        nearness : ndarray, shape (columns,)
            Clipped to [0, max_nearness]; NaN for a column with no samples.
        confidence : float
            In [0, 1]: 0 before ``min_samples``, then 1 / (1 + residual / scale**2).

        """
        x = self.features(counts)
        near = np.clip(x @ self.w, 0.0, self.max_nearness)
        near[~np.all(np.isfinite(x), axis=1)] = np.nan
        if self.samples < self.min_samples or math.isnan(self.residual):
            return near, 0.0
        return near, 1.0 / (1.0 + self.residual / self.scale ** 2)
