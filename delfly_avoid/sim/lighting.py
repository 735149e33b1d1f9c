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
Indoor illumination: ceiling lights over a room, as a factor on each surface's albedo.

A real painted wall is never uniform to a camera: the light of a few ceiling lamps falls
off with distance and with the angle of incidence, so brightness varies across every
wall, from floor to ceiling and from a lamp to the corners. :class:`Lighting` gives the
irradiance of the surface points a camera sees, relative to a surface 1 m under a lamp
(ambient plus Lambertian point lamps, inverse-square), and marks the lamps themselves
(bright panels on the ceiling). Vectorised over the pixels, one pass per lamp.

A room file may say where its lamps are::

    "lighting": {"lamps": [[2.0, 2.5], [4.0, 2.5]], "ambient": 0.3, "panel": 0.3}

without it the lamps stand on a grid about ``spacing`` m apart over the room's floor plan;
``"lighting": {"lamps": []}`` lights the room evenly (ambient only).
"""

import math

import numpy as np


AMBIENT, PANEL, SPACING = 0.35, 0.3, 2.5    # relative; m; m


class Lighting:
    """Irradiance (relative) of surface points from ceiling lamps and ambient light."""

    def __init__(self, lamps, height, ambient=AMBIENT, panel=PANEL):
        self.lamps = np.asarray(lamps, np.float64).reshape(-1, 2)
        self.height = float(height)
        self.ambient = float(ambient)
        self.panel = float(panel)           # m: side of a lamp's bright panel
        self.z = self.height - 0.02          # the emitting surface, just under the ceiling
        # a lamp 1 m above a floor point: the reference irradiance (factor 1)
        self._ref = self.ambient + 1.0

    @classmethod
    def of_room(cls, room):
        """Return the lighting a room file asks for (a lamp grid by default)."""
        spec = room.doc.get('lighting', {})
        lamps = spec.get('lamps')
        if lamps is None:
            lamps = lamp_grid(room.segments, float(spec.get('spacing', SPACING)))
        return cls(lamps, room.height, float(spec.get('ambient', AMBIENT)),
                   float(spec.get('panel', PANEL)))

    def irradiance(self, px, py, pz, nx, ny, nz):
        """
        Return the irradiance of surface points (relative: 1 = 1 m under a lamp).

        Parameters
        ----------
        px, py, pz : ndarray
            The points (m, room frame).
        nx, ny, nz : ndarray
            Their unit normals, facing the camera (broadcast against the points).

        Returns
        -------
        ndarray, float32
            ambient + sum over lamps of max(0, cos incidence) / r^2, over the reference.

        """
        e = np.full(np.broadcast(px, py, pz).shape, self.ambient, np.float32)
        for lx, ly in self.lamps:
            dx, dy, dz = lx - px, ly - py, self.z - pz
            r2 = np.maximum(dx * dx + dy * dy + dz * dz, 0.04)
            # the lamp emits downwards (cos of its own angle) onto the surface (cos)
            cos_s = (dx * nx + dy * ny + dz * nz) / np.sqrt(r2)
            cos_l = np.maximum(dz, 0.0) / np.sqrt(r2)
            e += (np.maximum(cos_s, 0.0) * cos_l / r2).astype(np.float32)
        return e / np.float32(self._ref)

    def panels(self, px, py):
        """Return True where a ceiling point (px, py) lies on a lamp's bright panel."""
        on = np.zeros(np.broadcast(px, py).shape, bool)
        h = self.panel / 2
        for lx, ly in self.lamps:
            on |= (np.abs(px - lx) < h) & (np.abs(py - ly) < h)
        return on


def lamp_grid(segments, spacing=SPACING):
    """Return lamp positions on a grid about ``spacing`` m apart over the walls' bounds."""
    segments = np.asarray(segments, np.float64).reshape(-1, 4)
    if not len(segments):
        return np.zeros((0, 2))
    xs, ys = segments[:, [0, 2]], segments[:, [1, 3]]
    out = []
    spans = [(float(xs.min()), float(xs.max())), (float(ys.min()), float(ys.max()))]
    if min(hi - lo for lo, hi in spans) < 1.0:    # one wall, no room: no lamps
        return np.zeros((0, 2))
    axes = []
    for lo, hi in spans:
        n = max(1, int(math.floor((hi - lo) / spacing + 0.5)))
        axes.append(lo + (np.arange(n) + 0.5) * (hi - lo) / n)
    for x in axes[0]:
        for y in axes[1]:
            out.append((x, y))
    return np.array(out)
