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
Procedural gray textures (uint8), and photographs that ship inside scikit-image.

Every texture is a function ``make(kind, size, seed) -> (H, W) uint8`` so rooms
can name textures in their data files. Vectorised numpy/OpenCV only.
"""

import cv2
import numpy as np

from ..base.configs import quote


def _noise(size, seed, octaves=4, base=8, persistence=0.55):
    """Fractal value noise in [0, 1], shape (size, size)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((size, size), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        cells = base * 2 ** o
        grid = rng.random((cells + 1, cells + 1)).astype(np.float32)
        grid[-1, :], grid[:, -1] = grid[0, :], grid[:, 0]      # tiles without a seam
        out += amp * cv2.resize(grid, (size, size), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= persistence
    out /= total
    return np.clip((out - out.min()) / max(float(np.ptp(out)), 1e-6), 0, 1)


def _to_u8(x):
    return np.clip(x, 0, 255).astype(np.uint8)


def plain(size, seed, level=None, grain=6.0):
    """
    Make a painted wall as a camera sees one: never a constant.

    Uneven paint and dirt (low-frequency shading), fine grain, and the details of real
    walls, placed for a tile of 2.5 m on a 2.6 m high wall (the texture's top row is the
    ceiling): sockets near the floor, a light switch at 1.1 m, scuff marks, nail holes
    and, on some tiles, a door in its frame.
    """
    rng = np.random.default_rng(seed)
    level = 130 + (seed * 37) % 90 if level is None else level
    m = size / 2.5                                        # px per metre
    shade = (_noise(size, seed, octaves=3, base=2) - 0.5) * 40
    img = level + shade + rng.normal(0, grain, (size, size))
    img = img.astype(np.float32)

    def row(z):                 # height above the floor (m) -> row; the tile spans 0.1-2.6
        return int(np.clip(round((2.6 - max(z, 0.1)) * m), 0, size))

    def rect(x0, z0, w, h, value):
        r0, r1 = row(z0 + h), row(z0)
        c0, c1 = int(x0 * m) % size, int((x0 + w) * m) % size
        if r1 > r0 and c1 > c0:
            img[r0:r1, c0:c1] = value
    if rng.random() < 0.4:                                # a door in its frame
        x0 = rng.uniform(0.3, 1.3)
        door = float(np.clip(level + rng.choice([-70, -40, 40]), 30, 235))
        rect(x0 - 0.07, 0.0, 1.04, 2.07, level - 45)
        rect(x0, 0.0, 0.9, 2.0, door)
        r0, r1, c0 = row(2.0), row(0.0), int(x0 * m)
        c1 = min(c0 + int(0.9 * m), size)
        img[r0:r1, c0:c1] += (_noise(size, seed + 3, base=8)[r0:r1, :c1 - c0] - .5) * 12
        rect(x0 + 0.75, 0.98, 0.1, 0.03, 40)              # the handle
    for _ in range(int(rng.integers(1, 3))):              # sockets
        x0 = rng.uniform(0.1, 2.3)
        rect(x0, 0.25, 0.08, 0.08, level + 25)
        rect(x0 + 0.02, 0.28, 0.01, 0.02, 35)
        rect(x0 + 0.05, 0.28, 0.01, 0.02, 35)
    x0 = rng.uniform(0.1, 2.3)                            # a switch
    rect(x0, 1.05, 0.08, 0.08, level + 25)
    rect(x0 + 0.03, 1.07, 0.02, 0.04, level - 20)
    marks = np.zeros((size, size), np.float32)            # scuffs and dirt
    for _ in range(int(rng.integers(4, 10))):
        x, y = (int(v) for v in rng.integers(0, size, 2))
        cv2.ellipse(marks, (x, y), (int(rng.integers(3, 30)), int(rng.integers(2, 8))),
                    float(rng.uniform(0, 180)), 0, 360, float(rng.uniform(8, 30)), -1)
    for _ in range(int(rng.integers(3, 8))):              # nail holes
        x, y = (int(v) for v in rng.integers(0, size, 2))
        cv2.circle(marks, (x, y), 1, 60.0, -1)
    img -= cv2.GaussianBlur(marks, (0, 0), 2.0)
    return _to_u8(img)


def bricks(size, seed, rows=8):
    """Brick wall: mortar lines, per-brick shade, grain."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size]
    bh = size / rows
    row = (y // bh).astype(int)
    bw = 2 * bh
    shift = (row % 2) * bw / 2
    col = ((x + shift) // bw).astype(int)
    shade = rng.uniform(100, 160, (rows + 1, int(size / bw) + 3))[row, col]
    mortar = ((y % bh) < bh * 0.1) | (((x + shift) % bw) < bh * 0.1)
    img = np.where(mortar, 215, shade) + (_noise(size, seed + 7, base=16) - 0.5) * 40
    return _to_u8(img)


def wood(size, seed):
    """Wood grain: bent stripes with noise (desks, doors)."""
    n = _noise(size, seed, octaves=3, base=4)
    y, x = np.mgrid[0:size, 0:size] / size
    rings = np.sin((x * 18 + n * 6) * np.pi)
    return _to_u8(120 + 45 * rings + (_noise(size, seed + 1, base=32) - 0.5) * 30)


def carpet(size, seed, tiles=2):
    """Carpet tiles (floor): fine isotropic noise, a shade per tile, seams between them."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size]
    t = size / tiles
    shade = rng.uniform(-18, 18, (tiles, tiles))[(y // t).astype(int), (x // t).astype(int)]
    seam = ((y % t) < 2) | ((x % t) < 2)
    img = (110 + shade + rng.normal(0, 25, (size, size)) + (_noise(size, seed) - 0.5) * 50
           - 35 * seam)
    return _to_u8(img)


def ceiling(size, seed, tiles=6):
    """Suspended-ceiling tiles with a grid."""
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[0:size, 0:size]
    t = size / tiles
    grid = ((y % t) < 3) | ((x % t) < 3)
    return _to_u8(np.where(grid, 120, 205) + rng.normal(0, 8, (size, size)))


def bookshelf(size, seed, shelves=5):
    """Shelves of book spines of varied width, shade and lettering, in the shelves' shade."""
    rng = np.random.default_rng(seed)
    img = np.full((size, size), 45.0, np.float32)         # the shadowed back of the shelves
    sh = size // shelves
    for s in range(shelves):
        x = 0
        while x < size:
            if x == 0 or rng.random() < 0.08:     # a run of books alike (a series, a colour)
                run = rng.normal(110, 35)
            bw = int(rng.integers(max(3, size // 80), max(6, size // 25)))
            top = int(sh * rng.uniform(0.05, 0.3))
            spine = float(np.clip(run + rng.normal(0, 12), 25, 220))
            img[s * sh + top:(s + 1) * sh - 4, x:x + bw] = spine
            # lettering bands on the spine
            for _k in range(int(rng.integers(0, 4))):
                yy = s * sh + int(rng.uniform(top + 2, sh - 10))
                img[yy:yy + 3, x + 1:x + bw - 1] = spine + rng.uniform(-50, 50)
            x += bw + int(rng.integers(0, 2))
        img[(s + 1) * sh - 4:(s + 1) * sh] = 150                  # the shelf's front edge
    # light from above: each shelf is darker toward its top, under the shelf above
    y = np.arange(size, dtype=np.float32) % sh / sh
    img *= (0.75 + 0.25 * y)[:, None]
    return _to_u8(img + rng.normal(0, 6, img.shape))


def poster(size, seed, blobs=40):
    """Random shapes of many gray levels (posters, clutter, cupboard contents)."""
    rng = np.random.default_rng(seed)
    img = np.full((size, size), 150, np.uint8)
    for _ in range(blobs):
        c = int(rng.integers(0, 256))
        x, y = (int(v) for v in rng.integers(0, size, 2))
        r = int(rng.integers(size // 40 + 1, size // 8 + 2))
        if rng.random() < 0.5:
            cv2.circle(img, (x, y), r, c, -1)
        else:
            cv2.rectangle(img, (x - r, y - r // 2), (x + r, y + r // 2), c, -1)
    return cv2.GaussianBlur(img, (3, 3), 0)


def cupboard(size, seed):
    """Cupboard doors: large flat panels with frames and handles."""
    rng = np.random.default_rng(seed)
    img = np.full((size, size), 185.0, np.float32)
    doors = 3
    dw = size // doors
    for d in range(doors):
        x0 = d * dw
        img[:, x0:x0 + 4] = 90
        img[size // 2 - size // 20:size // 2 + size // 20, x0 + dw - 16:x0 + dw - 10] = 50
    return _to_u8(img + rng.normal(0, 4, img.shape) + (_noise(size, seed, base=3) - .5) * 20)


def checker(size, seed, cells=8):
    """Checkerboard (test pattern)."""
    y, x = np.mgrid[0:size, 0:size] * cells // size
    return np.where((x + y) % 2, 200, 55).astype(np.uint8)


def noise(size, seed):
    """Smooth random texture with strong gradients everywhere (optic-flow friendly)."""
    return _to_u8(255 * _noise(size, seed, octaves=5, base=8, persistence=0.6))


KINDS = {
    'plain': plain, 'bricks': bricks, 'wood': wood, 'carpet': carpet, 'ceiling': ceiling,
    'bookshelf': bookshelf, 'poster': poster, 'cupboard': cupboard, 'checker': checker,
    'noise': noise,
}


def make(kind, size=512, seed=0):
    """
    Return a size x size uint8 texture of a named kind, or a bundled photograph.

    Photographs are named ``skimage:NAME``, ``sklearn:china|flower`` or
    ``matplotlib:grace_hopper`` (see :func:`bundled_photograph`).
    """
    if not isinstance(kind, str):
        raise ValueError(f'a texture is named by a string, not {quote(kind)}')
    if kind.partition(':')[0] in PHOTO_PACKAGES:
        img = bundled_photograph(kind)
        return cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA) if size else img
    if kind not in KINDS:
        raise ValueError(f'unknown texture {quote(kind)}; known: {sorted(KINDS)} or a '
                         'bundled photograph (skimage:NAME, sklearn:NAME, matplotlib:NAME)')
    return KINDS[kind](size, seed)


def photograph(name, size=None):
    """Return a gray photograph shipped inside scikit-image (no download)."""
    from skimage import data  # optional dependency, imported only when asked for
    img = getattr(data, name)()
    if isinstance(img, tuple):
        img = img[0]
    img = np.asarray(img)
    if img.ndim == 3:
        img = cv2.cvtColor(img[..., :3].astype(np.uint8), cv2.COLOR_RGB2GRAY)
    img = img.astype(np.uint8) if img.dtype == np.uint8 else _to_u8(
        255 * (img - img.min()) / max(float(np.ptp(img)), 1e-9))
    if size:
        img = cv2.resize(img, (size, size), interpolation=cv2.INTER_AREA)
    return img


# The photographs that ship inside PyPI packages, split three ways so that no result is
# measured on what the default dictionary was learned from:
# * TRAINING_PHOTOS: the default dictionary's training set (photographs only: none of
#   the procedural generators of the simulator's rooms, none of the photos below);
# * WALL_PHOTOS: photographic wall textures of the simulator's rooms;
# * HELDOUT_PHOTOS: the held-out zoom approaches of `evaluate_cues --photos builtin`
#   and of the tests (sec. 2.3).
PHOTO_PACKAGES = ('skimage', 'sklearn', 'matplotlib')
TRAINING_PHOTOS = ['skimage:brick', 'skimage:grass', 'skimage:gravel', 'skimage:camera',
                   'skimage:coffee', 'skimage:chelsea', 'skimage:rocket', 'skimage:coins',
                   'skimage:astronaut', 'skimage:moon']
WALL_PHOTOS = ['sklearn:china', 'sklearn:flower', 'matplotlib:grace_hopper',
               'skimage:page', 'skimage:immunohistochemistry']
HELDOUT_PHOTOS = ['skimage:stereo_motorcycle', 'skimage:clock', 'skimage:text',
                  'skimage:hubble_deep_field', 'skimage:cell']
TEST_PHOTOS = ['stereo_motorcycle']              # skimage name, one of HELDOUT_PHOTOS
BUNDLED_PHOTOS = frozenset(TRAINING_PHOTOS + WALL_PHOTOS + HELDOUT_PHOTOS)


def training_images():
    """Return (gray images, source names) of the default dictionary's training set."""
    return [bundled_photograph(n) for n in TRAINING_PHOTOS], list(TRAINING_PHOTOS)


def bundled_photograph(name):
    """
    Return a gray photo named ``skimage:X``, ``sklearn:china|flower`` or ``matplotlib:X``.

    Only the photographs listed above (BUNDLED_PHOTOS): a name from a room file never
    calls anything else in those packages (``skimage.data`` can download).
    """
    if name not in BUNDLED_PHOTOS:
        raise ValueError(f'unknown bundled photograph {quote(name)}; known: '
                         f'{", ".join(sorted(BUNDLED_PHOTOS))}')
    kind, _, key = name.partition(':')
    if kind == 'skimage':
        return photograph(key)
    if kind == 'sklearn':
        from sklearn.datasets import load_sample_image
        return cv2.cvtColor(load_sample_image(f'{key}.jpg'), cv2.COLOR_RGB2GRAY)
    if kind == 'matplotlib':
        import matplotlib.cbook
        with matplotlib.cbook.get_sample_data(f'{key}.jpg') as f:
            buf = np.frombuffer(f.read(), np.uint8)
        return cv2.imdecode(buf, cv2.IMREAD_GRAYSCALE)
    raise ValueError(f'unknown bundled photograph {name!r}')


def collage(width=2400, height=1800, seed=100, kinds=None):
    """Make an indoor-like scene: a mosaic of textured objects (for simulated approaches)."""
    rng = np.random.default_rng(seed)
    kinds = kinds or ['plain', 'bricks', 'wood', 'poster', 'cupboard', 'ceiling', 'carpet']
    img = np.empty((height, width), np.uint8)
    ys = np.linspace(0, height, 4).astype(int)
    xs = np.linspace(0, width, 5).astype(int)
    for i in range(3):
        for j in range(4):
            h, w = ys[i + 1] - ys[i], xs[j + 1] - xs[j]
            k = kinds[int(rng.integers(len(kinds)))]
            tex = make(k, max(h, w), seed=seed + 10 * i + j)
            img[ys[i]:ys[i + 1], xs[j]:xs[j + 1]] = tex[:h, :w]
    return img
