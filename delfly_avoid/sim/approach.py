# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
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
    cx, cy = iw / 2.0, ih / 2.0
    w0 = min(iw * start_fraction, ih * start_fraction * width / height * iw / iw)
    w0 = min(w0, iw, ih * width / height)
    w1 = end_size if end_size else min(width, w0 / 12.5)
    out = []
    for k in range(frames):
        cw = w0 + (w1 - w0) * k / max(frames - 1, 1)
        ch = cw * height / width
        m = np.array([[width / cw, 0, width / 2 - cx * width / cw],
                      [0, height / ch, height / 2 - cy * height / ch]], np.float64)
        out.append(cv2.warpAffine(img, m, (width, height), flags=cv2.INTER_CUBIC,
                                  borderMode=cv2.BORDER_REFLECT))
    return out
