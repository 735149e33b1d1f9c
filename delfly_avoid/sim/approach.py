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

"""Simulated approach sequences by zooming into an image (paper section 2.2)."""

import cv2
import numpy as np


def zoom_approach(image, frames=90, width=160, height=120, start_fraction=2000 / 3072,
                  end_size=None):
    """
    Return gray frames zooming linearly from a wide view into the image centre.

    As in the paper: the captured area starts at ``start_fraction`` of the image width
    (2000 of 3072 pixels) and shrinks linearly to ``end_size`` (default: the virtual
    camera size, 160 x 120, when the image is large enough), resized with bicubic sampling.
    """
    img = np.asarray(image)
    ih, iw = img.shape[:2]
    w0 = min(iw * start_fraction, ih * start_fraction * width / height, iw,
             ih * width / height)
    w1 = end_size if end_size else min(width, w0 / 12.5)
    return _zoom(img, (iw / 2.0, ih / 2.0), _widths(w0, w1, frames), width, height)


def _widths(w0, w1, frames):
    """Return the captured widths shrinking linearly from w0 to w1 over the frames."""
    return [w0 + (w1 - w0) * k / max(frames - 1, 1) for k in range(frames)]


def _zoom(img, centre, widths, width, height):
    """Return the camera frames (bicubic) of areas of the given widths around ``centre``."""
    cx, cy = centre
    out = []
    for cw in widths:
        ch = cw * height / width
        m = np.array([[width / cw, 0, width / 2 - cx * width / cw],
                      [0, height / ch, height / 2 - cy * height / ch]], np.float64)
        out.append(cv2.warpAffine(img, m, (width, height), flags=cv2.INTER_CUBIC,
                                  borderMode=cv2.BORDER_REFLECT))
    return out


def photo_approach(image, centre=None, frames=90, fps=30.0, width=160, height=120,
                   start_fraction=2000 / 3072, zoom=12.5, native=True):
    """
    Zoom into a photograph as the paper's sec. 2.2 does, labelled: (frames, ttc, zoom reached).

    The captured area starts at ``start_fraction`` of the image width (the paper: 2000 of
    3072 px) around ``centre`` (x, y; default the middle) and shrinks linearly over
    ``frames`` frames by ``zoom`` (the paper: to 160 px). With ``native`` it never shrinks
    below the camera's own size, ``width`` x ``height`` px of the photo, where zooming on
    only blurs (the paper's 3072 px photos end exactly there); the zoom reached is
    returned. A constant pace makes the distance proportional to the captured width, so
    the true time-to-contact of a frame is its width over the shrink per frame, / fps.
    """
    img = np.asarray(image)
    ih, iw = img.shape[:2]
    centre = centre if centre is not None else (iw / 2.0, ih / 2.0)
    w0 = min(iw * start_fraction, iw, ih * width / height)
    w1 = w0 / zoom
    if native:
        w1 = max(w1, float(width))
    w1 = min(w1, w0)
    widths = _widths(w0, w1, frames)
    shrink = (w0 - w1) / max(frames - 1, 1)
    ttc = np.array(widths) / shrink / fps if shrink > 0 else np.full(frames, np.inf)
    return _zoom(img, centre, widths, width, height), ttc, w0 / w1


def fixation_points(image, points=1, seed=0, width=160, height=120):
    """Return the centre, then ``points - 1`` seeded random points where the last view fits."""
    ih, iw = np.asarray(image).shape[:2]
    out = [(iw / 2.0, ih / 2.0)]
    rng = np.random.default_rng(seed)
    for _ in range(points - 1):
        out.append((rng.uniform(width / 2, max(width / 2, iw - width / 2)),
                    rng.uniform(height / 2, max(height / 2, ih - height / 2))))
    return out
