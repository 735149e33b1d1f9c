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

The textures are albedos; what the camera sees is albedo times light: the room's lamps
(:mod:`.lighting`, computed on a coarse grid of the image and interpolated: light varies
slowly), a baseboard along the foot of every wall, lamp panels on the ceiling, the lens's
vignetting, and a camera's auto-exposure (the frame's mean at ``exposure``; None keeps
the albedos' own mean). :class:`Degradation` then adds what the DelFly's sensor and
analog link do to the image.
"""

import math

import cv2
import numpy as np

from .lighting import Lighting
from ..vision.lens import FOV_HORIZONTAL_DEG, FOV_VERTICAL_DEG, Lens

FOV_H_DEG = FOV_HORIZONTAL_DEG      # MO-S588 camera of the DelFly II (delfly_avoid.vision.lens)
FOV_V_DEG = FOV_VERTICAL_DEG
VIGNETTING = 0.45     # relative light lost in the image corners (a small, cheap lens)
LIGHT_GRID = 4        # px: the lighting is computed every LIGHT_GRID pixels
EXPOSURE = 120.0      # gray level the auto-exposure puts the frame's mean at
GAIN_RANGE = (0.5, 3.0)   # the auto-exposure's range of gains
BASEBOARD = {'height': 0.08, 'level': 70.0}     # m, gray level of its albedo


class Camera:
    """Render gray frames of a Room from a pose (x, y, z, yaw)."""

    def __init__(self, room, width=160, height=120, fov_h_deg=FOV_H_DEG, fov_v_deg=FOV_V_DEG,
                 vignetting=VIGNETTING, lighting=None, exposure=EXPOSURE, lens=None):
        self.room, self.width, self.height = room, int(width), int(height)
        if lens is None:      # the pinhole of the fields of view given
            lens = Lens(fov_h_deg, self.width, self.height, 'pinhole', fov_v_deg)
        elif (lens.width, lens.height) != (self.width, self.height):
            raise ValueError('the lens is for another image size')
        self.lens = lens
        self.fx, self.fy = lens.fx, lens.fy
        if not lens.distorted:
            # a pinhole: a ray's horizontal direction depends on its column only
            self.u = (np.arange(width) + 0.5 - width / 2) / self.fx          # right +
            self.v = (np.arange(height) + 0.5 - height / 2) / self.fy        # down +
            self._U, self._V = self.u[None, :], self.v[:, None]
            self._px_scale = self.fx
            corner = self.u[0] ** 2 + self.v[0] ** 2
            r2 = self._U ** 2 + self._V ** 2
        else:
            # a distorted lens: every pixel has its own ray; the ray casting is per pixel
            xs, ys = np.meshgrid(np.arange(width) + 0.5, np.arange(height) + 0.5)
            self._U, self._V = lens.rays(xs, ys)
            # a texel footprint from the pixel's largest extent in normalised units
            theta = np.arctan(np.hypot(self._U, self._V))
            self._px_scale = lens.fx * np.cos(theta) ** 2
            corner = (lens.cx / lens.fx) ** 2 + (lens.cy / lens.fy) ** 2
            r2 = ((xs - lens.cx) / lens.fx) ** 2 + ((ys - lens.cy) / lens.fy) ** 2
        self.lighting = Lighting.of_room(room) if lighting is None else lighting
        self.exposure = exposure
        # the squared distance from the image centre, 1 in the corners
        self.vignette_r2 = (r2 / corner).astype(np.float32)
        self.vignette = 1.0 - np.float32(vignetting) * self.vignette_r2
        # the floor's and ceiling's footprint of a pixel grows with the obliqueness of its ray
        self._obliqueness = (np.sqrt(1 + self._U ** 2 + self._V ** 2) /
                             np.maximum(np.abs(self._V), 1e-3))
        g = LIGHT_GRID
        self._gy, self._gx = np.arange(g // 2, height, g), np.arange(g // 2, width, g)
        base = room.doc.get('baseboard', BASEBOARD)
        self.baseboard_height = float(base.get('height', 0.0))
        self.baseboard_level = np.float32(base.get('level', BASEBOARD['level']))
        segs = room.segments
        e = segs[:, 2:] - segs[:, :2]
        self._normals = np.stack([e[:, 1], -e[:, 0]], 1) / np.maximum(
            np.hypot(e[:, 0], e[:, 1]), 1e-12)[:, None]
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
        # round(log2(footprint)) >= k where footprint >= 2 ** (k - 0.5), k = 1 .. levels - 1
        self._level_bounds = 2.0 ** (np.arange(1, self.levels) - 0.5)
        # power-of-two sizes wrap with a mask, the same numbers as the modulo
        if np.all(self._size & (self._size - 1) == 0):
            self._wrap = lambda i, size: i & (size - 1)
        else:
            self._wrap = np.mod

    def column_rays(self, x, y, yaw):
        """
        Return the horizontal ray directions (dx, dy) (forward part = 1).

        Shape (1, W) on a pinhole (a column's rays share them), (H, W) on a distorted lens.
        """
        c, s = math.cos(yaw), math.sin(yaw)
        return c + self._U * s, s - self._U * c

    def depth(self, x, y, z, yaw):
        """Return the per-pixel depth along the optical axis (m) and what is hit (0/1/2)."""
        dx, dy = self.column_rays(x, y, yaw)
        if dx.shape[0] == 1:
            t_wall, s_wall, seg = (a[None, :] for a in self.room.ray_hits(x, y, dx[0], dy[0]))
        else:
            t_wall, s_wall, seg = self._pixel_hits(x, y, yaw, dx, dy)
        v = self._V
        with np.errstate(divide='ignore'):
            t_floor = np.where(v > 0, z / v, np.inf)
            t_ceil = np.where(v < 0, (self.room.height - z) / -v, np.inf)
        t_fc = np.minimum(t_floor, t_ceil)
        wall = t_wall <= t_fc
        depth = np.where(wall, t_wall, t_fc)
        what = np.where(wall, 0, np.where(t_floor <= t_ceil, 1, 2))
        return depth, what, (dx, dy, s_wall, seg)

    def _pixel_hits(self, x, y, yaw, dx, dy):
        """
        Return every pixel's wall hit (t, s, wall) on a distorted lens, as ray_hits would.

        A ray's wall depends only on its horizontal direction, the ray's ``u``, and changes
        only where a wall's end comes into line: the nearest wall is found once between each
        two ends in view (rays along the midpoints), then each pixel's hit is that wall's
        line at its own ``u``. The same walls as ray casting every pixel (a test), unless two
        walls cross, at about a twentieth of its cost in a room of 36 walls.
        """
        room, U = self.room, self._U
        c, s = math.cos(yaw), math.sin(yaw)
        ends = room.segments.reshape(-1, 2) - (x, y)
        fwd = ends @ (c, s)
        right = ends @ (s, -c)
        lo, hi = float(U.min()), float(U.max())
        with np.errstate(divide='ignore', invalid='ignore'):
            u_end = right / fwd
        u_end = u_end[(fwd > 1e-9) & (u_end > lo) & (u_end < hi)]
        breaks = np.unique(np.concatenate([[lo, hi], u_end]))
        mids = (breaks[:-1] + breaks[1:]) / 2
        t_mid, _, k = room.ray_hits(x, y, c + mids * s, s - mids * c)
        k = np.where(np.isfinite(t_mid), k, -1)
        seg = k[np.clip(np.searchsorted(breaks, U, side='right') - 1, 0, len(mids) - 1)]
        hit = seg >= 0
        seg = np.where(hit, seg, 0)
        a = room.segments[seg, :2]
        e = room.segments[seg, 2:] - a
        rx, ry = a[..., 0] - x, a[..., 1] - y
        with np.errstate(divide='ignore', invalid='ignore'):
            den = dx * e[..., 1] - dy * e[..., 0]
            t = (rx * e[..., 1] - ry * e[..., 0]) / den
            w = np.clip((rx * dy - ry * dx) / den, 0.0, 1.0)
        ok = hit & (np.abs(den) > 1e-12) & (t > 1e-9)
        t = np.where(ok, t, np.inf)
        return t, np.where(ok, w * np.hypot(e[..., 0], e[..., 1]), 0.0), seg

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
        albedo, depth, what, (dx, dy, seg) = self.albedo(x, y, z, yaw)
        light = self.light(x, y, z, depth, what, dx, dy, seg) * self.vignette
        out = albedo * light
        mean = max(float(out.mean()), 1e-6)
        gain = (1.0 / max(float(light.mean()), 1e-6) if self.exposure is None else
                np.clip(self.exposure / mean, *GAIN_RANGE))
        out *= np.float32(gain)
        if len(self.lighting.lamps):
            rows, cols = np.nonzero(what == 2)              # the ceiling's pixels only
            d = depth[rows, cols]
            r = rows if dx.shape[0] > 1 else 0
            on = self.lighting.panels(x + d * dx[r, cols], y + d * dy[r, cols])
            out[rows[on], cols[on]] = 255.0
        return np.minimum(out, 255.0, out=out)

    def light(self, x, y, z, depth, what, dx, dy, seg):
        """Return the lamps' irradiance of the pixels, computed on a coarse grid."""
        lighting = self.lighting
        if not len(lighting.lamps):
            return np.ones(depth.shape, np.float32)
        gy, gx = self._gy, self._gx
        d = depth[np.ix_(gy, gx)]
        d = np.where(np.isfinite(d), d, 1e3)
        w = what[np.ix_(gy, gx)]

        def grid(a):                       # a (1, W), (H, 1) or (H, W) array on the grid
            return a[np.ix_(gy if a.shape[0] > 1 else [0], gx if a.shape[1] > 1 else [0])]
        px = x + d * grid(dx)
        py = y + d * grid(dy)
        pz = z - grid(self._V) * d
        seg = grid(seg)
        n = self._normals[seg]
        # a wall's normal faces the camera
        a = self.room.segments[seg, :2]
        flip = np.where(((x - a[..., 0]) * n[..., 0] + (y - a[..., 1]) * n[..., 1]) < 0,
                        -1.0, 1.0)
        wall = w == 0
        nx = np.where(wall, n[..., 0] * flip, 0.0)
        ny = np.where(wall, n[..., 1] * flip, 0.0)
        nz = np.where(wall, 0.0, np.where(w == 1, 1.0, -1.0))
        e = lighting.irradiance(px, py, pz, nx, ny, nz)
        return cv2.resize(e, (self.width, self.height), interpolation=cv2.INTER_LINEAR)

    def albedo(self, x, y, z, yaw):
        """Return the textures' gray level of every pixel, the depth, what is hit and rays."""
        depth, what, (dx, dy, s_wall, seg) = self.depth(x, y, z, yaw)
        room = self.room
        wall = what == 0
        fin = np.where(np.isfinite(depth), depth, 1e3)
        z_hit = z - self._V * fin
        # texture coordinates in metres on each surface
        tu = np.where(wall, s_wall, x + fin * dx)
        tv = np.where(wall, room.height - z_hit, y + fin * dy)
        sid = np.where(wall, room.surface_of[seg],
                       np.where(what == 1, room.floor, room.ceiling))
        scale = self._scale[sid]
        # footprint of one pixel (m), with obliqueness for floor and ceiling
        obl = np.where(wall, 1.0, self._obliqueness)
        footprint = fin / self._px_scale * obl * self._size[sid, 0] / scale
        # the mip level round(log2(footprint)), clipped to the levels there are
        level = np.searchsorted(self._level_bounds, footprint.ravel(), side='right')
        flat = sid.ravel() * self.levels + level
        size = self._size.ravel()[flat].reshape(sid.shape)
        off = self._off.ravel()[flat].reshape(sid.shape)
        fu = tu / scale * size - 0.5
        fv = tv / scale * size - 0.5
        u0, v0 = np.floor(fu), np.floor(fv)
        wu, wv = (fu - u0).astype(np.float32), (fv - v0).astype(np.float32)
        u0, v0 = self._wrap(u0.astype(np.intp), size), self._wrap(v0.astype(np.intp), size)
        u1, v1 = self._wrap(u0 + 1, size), self._wrap(v0 + 1, size)
        row0, row1 = off + v0 * size, off + v1 * size
        tex = self._tex
        top = tex[row0 + u0] * (1 - wu) + tex[row0 + u1] * wu
        bot = tex[row1 + u0] * (1 - wu) + tex[row1 + u1] * wu
        img = top * (1 - wv) + bot * wv
        if self.baseboard_height > 0:
            img[wall & (z_hit < self.baseboard_height)] = self.baseboard_level
        return img, depth, what, (dx, dy, seg)


class Degradation:
    """
    DelFly image degradations (paper fig. 2), with one strength knob (0 = clean).

    * line-by-line deformation: rows are read out one after another while the wings beat,
      so each row is shifted sideways by the body oscillation at its read-out time,
    * the small sensor's limited dynamic range (contrast pulled toward the frame's mean),
    * blur (optics and the analog link's bandwidth, more along the lines), brightness
      flicker, sensor noise, and the analog link's line noise (a gray offset per row;
      off by default: it breaks the optic-flow halves' side choice, docs/simulator.md),
    * JPEG compression of the grabbed frame (``jpeg_quality``, 0 = none).

    Every effect grows with ``strength`` (JPEG: applied when strength > 0).
    """

    def __init__(self, strength=1.0, seed=0, flap_hz=12.0, frame_rate=30.0,
                 shift_px=2.5, noise_sd=8.0, blur_sigma=0.7, flicker=0.05,
                 contrast_loss=0.85, line_blur=1.0, row_noise_sd=0.0, jpeg_quality=60):
        self.strength = float(strength)
        self.rng = np.random.default_rng(seed)
        self.flap_hz, self.frame_rate = flap_hz, frame_rate
        self.shift_px, self.noise_sd = shift_px, noise_sd
        self.blur_sigma, self.flicker = blur_sigma, flicker
        self.contrast_loss, self.line_blur = float(contrast_loss), float(line_blur)
        self.row_noise_sd, self.jpeg_quality = float(row_noise_sd), int(jpeg_quality)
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
        c = min(k * self.contrast_loss, 0.9)
        if c > 0:
            mean = np.float32(out.mean())
            out = mean + (out - mean) * np.float32(1.0 - c)
        sx, sy = self.blur_sigma * k + self.line_blur * k, self.blur_sigma * k
        if max(sx, sy) > 0.05:
            out = cv2.GaussianBlur(out, (0, 0), sigmaX=max(sx, 0.05), sigmaY=max(sy, 0.05))
        out = out * (1 + k * self.flicker * self.rng.standard_normal())
        out += self.rng.normal(0, k * self.noise_sd, out.shape).astype(np.float32)
        if self.row_noise_sd > 0:
            out += self.rng.normal(0, k * self.row_noise_sd, (h, 1)).astype(np.float32)
        out = np.clip(np.round(out), 0, 255).astype(np.uint8)
        if self.jpeg_quality > 0:
            ok, buf = cv2.imencode('.jpg', out, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
            out = cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
        return out
