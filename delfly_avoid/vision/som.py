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
The texton dictionary's training (paper sec. 2.1): a Kohonen self-organising map.

* :func:`learn_som` learns n textons (w x h gray patches) with a Kohonen
  self-organising map (online, Gaussian neighbourhood on a 2-D lattice that shrinks,
  exponentially decaying learning rate, linear PCA initialisation, dead units re-seeded).
* :func:`extract_patches` draws the patches from gray images, and
  :func:`learn_dictionary` makes a :class:`~delfly_avoid.vision.textons.TextonDictionary`
  of them with the record of how it was made (``learn_textons`` is its command).

Training only: the run-time cue (:mod:`delfly_avoid.vision.textons`) never imports this.
No rclpy in this module.
"""

import datetime
import math

import numpy as np

from .images import resize_gray
from .textons import TextonDictionary


def lattice_shape(n):
    """
    Return the most square rows x cols lattice with rows * cols = n.

    Parameters
    ----------
    n : int
        The number of units.

    Returns
    -------
    tuple of int
        (rows, cols).

    """
    rows = int(math.sqrt(n))
    while n % rows:
        rows -= 1
    return rows, n // rows


def quantisation_error(patches, textons):
    """
    Return the mean Euclidean distance of each patch to its nearest texton, and the BMUs.

    Parameters
    ----------
    patches : array_like, shape (N, D)
        The patches, flattened.
    textons : array_like, shape (K, D)
        The textons.

    Returns
    -------
    qe : float
        The mean distance (gray levels) of a patch to its nearest texton.
    bmu : ndarray of int, shape (N,)
        Each patch's nearest texton.

    """
    t = np.asarray(textons, np.float64)
    x = np.asarray(patches, np.float64)
    d2 = (x ** 2).sum(1)[:, None] - 2 * x @ t.T + (t ** 2).sum(1)[None, :]
    bmu = np.argmin(d2, axis=1)
    qe = float(np.sqrt(np.maximum(d2[np.arange(len(x)), bmu], 0.0)).mean())
    return qe, bmu


def _linear_init(x, rows, cols):
    """Kohonen's linear initialisation: a grid on the plane of the first two PCs."""
    mean = x.mean(0)
    _, s, vt = np.linalg.svd(x - mean, full_matrices=False)
    sd = s / math.sqrt(max(len(x) - 1, 1))
    a = np.linspace(-1, 1, rows) if rows > 1 else np.zeros(1)
    b = np.linspace(-1, 1, cols) if cols > 1 else np.zeros(1)
    aa, bb = np.meshgrid(a, b, indexing='ij')
    units = (mean + aa.reshape(-1, 1) * sd[0] * vt[0]
             + bb.reshape(-1, 1) * sd[min(1, len(sd) - 1)] * vt[min(1, len(vt) - 1)])
    return np.clip(units, 0, 255)


def learn_som(patches, n=30, iterations=30000, seed=0, lr_start=0.5, lr_end=0.01,
              sigma_start=None, sigma_end=0.5):
    """
    Learn n textons from patches with a Kohonen self-organising map (paper sec. 2.1).

    Parameters
    ----------
    patches : ndarray, shape (m, w*h)
        Gray-level patches (0-255), one per row.
    n : int
        Textons to learn (the paper: 30), on a near-square lattice.
    iterations : int
        Training steps, one random patch each.
    seed : int
        Seed of the patch order and the initial textons.
    lr_start, lr_end : float
        Learning rate, decayed exponentially from the first to the second.
    sigma_start, sigma_end : float
        Neighbourhood width in lattice units (default start: half the lattice's larger
        side), decayed likewise.

    Returns
    -------
    textons : ndarray, shape (n, w*h)
        The learned textons (float gray levels).
    info : dict
        ``lattice`` (rows, columns), ``errors`` (quantisation error during training)
        and ``iterations``.

    """
    x = np.asarray(patches, dtype=np.float64)
    if x.ndim != 2 or len(x) < n:
        raise ValueError(f'need at least n={n} patches as rows, got {x.shape}')
    rng = np.random.default_rng(seed)
    rows, cols = lattice_shape(n)
    grid = np.stack(np.meshgrid(np.arange(rows), np.arange(cols), indexing='ij'),
                    -1).reshape(-1, 2).astype(np.float64)
    lat_d2 = ((grid[:, None, :] - grid[None, :, :]) ** 2).sum(-1)
    units = _linear_init(x, rows, cols)
    qe_init, _ = quantisation_error(x, units)
    sigma_start = sigma_start or max(rows, cols) / 2.0
    order = rng.integers(0, len(x), size=iterations)
    frac = np.arange(iterations) / max(iterations - 1, 1)
    lrs = lr_start * (lr_end / lr_start) ** frac
    sigmas = sigma_start * (sigma_end / sigma_start) ** frac
    unit_sq = (units ** 2).sum(1)
    for t in range(iterations):          # online SOM: one sample per step
        v = x[order[t]]
        bmu = int(np.argmin(unit_sq - 2 * units @ v))
        hn = lrs[t] * np.exp(-lat_d2[bmu] / (2 * sigmas[t] ** 2))
        units += hn[:, None] * (v - units)
        unit_sq = (units ** 2).sum(1)
    # Re-seed dead units (no patch maps to them) at the worst-quantised patches, then refine
    # with a neighbourhood-free pass so the map stays ordered and every unit is used.
    reseeded = 0
    for _ in range(5):
        _, bmu = quantisation_error(x, units)
        dead = np.setdiff1d(np.arange(n), np.unique(bmu))
        if len(dead) == 0:
            break
        d = ((x - units[bmu]) ** 2).sum(1)
        worst = np.argsort(d)[::-1][:len(dead)]
        units[dead] = x[worst]
        reseeded += len(dead)
        for _k in range(3):                 # k-means style refinement of the final map
            _, bmu = quantisation_error(x, units)
            for i in range(n):
                members = x[bmu == i]
                if len(members):
                    units[i] = members.mean(0)
    units = np.clip(np.round(units), 0, 255)
    qe_final, bmu = quantisation_error(x, units)
    info = {
        'algorithm': 'Kohonen self-organising map (online), Gaussian neighbourhood',
        'lattice': [rows, cols], 'iterations': int(iterations), 'patches': int(len(x)),
        'seed': int(seed), 'learning_rate': [lr_start, lr_end],
        'sigma': [float(sigma_start), sigma_end], 'initialisation': 'linear (PCA plane)',
        'dead_units_reseeded': int(reseeded),
        'units_used': int(len(np.unique(bmu))),
        'quantisation_error_initial': round(qe_init, 4),
        'quantisation_error_final': round(qe_final, 4),
    }
    return units, info


def extract_patches(gray_images, w=5, h=5, width=160, height=120, crops_per_image=8,
                    patches_per_crop=250, seed=0):
    """
    Draw w x h patches from random crops (4:3, random scale) resized to width x height.

    Crops span from the whole image down to width x height pixels, the scale range of the
    paper's approach sequences, so textons see both far and near views.

    Parameters
    ----------
    gray_images : iterable of ndarray
        Gray images (H, W), any size.
    w, h : int
        The patch size (px).
    width, height : int
        The size (px) each crop is resized to (the flight's frames).
    crops_per_image, patches_per_crop : int
        How many crops an image, patches a crop.
    seed : int
        The random generator's seed.

    Returns
    -------
    ndarray, shape (N, w * h)
        The patches, flattened (float).

    """
    rng = np.random.default_rng(seed)
    out = []
    for gray in gray_images:
        gray = np.asarray(gray)
        gh, gw = gray.shape
        for _ in range(crops_per_image):
            cw_max = min(gw, gh * width / height)
            cw = rng.uniform(min(width, cw_max), cw_max)
            ch = cw * height / width
            x0 = rng.uniform(0, gw - cw)
            y0 = rng.uniform(0, gh - ch)
            crop = gray[int(y0):int(y0 + ch), int(x0):int(x0 + cw)]
            img = resize_gray(crop, width, height).astype(np.float32)
            ys = rng.integers(0, height - h + 1, patches_per_crop)
            xs = rng.integers(0, width - w + 1, patches_per_crop)
            dy, dx = np.divmod(np.arange(w * h), w)
            out.append(img[ys[:, None] + dy[None, :], xs[:, None] + dx[None, :]])
    return np.concatenate(out, 0)


def learn_dictionary(gray_images, n=30, w=5, h=5, iterations=30000, seed=0, sources=None,
                     command=None):
    """
    Learn a TextonDictionary from gray images, recording how it was made.

    Parameters
    ----------
    gray_images : list of ndarray
        Gray images (uint8, H x W), the patches' source.
    n, w, h : int
        Textons, and their width and height (px; the paper: 30 of 5 x 5).
    iterations, seed : int
        Of :func:`learn_som`.
    sources, command : optional
        What the images were and the command that ran, kept in ``made_by``.

    Returns
    -------
    TextonDictionary

    """
    patches = extract_patches(gray_images, w, h, seed=seed)
    textons, info = learn_som(patches, n=n, iterations=iterations, seed=seed)
    info.update({
        'sources': list(sources or []),
        'command': command or '',
        'date': datetime.date.today().isoformat(),
        'patch_sampling': 'random 4:3 crops resized to 160x120, random 5x5 positions',
    })
    return TextonDictionary(textons, w, h, made_by=info, lattice=info['lattice'])
