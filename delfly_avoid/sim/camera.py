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
Forward-looking pinhole camera rendered by vectorised ray casting, and DelFly degradations.

The horizontal direction of a ray depends only on the image column, so walls are
intersected once per column (W x walls); every pixel of a column then hits that wall,
the floor or the ceiling. Textures are sampled bilinearly from a mip-map level chosen by
the pixel footprint, so distant walls do not alias. The ray parameter is the depth along
the optical axis, so the wall hit of a column is exactly the depth of its pixels.
"""

import math

import cv2
import numpy as np

FOV_H_DEG = 61.3      # MO-S588 camera of the DelFly II (paper sec. 4)
FOV_V_DEG = 46.0


class Camera:
    """Render gray frames of a Room from a pose (x, y, z, yaw)."""

    def __init__(self, room, width=160, height=120, fov_h_deg=FOV_H_DEG, fov_v_deg=FOV_V_DEG):
        self.room, self.width, self.height = room, int(width), int(height)
        self.fx = (width / 2) / math.tan(math.radians(fov_h_deg) / 2)
        self.fy = (height / 2) / math.tan(math.radians(fov_v_deg) / 2)
        self.u = (np.arange(width) + 0.5 - width / 2) / self.fx          # right +
        self.v = (np.arange(height) + 0.5 - height / 2) / self.fy        # down +
        self._build_mipmaps()

    def _build_mipmaps(self):
        flat, offsets, sizes = [], [], []
        pos = 0
        for s in self.room.surfaces:
            img = s.image.astype(np.float32)
            offs, szs = [], []
            while True:
                offs.append(pos)
                szs.append(img.shape[0])
                flat.append(img.ravel())
                pos += img.size
                if img.shape[0] <= 4:
                    break
                img = cv2.pyrDown(img)
            offsets.append(offs)
            sizes.append(szs)
        self.levels = min(len(o) for o in offsets)
        self._tex = np.concatenate(flat)
        self._off = np.array([o[:self.levels] for o in offsets], np.intp)
        self._size = np.array([z[:self.levels] for z in sizes], np.intp)
        self._scale = np.array([s.scale for s in self.room.surfaces])

    def column_rays(self, x, y, yaw):
        """Return the horizontal ray directions (dx, dy) of every column (forward part = 1)."""
        c, s = math.cos(yaw), math.sin(yaw)
        return c + self.u * s, s - self.u * c

    def depth(self, x, y, z, yaw):
        """Return the per-pixel depth along the optical axis (m) and what is hit (0/1/2)."""
        dx, dy = self.column_rays(x, y, yaw)
        t_wall, s_wall, seg = self.room.ray_hits(x, y, dx, dy)
        v = self.v[:, None]
        with np.errstate(divide='ignore'):
            t_floor = np.where(v > 0, z / v, np.inf)
            t_ceil = np.where(v < 0, (self.room.height - z) / -v, np.inf)
        t_fc = np.minimum(t_floor, t_ceil)
        wall = t_wall[None, :] <= t_fc
        depth = np.where(wall, t_wall[None, :], t_fc)
        what = np.where(wall, 0, np.where(t_floor <= t_ceil, 1, 2))
        return depth, what, (dx, dy, s_wall, seg)

    def render(self, x, y, z, yaw):
        """
        Return a float32 (H, W) gray image in [0, 255].

        Parameters
        ----------
        x, y, z : float
            The camera's position (m, room frame; z = height).
        yaw : float
            Its heading (rad, REP 103: counter-clockwise from +x).

        Returns
        -------
        ndarray, shape (H, W), float32
            Gray levels in [0, 255], before the DelFly degradations.

        """
        depth, what, (dx, dy, s_wall, seg) = self.depth(x, y, z, yaw)
        room = self.room
        h, w = depth.shape
        dxx = np.broadcast_to(dx[None, :], (h, w))
        dyy = np.broadcast_to(dy[None, :], (h, w))
        fin = np.where(np.isfinite(depth), depth, 1e3)
        z_hit = z - self.v[:, None] * fin
        # texture coordinates in metres on each surface
        tu = np.where(what == 0, np.broadcast_to(s_wall[None, :], (h, w)), x + fin * dxx)
        tv = np.where(what == 0, room.height - z_hit, y + fin * dyy)
        sid = np.where(what == 0, room.surface_of[np.broadcast_to(seg[None, :], (h, w))],
                       np.where(what == 1, room.floor, room.ceiling))
        scale = self._scale[sid]
        # footprint of one pixel (m), with obliqueness for floor and ceiling
        obl = np.where(what == 0, 1.0, np.sqrt(1 + self.u[None, :] ** 2 + self.v[:, None] ** 2)
                       / np.maximum(np.abs(self.v[:, None]), 1e-3))
        size0 = self._size[sid, 0]
        lod = np.log2(np.maximum(fin / self.fx * obl * size0 / scale, 1.0))
        level = np.clip(np.round(lod).astype(np.intp), 0, self.levels - 1)
        size = self._size[sid, level]
        off = self._off[sid, level]
        fu = tu / scale * size - 0.5
        fv = tv / scale * size - 0.5
        u0, v0 = np.floor(fu), np.floor(fv)
        wu, wv = (fu - u0).astype(np.float32), (fv - v0).astype(np.float32)
        u0, v0 = u0.astype(np.intp) % size, v0.astype(np.intp) % size
        u1, v1 = (u0 + 1) % size, (v0 + 1) % size
        tex = self._tex
        top = tex[off + v0 * size + u0] * (1 - wu) + tex[off + v0 * size + u1] * wu
        bot = tex[off + v1 * size + u0] * (1 - wu) + tex[off + v1 * size + u1] * wu
        return top * (1 - wv) + bot * wv


class Degradation:
    """
    DelFly image degradations (paper fig. 2), with one strength knob (0 = clean).

    * line-by-line deformation: rows are read out one after another while the wings beat,
      so each row is shifted sideways by the body oscillation at its read-out time,
    * sensor noise, blur (analog transmission), brightness flicker.
    """

    def __init__(self, strength=1.0, seed=0, flap_hz=12.0, frame_rate=30.0,
                 shift_px=2.5, noise_sd=5.0, blur_sigma=0.7, flicker=0.05):
        self.strength = float(strength)
        self.rng = np.random.default_rng(seed)
        self.flap_hz, self.frame_rate = flap_hz, frame_rate
        self.shift_px, self.noise_sd = shift_px, noise_sd
        self.blur_sigma, self.flicker = blur_sigma, flicker
        self.phase = self.rng.uniform(0, 2 * math.pi)

    def apply(self, img, t):
        """
        Degrade a float or uint8 frame taken at time t (s); return uint8.

        Parameters
        ----------
        img : ndarray, shape (H, W)
            The rendered frame (float or uint8 gray levels).
        t : float
            Its time (s): the flapping phase of the read-out deformation.

        Returns
        -------
        ndarray, shape (H, W), uint8

        """
        k = self.strength
        img = np.asarray(img, np.float32)
        if k <= 0:
            return np.clip(np.round(img), 0, 255).astype(np.uint8)
        h, w = img.shape
        rows = np.arange(h, dtype=np.float32)
        t_row = t + rows / (h * self.frame_rate)          # read-out time of each row
        amp = k * self.shift_px * (0.7 + 0.6 * self.rng.random())
        shift = amp * np.sin(2 * math.pi * self.flap_hz * t_row + self.phase)
        map_x = (np.arange(w, dtype=np.float32)[None, :] - shift[:, None]).astype(np.float32)
        map_y = np.broadcast_to(rows[:, None], (h, w)).astype(np.float32)
        out = cv2.remap(img, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        if self.blur_sigma * k > 0.05:
            out = cv2.GaussianBlur(out, (0, 0), self.blur_sigma * k)
        out = out * (1 + k * self.flicker * self.rng.standard_normal())
        out += self.rng.normal(0, k * self.noise_sd, out.shape).astype(np.float32)
        return np.clip(np.round(out), 0, 255).astype(np.uint8)
