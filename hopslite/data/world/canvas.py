"""The painting canvas of the worlds: image size, materials, and the layers scenes are drawn on.

A :class:`_Layer` is one depth layer of a scene strip; every pixel stores a base colour,
an alpha, a *material* (``M_WALL``, ``M_FOLIAGE``, ...; a condition re-colours and
lights pixels by material) and the id of the object it belongs to. The helpers below
draw trees and window grids into a layer; ``_SIGNS`` is the paint every scene shares.
"""

from __future__ import annotations

import math

import numpy as np

from ..._optional import optional_import

#: (width, height) of every rendered image.
IMAGE_SIZE = (160, 120)
_W, _H = IMAGE_SIZE
_VM = 16  # vertical margin of the strips (room for offsets and zoom)
_HS = _H + 2 * _VM  # strip height
_PAD = 2 * _W  # horizontal margin at both ends of every strip

# Materials ----------------------------------------------------------------------------
(
    M_WALL,
    M_FOLIAGE,
    M_CONIFER,
    M_WINDOW,
    M_GROUND,
    M_GRASS,
    M_ROOF,
    M_LAMP,
    M_HILL,
    M_TRUNK,
    M_ROCK,
    M_SNOWCAP,
    M_WATER,
    M_METAL,
    M_PAINT,
    M_LIGHT,
) = range(16)
# texture amplitude per material (relative brightness variation)
_TEX_AMP = np.array(
    [0.10, 0.45, 0.40, 0.10, 0.22, 0.35, 0.12, 0.0, 0.18, 0.25, 0.30, 0.08, 0.10, 0.05, 0.04, 0.0],
    np.float32,
)
_SNOW_CATCH = (M_GROUND, M_GRASS, M_ROOF, M_HILL, M_SNOWCAP, M_ROCK)
_NO_SNOW_EDGE = (M_WINDOW, M_LAMP, M_LIGHT, M_WATER)
# materials of the terrain itself: never part of the objects a traverse may miss
_FIXED = (M_GROUND, M_GRASS, M_HILL, M_SNOWCAP, M_WATER)


# paint of signs, shop fronts, cars and clothes, shared by every scene
_SIGNS = [
    (200, 40, 40),
    (40, 90, 180),
    (240, 200, 40),
    (40, 150, 80),
    (230, 120, 30),
    (150, 50, 150),
    (250, 250, 250),
    (30, 30, 30),
]


# ---------------------------------------------------------------------------------------
# Scene strips
# ---------------------------------------------------------------------------------------
class _Layer:
    """One depth layer of a scene strip: colour, alpha, material, object id, branch mask.

    A layer may cover only a band of rows ``[y0, y0 + height)`` of the strip (the
    transient objects do); drawing coordinates are always strip coordinates.
    """

    def __init__(self, length: int, parallax: float, depth: float, y0: int = 0, height: int = _HS):
        self.length = int(length)
        self.parallax = float(parallax)
        self.depth = float(depth)
        self.y0, self.height = int(y0), int(height)
        shape = (self.height, self.length)
        self.rgb = np.zeros(shape + (3,), np.uint8)
        self.alpha = np.zeros(shape, np.uint8)
        self.mat = np.zeros(shape, np.uint8)
        self.oid = np.zeros(shape, np.int32)
        self.branch = np.zeros(shape, np.uint8)
        self.tex = np.zeros(shape, np.int8)
        self.next_id = 1
        self._prep = None

    def new_id(self, n: int = 1) -> int:
        i = self.next_id
        self.next_id += n
        return i

    def _region(self, x0, y0, x1, y1):
        x0, x1 = max(int(x0), 0), min(int(x1), self.length)
        y0, y1 = max(int(y0) - self.y0, 0), min(int(y1) - self.y0, self.height)
        return (slice(y0, y1), slice(x0, x1)) if x1 > x0 and y1 > y0 else None

    def paint(self, sl, mask, rgb, mat, oid=0):
        if sl is None:
            return
        if mask is None:
            self.rgb[sl] = rgb
            self.alpha[sl] = 255
            self.mat[sl] = mat
            self.oid[sl] = oid
            self.branch[sl] = 0
        else:
            self.rgb[sl][mask] = rgb
            self.alpha[sl][mask] = 255
            self.mat[sl][mask] = mat
            self.oid[sl][mask] = oid
            self.branch[sl][mask] = 0

    def rect(self, x0, y0, x1, y1, rgb, mat, oid=0):
        self.paint(self._region(x0, y0, x1, y1), None, rgb, mat, oid)

    def _shape_mask(self, bbox, draw):
        cv2 = optional_import("cv2")

        x0, y0, x1, y1 = (
            int(math.floor(bbox[0])),
            int(math.floor(bbox[1])),
            int(math.ceil(bbox[2])) + 1,
            int(math.ceil(bbox[3])) + 1,
        )
        sl = self._region(x0, y0, x1, y1)
        if sl is None:
            return None, None
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        draw(m, x0, y0, cv2)
        oy = self.y0 - y0
        m = m[sl[0].start + oy : sl[0].stop + oy, sl[1].start - x0 : sl[1].stop - x0] > 0
        return sl, m

    def poly(self, pts, rgb, mat, oid=0):
        pts = np.asarray(pts, np.float64)
        bbox = (pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max())
        sl, m = self._shape_mask(
            bbox,
            lambda m, x0, y0, cv2: cv2.fillPoly(m, [np.round(pts - (x0, y0)).astype(np.int32)], 1),
        )
        self.paint(sl, m, rgb, mat, oid)

    def ellipse(self, cx, cy, rx, ry, rgb, mat, oid=0):
        rx, ry = max(rx, 1), max(ry, 1)
        sl, m = self._shape_mask(
            (cx - rx, cy - ry, cx + rx, cy + ry),
            lambda m, x0, y0, cv2: cv2.ellipse(
                m,
                (int(round(cx - x0)), int(round(cy - y0))),
                (int(round(rx)), int(round(ry))),
                0,
                0,
                360,
                1,
                -1,
            ),
        )
        self.paint(sl, m, rgb, mat, oid)

    def branches(self, cx, top, bottom, spread, rng, n):
        """Draw the bare branches of a deciduous crown into the branch mask."""
        cv2 = optional_import("cv2")

        oy = self.y0
        for _ in range(n):
            y0 = rng.uniform(top + 0.4 * (bottom - top), bottom)
            x1 = cx + rng.uniform(-spread, spread)
            y1 = rng.uniform(top, top + 0.6 * (bottom - top))
            x2, y2 = x1 + rng.uniform(-spread, spread) / 2, y1 - rng.uniform(2, 6)
            cv2.line(self.branch, (int(cx), int(y0 - oy)), (int(x1), int(y1 - oy)), 1, 1)
            cv2.line(self.branch, (int(x1), int(y1 - oy)), (int(x2), int(y2 - oy)), 1, 1)

    def finish(self, rng, texture: bool = True) -> None:
        """Add texture: smooth plus fine noise, scaled per material."""
        cv2 = optional_import("cv2")

        if not texture:
            return
        coarse = rng.standard_normal((self.height // 6 + 2, self.length // 6 + 2)).astype(
            np.float32
        )
        coarse = cv2.resize(coarse, (self.length, self.height), interpolation=cv2.INTER_LINEAR)
        fine = rng.standard_normal((self.height, self.length), dtype=np.float32)
        noise = np.clip(0.6 * coarse + 0.5 * fine, -2.5, 2.5)
        self.tex = np.round(noise * 50).astype(np.int8)
        amp = _TEX_AMP[self.mat] * self.tex.astype(np.float32) / 100.0
        self.rgb = np.clip(self.rgb * (1.0 + amp)[..., None], 0, 255).astype(np.uint8)

    def prep(self) -> dict:
        """Condition-independent look-ups used by every bake (computed once)."""
        if self._prep is not None:
            return self._prep
        mat = self.mat.ravel()
        oid = self.oid.ravel()
        tex = self.tex.ravel()
        order = np.argsort(mat, kind="stable")
        bounds = np.searchsorted(mat[order], np.arange(len(_TEX_AMP) + 1))
        idx = {m: order[bounds[m] : bounds[m + 1]] for m in range(len(_TEX_AMP))}
        texf = 1.0 + _TEX_AMP[mat] * tex.astype(np.float32) / 100.0
        p = {
            "idx": idx,
            "var": {
                m: _hash01(oid[idx[m]], 17)
                for m in (M_FOLIAGE, M_CONIFER, M_GRASS, M_HILL, M_SNOWCAP)
            },
            "texf": {m: texf[idx[m]] for m in (M_FOLIAGE, M_CONIFER, M_GRASS, M_HILL, M_SNOWCAP)},
            "shade": (2.0 * _hash01(oid, 5) - 1.0).astype(np.float32),
        }
        f = idx[M_FOLIAGE]
        p["fol_bare"] = _hash01(oid[f], 99)
        p["fol_branch"] = self.branch.ravel()[f] > 0
        p["fol_sparse"] = tex[f] < 10
        a = self.alpha > 0
        top = a & ~np.vstack([np.zeros((1, a.shape[1]), bool), a[:-1]])
        top |= np.vstack([np.zeros((1, a.shape[1]), bool), top[:-1]]) & a
        top |= np.vstack([np.zeros((2, a.shape[1]), bool), top[:-2]]) & a
        top = top.ravel() & ~np.isin(mat, _NO_SNOW_EDGE)
        snow = top | np.isin(mat, _SNOW_CATCH) | ((mat == M_CONIFER) & (tex > 15))
        p["snow"] = np.flatnonzero(snow)
        p["snow_f"] = (1 + 0.03 * tex[p["snow"]].astype(np.float32) / 50)[:, None]
        p["wet"] = np.flatnonzero(np.isin(mat, (M_GROUND, M_ROOF, M_ROCK, M_TRUNK)))
        p["win_oid"] = oid[idx[M_WINDOW]]
        movable = (oid > 0) & ~np.isin(mat, _FIXED)
        p["movable"] = np.flatnonzero(movable)
        p["movable_oid"] = oid[p["movable"]]
        self._prep = p
        return p


def _jit(rng, col, s=18):
    return tuple(int(v) for v in np.clip(np.asarray(col) + rng.integers(-s, s + 1, 3), 0, 255))


def _tree(layer: _Layer, rng, x, base, height, conifer=None, scale=1.0):
    """A deciduous (round crown, bare branches underneath) or conifer tree."""
    if conifer is None:
        conifer = rng.random() < 0.5
    oid = layer.new_id()
    tw = max(1, int(rng.uniform(1.5, 4.0) * scale))
    trunk_col = _jit(rng, (85, 65, 50), 12)
    if conifer:
        layer.rect(x - tw / 2, base - height * 0.25, x + tw / 2 + 1, base, trunk_col, M_TRUNK, oid)
        w = height * rng.uniform(0.28, 0.42)
        tiers = int(rng.integers(2, 5))
        for t in range(tiers):
            y_top = base - height + t * height * 0.2
            y_bot = base - height * 0.18 - (tiers - 1 - t) * height * 0.12
            ww = w * (0.55 + 0.45 * (t + 1) / tiers)
            layer.poly(
                [(x, y_top), (x - ww, y_bot), (x + ww, y_bot)], (40, 85, 48), M_CONIFER, oid
            )
    else:
        crown_h = height * rng.uniform(0.45, 0.65)
        layer.rect(
            x - tw / 2,
            base - height + crown_h * 0.5,
            x + tw / 2 + 1,
            base,
            trunk_col,
            M_TRUNK,
            oid,
        )
        rx = crown_h * rng.uniform(0.4, 0.7)
        cy = base - height + crown_h / 2
        for _ in range(int(rng.integers(2, 5))):
            layer.ellipse(
                x + rng.uniform(-0.5, 0.5) * rx,
                cy + rng.uniform(-0.25, 0.25) * crown_h,
                rx * rng.uniform(0.55, 0.9),
                crown_h * rng.uniform(0.3, 0.5),
                (70, 120, 45),
                M_FOLIAGE,
                oid,
            )
        layer.branches(x, base - height, base - height + crown_h, rx, rng, int(rng.integers(4, 9)))


def _window_grid(layer: _Layer, rng, x0, x1, y0, y1, glass, frame=None):
    """A grid of windows, each with its own object id (so it is lit or not at night)."""
    px, py = int(rng.integers(6, 13)), int(rng.integers(7, 14))
    ww, wh = int(rng.integers(2, max(3, px - 1))), int(rng.integers(3, max(4, py - 1)))
    mx = int(rng.integers(2, 5))
    sl = layer._region(x0 + mx, y0 + 3, x1 - mx, y1)
    if sl is None:
        return
    yy, xx = np.mgrid[sl[0], sl[1]]
    ry, rx = yy - sl[0].start, xx - sl[1].start
    mask = (rx % px < ww) & (ry % py < wh)
    ncols = (sl[1].stop - sl[1].start) // px + 1
    first = layer.new_id(ncols * ((sl[0].stop - sl[0].start) // py + 1))
    ids = first + (ry // py) * ncols + rx // px
    if frame is not None:
        fmask = ((rx % px < ww + 1) & (ry % py < wh + 1)) & ~mask
        layer.rgb[sl][fmask] = frame
    layer.rgb[sl][mask] = glass
    layer.mat[sl][mask] = M_WINDOW
    layer.oid[sl][mask] = ids[mask]


def _hash01(oid: np.ndarray, salt: int) -> np.ndarray:
    h = oid.astype(np.uint32) * np.uint32(2654435761) + np.uint32(salt & 0xFFFFFFFF)
    h ^= h >> np.uint32(15)
    h *= np.uint32(2246822519)
    h ^= h >> np.uint32(13)
    return (h & np.uint32(0xFFFFFF)).astype(np.float32) / float(0x1000000)
