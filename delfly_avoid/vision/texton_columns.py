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
The appearance per column: the texton histogram and its entropy in each column of the view.

The columns are those of the optic flow's nearness profile (equal-angle sectors of the
field of view, :func:`~delfly_avoid.vision.lens.column_of`, 0 = the left one), so that each
column's appearance can be set beside that column's flow. Each sample counts in the
column of its patch's centre. The samples are drawn apart from the TMG's
(``TextonEntropy(column_samples=...)``), so the whole frame's TMG stays the paper's; at
the paper's s = 100 the TMG's own would give a column about 20, which puts its entropy a
median 0.52 bit from every position's (docs/evaluation.md). No rclpy.
"""

import numpy as np

from .lens import column_of, FOV_HORIZONTAL_DEG


def column_histograms(xs, labels, textons, columns, width, patch_w,
                      fov_horizontal_deg=FOV_HORIZONTAL_DEG):
    """
    Return each column's texton histogram (counts) from the frame's samples.

    Parameters
    ----------
    xs : ndarray of int
        Each sample's left edge (px, the frame the textons were matched in).
    labels : ndarray of int
        Each sample's nearest texton.
    textons : int
        The dictionary's size.
    columns : int
        The columns of the view.
    width : int
        The frame's width (px).
    patch_w : int
        A texton's width (px): a sample belongs to the column of its centre.
    fov_horizontal_deg : float
        The horizontal field of view (deg).

    Returns
    -------
    ndarray of int, shape (columns, textons)
        The counts of each texton in each column (0 = the left column).

    """
    centre = np.asarray(xs, float) + (patch_w - 1) / 2
    k = column_of(centre, width, columns, fov_horizontal_deg)
    flat = np.bincount(k * textons + np.asarray(labels, np.intp).ravel(),
                       minlength=columns * textons)
    return flat.reshape(columns, textons)


def column_entropies(histograms):
    """
    Return the Shannon entropy (bit) of each row of texton counts; NaN for an empty row.

    Parameters
    ----------
    histograms : ndarray, shape (columns, textons)
        Texton counts per column (:func:`column_histograms`).

    Returns
    -------
    ndarray of float, shape (columns,)
        Each column's entropy (bit), as ``textons.entropy_bits`` gives it for one.

    """
    g = np.asarray(histograms, float)
    total = g.sum(axis=1, keepdims=True)
    with np.errstate(divide='ignore', invalid='ignore'):
        p = g / total
        terms = np.where(p > 0, -p * np.log2(np.where(p > 0, p, 1.0)), 0.0)
    h = np.maximum(0.0, terms.sum(axis=1))
    return np.where(total[:, 0] > 0, h, np.nan)
