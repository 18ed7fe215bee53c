"""A procedural multi-condition world: routes rendered under many conditions.

The real data sets of the paper (Oxford RobotCar, Nordland, SFU-Mountain) are large and
licensed; this module renders small look-alikes on the fly, in the same folder layout
(:mod:`hopslite.data.datasets`), so every loader and chapter runs on them unchanged.

How a route is made
-------------------
A route is a long side-looking *scene strip* built once per (preset, places, seed):
three layers at different depths (distant skyline or mountains; the street, fields or
forest; near poles, lamp posts, signs and trunks), each moving with its own parallax,
in front of a sky. Every pixel of a layer stores a base colour and a *material* (wall,
window, foliage, conifer, grass, ground, roof, lamp, ...). A condition re-colours the
materials (seasonal foliage, bare trees, snow on every upward-facing edge, wet ground,
lit windows and street lamps), lights them (gain, colour temperature, fog growing with
depth) and then adds per-frame effects (rain streaks and lens drops, blur, contrast,
sensor noise, sun glare, a robot's headlight). Place i is a camera window at
``x = i * step``: consecutive places overlap by ``1 - step / width`` of the view, so
neighbouring frames look alike and the frame tolerance matters. Each condition is one
*traverse*, with its own lateral offset, scale, roll and small per-frame jitter, and its
own transient objects (cars, pedestrians, walkers) drawn into the street layer.

Two per-condition settings make traverses differ beyond their light and season, as
real revisits do: ``change``, the fraction of the scene's objects (trees, buildings,
signs, rocks; never the terrain) that this traverse does not see, drawn independently
per traverse (vegetation cut or grown, things moved, built or torn down; the same
object is missing from two traverses only by chance), and a deterministic camera pose
(``pose_scale``, ``pose_dy``, ``pose_roll``, ``pose_shift``: another lane, a re-mounted
camera). Their values, with each preset's lighting, were fitted so that the default
extractor's single-reference Recall@1 matrix matches the paper's NetVLAD matrix of the
data set the preset stands for (``benchmarks/calibrate_world.py``); multi-reference
results played no part in the fit.

Rendering 1,000 places x 6 conditions of the urban preset took 36-39 s here (2 cores,
shared with other work; two threads, one per condition at a time); a render is about 55 MB of
160x120 JPEGs.

Everything is a pure function of the arguments (seeds are arguments, never global
state); renders are cached on disk under a content key that includes
:data:`GENERATOR_VERSION`.
"""

from __future__ import annotations

import json
import math
import os
import zlib
from pathlib import Path

import numpy as np

from .._optional import optional_import
from .._validation import check_positive_int
from .cache import atomic_dir, cache_dir, content_key, entry_lock
from .datasets import Dataset
from .mirror import fetch_entry

__all__ = ["PRESETS", "GENERATOR_VERSION", "IMAGE_SIZE", "render_world", "render_landmarks", "landmark_views"]

#: Bump whenever a change alters rendered pixels: it is part of every cache key.
GENERATOR_VERSION = 11

#: (width, height) of every rendered image.
IMAGE_SIZE = (160, 120)
_W, _H = IMAGE_SIZE
_VM = 16  # vertical margin of the strips (room for offsets and zoom)
_HS = _H + 2 * _VM  # strip height
_PAD = 2 * _W  # horizontal margin at both ends of every strip

# Materials ----------------------------------------------------------------------------
(M_WALL, M_FOLIAGE, M_CONIFER, M_WINDOW, M_GROUND, M_GRASS, M_ROOF, M_LAMP, M_HILL,
 M_TRUNK, M_ROCK, M_SNOWCAP, M_WATER, M_METAL, M_PAINT, M_LIGHT) = range(16)
# texture amplitude per material (relative brightness variation)
_TEX_AMP = np.array([0.10, 0.45, 0.40, 0.10, 0.22, 0.35, 0.12, 0.0, 0.18,
                     0.25, 0.30, 0.08, 0.10, 0.05, 0.04, 0.0], np.float32)
_SNOW_CATCH = (M_GROUND, M_GRASS, M_ROOF, M_HILL, M_SNOWCAP, M_ROCK)
_NO_SNOW_EDGE = (M_WINDOW, M_LAMP, M_LIGHT, M_WATER)
# materials of the terrain itself: never part of the objects a traverse may miss
_FIXED = (M_GROUND, M_GRASS, M_HILL, M_SNOWCAP, M_WATER)

# Seasonal palettes: material -> list of RGB variants (picked per object by its id) ----
_SEASONS = {
    "spring": {M_FOLIAGE: [(150, 175, 95), (170, 185, 110), (125, 150, 85), (140, 160, 90)],
               M_CONIFER: [(50, 95, 55), (60, 105, 60)],
               M_GRASS: [(150, 145, 85), (140, 130, 80)],
               M_HILL: [(120, 120, 105)], M_SNOWCAP: [(225, 230, 235)]},
    "summer": {M_FOLIAGE: [(60, 115, 40), (75, 130, 45), (50, 100, 35), (85, 135, 55)],
               M_CONIFER: [(35, 80, 45), (45, 90, 50)],
               M_GRASS: [(85, 140, 50), (95, 150, 55)],
               M_HILL: [(75, 105, 80)], M_SNOWCAP: [(120, 125, 120)]},
    "early_fall": {M_FOLIAGE: [(80, 125, 45), (170, 160, 60), (95, 130, 50), (200, 150, 50)],
                   M_CONIFER: [(40, 80, 45), (45, 88, 50)],
                   M_GRASS: [(125, 140, 65)], M_HILL: [(100, 110, 80)],
                   M_SNOWCAP: [(150, 150, 145)]},
    "fall": {M_FOLIAGE: [(200, 110, 35), (180, 50, 30), (215, 175, 50), (150, 90, 40)],
             M_CONIFER: [(40, 75, 45), (50, 85, 50)],
             M_GRASS: [(150, 140, 75), (140, 125, 70)],
             M_HILL: [(120, 105, 80)], M_SNOWCAP: [(215, 220, 225)]},
    "late_fall": {M_FOLIAGE: [(120, 80, 45), (100, 70, 40), (140, 95, 50)],
                  M_CONIFER: [(35, 65, 40), (40, 70, 45)],
                  M_GRASS: [(105, 100, 65), (95, 90, 60)],
                  M_HILL: [(90, 90, 80)], M_SNOWCAP: [(210, 214, 220)]},
    "winter": {M_FOLIAGE: [(90, 80, 70)], M_CONIFER: [(30, 55, 40), (35, 60, 45)],
               M_GRASS: [(235, 238, 245)], M_HILL: [(225, 230, 238)],
               M_SNOWCAP: [(240, 243, 248)]},
}
# fraction of deciduous trees that are bare, per season
_BARE = {"spring": 0.6, "summer": 0.0, "early_fall": 0.0, "fall": 0.1,
         "late_fall": 0.5, "winter": 1.0}
_SNOW = {"winter"}


def _cond(**kw) -> dict:
    base = dict(season="summer", gain=1.0, tint=(1.0, 1.0, 1.0),
                sky=((100, 150, 215), (185, 208, 235)), clouds=0.3, cloud_col=(245, 245, 250),
                lights=0.0, lamps=0.0, fog=0.0, fog_col=(190, 192, 198), rain=0.0,
                wet=False, drops=0, noise=2.0, blur=0.0, contrast=1.0, saturation=1.0,
                headlight=False, glare=None, snowfall=0.0, shading=0.08,
                car_lights=0.0, gamma=1.0, motion=0,
                pose_scale=0.0, pose_dy=0.0, pose_roll=0.0, pose_shift=0.0, change=0.0)
    unknown = set(kw) - set(base)
    if unknown:  # pragma: no cover - programming error
        raise KeyError(f"unknown condition keys {unknown}")
    base.update(kw)
    return base


_URBAN = {
    "sunny": _cond(gain=1.12, tint=(1.06, 1.0, 0.9), clouds=0.15, contrast=1.15, shading=0.22,
                   saturation=1.1, change=0.2),
    "overcast": _cond(gain=0.85, tint=(0.97, 0.99, 1.03), sky=((165, 170, 180), (205, 208, 212)),
                      clouds=0.9, cloud_col=(188, 190, 195), contrast=0.9, saturation=0.85,
                      shading=0.06, change=0.1),
    "overcast2": _cond(gain=0.8, sky=((150, 156, 166), (196, 199, 205)), clouds=0.8,
                       cloud_col=(175, 178, 184), contrast=0.88, saturation=0.8, fog=0.12,
                       shading=0.05, change=0.15),
    "dusk": _cond(gain=0.035, tint=(1.05, 0.9, 0.85), sky=((8, 10, 25), (40, 30, 30)),
                  clouds=0.35, cloud_col=(205, 120, 110), lights=0.3, lamps=1.3,
                  noise=8.0, car_lights=2.0, shading=0.1, saturation=0.75, blur=0.6, motion=6,
                  change=0.25),
    "night": _cond(gain=0.03, tint=(0.9, 0.9, 1.15), sky=((4, 6, 16), (14, 12, 16)), clouds=0.0,
                   lights=0.2, lamps=1.3, noise=9.0, contrast=1.1, saturation=0.7,
                   car_lights=2.5, shading=0.0, blur=0.6, motion=7, change=0.15),
    "rain": _cond(gain=0.6, tint=(0.92, 0.96, 1.02), sky=((105, 110, 120), (140, 144, 150)),
                  clouds=0.9, cloud_col=(120, 124, 130), rain=1.0, wet=True, drops=6, blur=1.0,
                  contrast=0.7, saturation=0.7, noise=3.0, fog=0.18, car_lights=0.2,
                  lamps=0.0, shading=0.03, change=0.12),
}
_RAILWAY = {
    "spring": _cond(season="spring", gain=1.0, tint=(1.0, 1.0, 1.06),
                    sky=((120, 165, 220), (200, 215, 235)), clouds=0.45, contrast=1.0,
                    saturation=0.75, fog=0.2, shading=0.1, pose_scale=0.05, change=0.52),
    "summer": _cond(season="summer", gain=1.1, tint=(1.05, 1.0, 0.92), clouds=0.2,
                    contrast=1.1, saturation=1.1, shading=0.18, change=0.3),
    "fall": _cond(season="early_fall", gain=0.95, tint=(1.02, 0.98, 0.95),
                  sky=((110, 155, 215), (190, 210, 232)), clouds=0.45, cloud_col=(235, 235, 240),
                  contrast=1.0, shading=0.1, change=0.38),
    "winter": _cond(season="winter", gain=0.95, tint=(0.96, 0.99, 1.05),
                    sky=((185, 190, 200), (220, 223, 228)), clouds=0.6, cloud_col=(210, 212, 216),
                    contrast=0.6, saturation=0.6, snowfall=1.2, fog=0.3, shading=0.04,
                    pose_dy=4.0, change=0.08),
}
_FOREST = {
    "dry": _cond(season="summer", gain=1.1, tint=(1.05, 1.0, 0.9), clouds=0.2, contrast=1.12,
                 shading=0.2, change=0.6),
    "dusk": _cond(season="summer", gain=0.5, tint=(1.1, 0.92, 0.8),
                  sky=((45, 45, 100), (240, 140, 75)), clouds=0.3, cloud_col=(200, 125, 110),
                  glare=(0.2, 0.3), noise=3.5, shading=0.08, change=0.075),
    "jan": _cond(season="winter", gain=0.9, sky=((180, 186, 196), (215, 218, 224)), clouds=0.7,
                 cloud_col=(205, 207, 212), contrast=0.85, saturation=0.6, snowfall=0.25,
                 shading=0.04, change=0.38),
    "nov": _cond(season="late_fall", gain=0.66, tint=(0.96, 0.98, 1.02),
                 sky=((135, 140, 150), (175, 178, 184)), clouds=0.9, cloud_col=(150, 153, 160),
                 wet=True, fog=0.12, contrast=0.88, saturation=0.75, shading=0.03, change=0.53),
    "sept": _cond(season="early_fall", gain=0.95, tint=(1.03, 1.0, 0.95), clouds=0.4,
                  contrast=1.0, shading=0.12, change=0.66),
    "wet": _cond(season="summer", gain=0.55, tint=(0.94, 0.97, 1.02),
                 sky=((120, 125, 135), (160, 164, 170)), clouds=0.9, cloud_col=(140, 143, 150),
                 rain=0.15, wet=True, drops=1, blur=0.3, contrast=0.82, saturation=0.8,
                 noise=2.5, fog=0.1, shading=0.03, change=0.085),
    "night": _cond(season="summer", gain=1.0, sky=((2, 3, 8), (6, 7, 12)), clouds=0.0,
                   headlight=True, noise=10.0, contrast=1.0, saturation=0.7, shading=0.0, motion=6,
                   change=0.3),
}

#: Presets after the paper's data sets: conditions, frame tolerance and camera step.
#:
#: ``step`` is the camera advance per place as a fraction of the view width: the
#: overlap of neighbouring frames is ``1 - step``. Each traverse is shifted along the
#: route by up to ``offset`` steps, and every frame by a further random ``jitter``
#: steps (standard deviation): frames of different traverses are never sampled at
#: exactly the same spot. Each traverse also sits up to ``zoom`` closer or farther from the scene
#: (a lateral offset, which for a side-looking camera changes the scale and, through
#: the layers' parallax, the overlap of near and far objects). ``tolerance`` follows the paper
#: (RobotCar 2, Nordland 0, SFU-Mountain 1): the urban route advances a quarter view
#: per place, so +-2 frames is half a view; the railway advances half a view per
#: place, so neighbouring frames share only half their content and the traverse
#: offsets (at most 0.2 of a step) stay far below the half-step that would make a
#: neighbour the better match, hence tolerance 0 as in the paper's subsampled
#: Nordland; the forest trail advances a third of a view, tolerance 1.
PRESETS: dict[str, dict] = {
    "urban": {"conditions": tuple(_URBAN), "tolerance": 2, "step": 0.25, "offset": 0.15, "jitter": 0.2, "zoom": 0.03,
              "description": "RobotCar-like city street", "params": _URBAN},
    "railway": {"conditions": tuple(_RAILWAY), "tolerance": 0, "step": 0.5, "offset": 0.08, "jitter": 0.06, "zoom": 0.02,
                "description": "Nordland-like railway through four seasons", "params": _RAILWAY},
    "forest": {"conditions": tuple(_FOREST), "tolerance": 1, "step": 0.33, "offset": 0.12, "jitter": 0.15, "zoom": 0.03,
               "description": "SFU-Mountain-like forest trail", "params": _FOREST},
}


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

        x0, y0, x1, y1 = (int(math.floor(bbox[0])), int(math.floor(bbox[1])),
                          int(math.ceil(bbox[2])) + 1, int(math.ceil(bbox[3])) + 1)
        sl = self._region(x0, y0, x1, y1)
        if sl is None:
            return None, None
        m = np.zeros((y1 - y0, x1 - x0), np.uint8)
        draw(m, x0, y0, cv2)
        oy = self.y0 - y0
        m = m[sl[0].start + oy: sl[0].stop + oy, sl[1].start - x0: sl[1].stop - x0] > 0
        return sl, m

    def poly(self, pts, rgb, mat, oid=0):
        pts = np.asarray(pts, np.float64)
        bbox = (pts[:, 0].min(), pts[:, 1].min(), pts[:, 0].max(), pts[:, 1].max())
        sl, m = self._shape_mask(bbox, lambda m, x0, y0, cv2: cv2.fillPoly(
            m, [np.round(pts - (x0, y0)).astype(np.int32)], 1))
        self.paint(sl, m, rgb, mat, oid)

    def ellipse(self, cx, cy, rx, ry, rgb, mat, oid=0):
        rx, ry = max(rx, 1), max(ry, 1)
        sl, m = self._shape_mask((cx - rx, cy - ry, cx + rx, cy + ry),
                                 lambda m, x0, y0, cv2: cv2.ellipse(
                                     m, (int(round(cx - x0)), int(round(cy - y0))),
                                     (int(round(rx)), int(round(ry))), 0, 0, 360, 1, -1))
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
        coarse = rng.standard_normal((self.height // 6 + 2, self.length // 6 + 2)).astype(np.float32)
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
        idx = {m: order[bounds[m]:bounds[m + 1]] for m in range(len(_TEX_AMP))}
        texf = 1.0 + _TEX_AMP[mat] * tex.astype(np.float32) / 100.0
        p = {"idx": idx, "var": {m: _hash01(oid[idx[m]], 17) for m in (M_FOLIAGE, M_CONIFER, M_GRASS, M_HILL, M_SNOWCAP)},
             "texf": {m: texf[idx[m]] for m in (M_FOLIAGE, M_CONIFER, M_GRASS, M_HILL, M_SNOWCAP)},
             "shade": (2.0 * _hash01(oid, 5) - 1.0).astype(np.float32)}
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
            layer.poly([(x, y_top), (x - ww, y_bot), (x + ww, y_bot)], (40, 85, 48), M_CONIFER, oid)
    else:
        crown_h = height * rng.uniform(0.45, 0.65)
        layer.rect(x - tw / 2, base - height + crown_h * 0.5, x + tw / 2 + 1, base, trunk_col, M_TRUNK, oid)
        rx = crown_h * rng.uniform(0.4, 0.7)
        cy = base - height + crown_h / 2
        for _ in range(int(rng.integers(2, 5))):
            layer.ellipse(x + rng.uniform(-0.5, 0.5) * rx, cy + rng.uniform(-0.25, 0.25) * crown_h,
                          rx * rng.uniform(0.55, 0.9), crown_h * rng.uniform(0.3, 0.5),
                          (70, 120, 45), M_FOLIAGE, oid)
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


_FACADES = [(150, 70, 55), (190, 170, 140), (140, 140, 145), (220, 215, 200), (70, 80, 110),
            (200, 180, 90), (110, 130, 100), (170, 110, 80), (95, 95, 100), (210, 195, 170),
            (120, 60, 50), (160, 160, 175)]
_SIGNS = [(200, 40, 40), (40, 90, 180), (240, 200, 40), (40, 150, 80), (230, 120, 30),
          (150, 50, 150), (250, 250, 250), (30, 30, 30)]


def _urban_scene(rng, lengths):
    far, mid, near = (_Layer(lengths[0], 0.3, 3.0), _Layer(lengths[1], 1.0, 1.0),
                      _Layer(lengths[2], 1.4, 0.4))
    # distant skyline
    x = 0.0
    while x < far.length:
        w, h = rng.uniform(8, 30), rng.uniform(10, 50)
        col = _jit(rng, (150, 158, 172), 15)
        far.rect(x, 96 - h, x + w, 100, col, M_WALL, far.new_id())
        if rng.random() < 0.7:
            _window_grid(far, rng, x, x + w, 96 - h, 96, (110, 118, 130))
        x += w + rng.uniform(0, 12)
    far.rect(0, 96, far.length, _HS, (120, 125, 120), M_WALL)
    # street: buildings, gaps, trees, parks; pavement and road
    gy = 108
    x = 0.0
    while x < mid.length:
        kind = rng.choice(["building"] * 6 + ["gap", "trees", "park"])
        if kind == "building":
            w, h = rng.uniform(25, 90), rng.uniform(30, 100)
            top = gy - h
            col = _jit(rng, _FACADES[int(rng.integers(len(_FACADES)))])
            oid = mid.new_id()
            mid.rect(x, top, x + w, gy, col, M_WALL, oid)
            roof = rng.integers(3)
            if roof == 0:  # pitched
                mid.poly([(x - 2, top), (x + w / 2, top - rng.uniform(8, 25)), (x + w + 2, top)],
                         _jit(rng, (110, 60, 50), 25), M_ROOF, oid)
            elif roof == 1:  # parapet
                mid.rect(x - 1, top - 3, x + w + 1, top, _jit(rng, (80, 80, 85)), M_ROOF, oid)
            else:
                mid.rect(x + w * 0.2, top - rng.uniform(4, 10), x + w * 0.4, top, (90, 90, 95), M_ROOF, oid)
            shop = rng.random() < 0.5
            ground_h = 20 if shop else 4
            _window_grid(mid, rng, x, x + w, top, gy - ground_h, _jit(rng, (55, 65, 85), 15),
                         frame=_jit(rng, (230, 230, 225), 20) if rng.random() < 0.5 else None)
            if shop:
                mid.rect(x + 2, gy - 19, x + w - 2, gy - 14, _SIGNS[int(rng.integers(len(_SIGNS)))], M_PAINT, oid)
                sw = mid.new_id()
                mid.rect(x + 3, gy - 12, x + w * 0.7, gy - 2, (60, 75, 90), M_WINDOW, sw)
                mid.rect(x + w * 0.75, gy - 12, x + w * 0.75 + 5, gy, _jit(rng, (70, 50, 40)), M_WALL, oid)
            x += w + (rng.uniform(0, 3) if rng.random() < 0.7 else 0)
        elif kind == "gap":
            w = rng.uniform(10, 40)
            mid.rect(x, gy - rng.uniform(5, 15), x + w, gy, _jit(rng, (130, 125, 115)), M_WALL, mid.new_id())
            x += w
        else:
            w = rng.uniform(30, 80)
            mid.rect(x, gy - 6, x + w, gy, (90, 140, 60), M_GRASS, mid.new_id())
            if kind == "park":
                for fx in np.arange(x, x + w, 4):
                    mid.rect(fx, gy - 10, fx + 1, gy, (60, 60, 60), M_METAL)
                mid.rect(x, gy - 10, x + w, gy - 9, (60, 60, 60), M_METAL)
            for tx in np.sort(rng.uniform(x + 5, x + w - 5, int(rng.integers(1, 4)))):
                _tree(mid, rng, tx, gy, rng.uniform(35, 80), conifer=rng.random() < 0.2)
            x += w
    mid.rect(0, gy, mid.length, gy + 6, (165, 165, 160), M_GROUND, mid.new_id())  # pavement
    mid.rect(0, gy + 6, mid.length, gy + 8, (120, 120, 118), M_GROUND, mid.new_id())  # kerb
    mid.rect(0, gy + 8, mid.length, _HS, (75, 75, 78), M_GROUND, mid.new_id())  # road
    for lx in np.arange(0, mid.length, 24):
        mid.rect(lx, 134, lx + 12, 136, (225, 225, 215), M_PAINT)
    # near: lamp posts, signs, bollards, kerb trees
    x = rng.uniform(0, 60)
    while x < near.length:
        r = rng.random()
        if r < 0.5:
            oid = near.new_id()
            top = rng.uniform(20, 40)
            near.rect(x, top, x + 2, 150, (70, 72, 75), M_METAL, oid)
            near.rect(x - 8, top, x + 2, top + 2, (70, 72, 75), M_METAL, oid)
            near.rect(x - 10, top + 1, x - 4, top + 4, (250, 235, 190), M_LAMP, near.new_id())
        elif r < 0.75:
            oid = near.new_id()
            near.rect(x, 70, x + 2, 150, (110, 110, 115), M_METAL, oid)
            col = _SIGNS[int(rng.integers(len(_SIGNS)))]
            if rng.random() < 0.5:
                near.ellipse(x + 1, 66, 6, 6, col, M_PAINT, oid)
            else:
                near.rect(x - 6, 58, x + 8, 72, col, M_PAINT, oid)
        elif r < 0.9:
            _tree(near, rng, x, 150, rng.uniform(90, 130), conifer=False, scale=2.0)
        else:
            for bx in np.arange(x, x + rng.uniform(10, 40), 7):
                near.rect(bx, 128, bx + 3, 150, (60, 60, 62), M_METAL, near.new_id())
        x += rng.uniform(40, 140)
    return [far, mid, near]


def _railway_scene(rng, lengths):
    cv2 = optional_import("cv2")

    far, mid, near = (_Layer(lengths[0], 0.12, 6.0), _Layer(lengths[1], 1.0, 1.2),
                      _Layer(lengths[2], 1.5, 0.4))
    # two mountain ridges (random walks), snow-capped above a line
    for k, (lo, hi, col) in enumerate([(25, 70, (110, 125, 140)), (50, 88, (85, 105, 95))]):
        n = far.length // 8 + 2
        walk = np.cumsum(rng.standard_normal(n)) * 3.5
        walk = cv2.GaussianBlur(walk.reshape(1, -1), (0, 0), 2).ravel()
        walk = lo + (walk - walk.min()) / (np.ptp(walk) + 1e-9) * (hi - lo)
        ridge = np.interp(np.arange(far.length), np.arange(n) * 8, walk)
        rows = np.arange(_HS)[:, None]
        mask = rows >= ridge[None, :]
        far.rgb[mask] = col
        far.alpha[mask] = 255
        far.mat[mask] = M_HILL if k else M_SNOWCAP
        if k == 0:
            far.mat[mask & (rows > ridge[None, :] + 14)] = M_HILL
    # terrain line
    n = mid.length // 40 + 2
    gline = np.interp(np.arange(mid.length), np.arange(n) * 40, 96 + rng.uniform(-8, 8, n))
    rows = np.arange(_HS)[:, None]
    ground = rows >= gline[None, :]
    mid.rgb[ground] = (90, 140, 55)
    mid.alpha[ground] = 255
    mid.mat[ground] = M_GRASS
    x = 0.0
    while x < mid.length:
        kind = rng.choice(["forest", "forest", "field", "house", "lake", "rock", "sparse"])
        w = rng.uniform(40, 160)
        xi = int(np.clip(x, 0, mid.length - 1))
        gy = gline[xi]
        if kind == "forest":
            conif = rng.uniform(0.2, 0.9)
            for tx in np.arange(x, x + w, rng.uniform(4, 9)):
                _tree(mid, rng, tx + rng.uniform(-2, 2), gy + rng.uniform(0, 4), rng.uniform(25, 60),
                      conifer=rng.random() < conif)
        elif kind == "sparse":
            for tx in rng.uniform(x, x + w, int(rng.integers(1, 5))):
                _tree(mid, rng, tx, gy + 2, rng.uniform(20, 55))
        elif kind == "house":
            for hx in np.arange(x + rng.uniform(0, 20), x + w - 20, rng.uniform(30, 60)):
                hw, hh = rng.uniform(16, 34), rng.uniform(10, 22)
                col = [(160, 40, 35), (230, 225, 210), (210, 180, 80), (150, 110, 60)][int(rng.integers(4))]
                oid = mid.new_id()
                mid.rect(hx, gy - hh, hx + hw, gy + 2, _jit(rng, col, 12), M_WALL, oid)
                mid.poly([(hx - 2, gy - hh), (hx + hw / 2, gy - hh - rng.uniform(6, 12)),
                          (hx + hw + 2, gy - hh)], _jit(rng, (60, 55, 55), 15), M_ROOF, oid)
                _window_grid(mid, rng, hx, hx + hw, gy - hh, gy - 2, (50, 60, 75), frame=(240, 240, 235))
        elif kind == "lake":
            mid.rect(x, gy + 3, x + w, _HS, (95, 120, 140), M_WATER, mid.new_id())
        elif kind == "rock":
            pts = [(x, gy + 2)] + [(x + t * w, gy - rng.uniform(5, 30)) for t in (0.2, 0.5, 0.8)] + [(x + w, gy + 2)]
            mid.poly(pts, _jit(rng, (120, 115, 110)), M_ROCK, mid.new_id())
        x += w
    # near: embankment, rails, regular catenary poles, occasional bushes and signs
    near.rect(0, 124, near.length, _HS, (120, 110, 100), M_GROUND, near.new_id())
    near.rect(0, 131, near.length, 133, (60, 55, 50), M_METAL)
    near.rect(0, 139, near.length, 141, (60, 55, 50), M_METAL)
    period = rng.uniform(90, 110)
    for px in np.arange(rng.uniform(0, period), near.length, period):
        px += rng.uniform(-4, 4)
        oid = near.new_id()
        near.rect(px, 12, px + 3, 126, (95, 95, 90), M_METAL, oid)
        near.rect(px - 14, 18, px + 3, 20, (95, 95, 90), M_METAL, oid)
        if rng.random() < 0.15:
            near.rect(px + 6, 100, px + 8, 126, (90, 90, 90), M_METAL, oid)
            near.rect(px + 2, 92, px + 12, 101, _SIGNS[int(rng.integers(len(_SIGNS)))], M_PAINT, oid)
    for bx in rng.uniform(0, near.length, near.length // 70):
        near.ellipse(bx, 124, rng.uniform(5, 14), rng.uniform(4, 9), (70, 120, 45), M_FOLIAGE, near.new_id())
    return [far, mid, near]


def _forest_scene(rng, lengths):
    cv2 = optional_import("cv2")

    far, mid, near = (_Layer(lengths[0], 0.2, 4.0), _Layer(lengths[1], 1.0, 1.0),
                      _Layer(lengths[2], 1.4, 0.35))
    n = far.length // 10 + 2
    walk = cv2.GaussianBlur((np.cumsum(rng.standard_normal(n)) * 3).reshape(1, -1), (0, 0), 2).ravel()
    walk = 40 + (walk - walk.min()) / (np.ptp(walk) + 1e-9) * 35
    ridge = np.interp(np.arange(far.length), np.arange(n) * 10, walk)
    rows = np.arange(_HS)[:, None]
    mask = rows >= ridge[None, :]
    far.rgb[mask] = (70, 95, 80)
    far.alpha[mask] = 255
    far.mat[mask] = M_HILL
    for tx in np.arange(0, far.length, 3.0):
        h = rng.uniform(4, 12)
        y = ridge[int(min(tx, far.length - 1))] + 2
        far.poly([(tx, y - h), (tx - 2, y), (tx + 2, y)], (40, 70, 50), M_CONIFER, far.new_id())
    gy = 104
    n = mid.length // 30 + 2
    gline = np.interp(np.arange(mid.length), np.arange(n) * 30, gy + rng.uniform(-6, 6, n))
    ground = rows >= gline[None, :]
    mid.rgb[ground] = (85, 110, 50)
    mid.alpha[ground] = 255
    mid.mat[ground] = M_GRASS
    x = 0.0
    while x < mid.length:
        kind = rng.choice(["dense"] * 4 + ["clearing", "rocks", "sign", "hut", "mixed", "mixed"])
        w = rng.uniform(30, 110)
        g = gline[int(np.clip(x, 0, mid.length - 1))]
        if kind in ("dense", "mixed"):
            conif = rng.uniform(0.4, 0.95) if kind == "dense" else rng.uniform(0.0, 0.4)
            for tx in np.arange(x, x + w, rng.uniform(5, 14)):
                _tree(mid, rng, tx + rng.uniform(-3, 3), g + rng.uniform(0, 5), rng.uniform(45, 100),
                      conifer=rng.random() < conif, scale=rng.uniform(1.0, 2.2))
        elif kind == "clearing":
            for bx in rng.uniform(x, x + w, int(rng.integers(1, 4))):
                mid.ellipse(bx, g, rng.uniform(4, 12), rng.uniform(3, 8), (60, 110, 40), M_FOLIAGE, mid.new_id())
        elif kind == "rocks":
            for rx in rng.uniform(x, x + w, int(rng.integers(1, 4))):
                rw = rng.uniform(8, 25)
                mid.poly([(rx, g + 3), (rx + rw * 0.2, g - rw * 0.5), (rx + rw * 0.7, g - rw * 0.6),
                          (rx + rw, g + 3)], _jit(rng, (125, 120, 112)), M_ROCK, mid.new_id())
        elif kind == "sign":
            oid = mid.new_id()
            mid.rect(x + 5, g - 30, x + 8, g + 2, (100, 75, 50), M_TRUNK, oid)
            mid.rect(x - 3, g - 36, x + 16, g - 26, _SIGNS[int(rng.integers(len(_SIGNS)))], M_PAINT, oid)
            for tx in np.arange(x + 20, x + w, rng.uniform(6, 12)):
                _tree(mid, rng, tx, g + 3, rng.uniform(45, 90), conifer=True)
        else:  # hut
            hw, hh = rng.uniform(20, 40), rng.uniform(14, 24)
            oid = mid.new_id()
            mid.rect(x, g - hh, x + hw, g + 2, _jit(rng, (120, 85, 55)), M_WALL, oid)
            mid.poly([(x - 3, g - hh), (x + hw / 2, g - hh - 10), (x + hw + 3, g - hh)],
                     _jit(rng, (70, 60, 55)), M_ROOF, oid)
            _window_grid(mid, rng, x, x + hw, g - hh, g - 4, (45, 50, 60))
        x += w
    near.rect(0, 126, near.length, _HS, (125, 100, 70), M_GROUND, near.new_id())  # trail
    x = rng.uniform(0, 40)
    while x < near.length:
        r = rng.random()
        if r < 0.3:
            oid = near.new_id()
            tw = rng.uniform(6, 16)
            near.rect(x, 0, x + tw, 130, _jit(rng, (70, 55, 45), 15), M_TRUNK, oid)
        elif r < 0.8:
            near.ellipse(x, 128, rng.uniform(6, 18), rng.uniform(5, 14), (65, 115, 45), M_FOLIAGE, near.new_id())
        else:
            near.rect(x, 120, x + rng.uniform(20, 50), 127, _jit(rng, (95, 75, 55)), M_TRUNK, near.new_id())
        x += rng.uniform(25, 90)
    return [far, mid, near]


_SCENES = {"urban": _urban_scene, "railway": _railway_scene, "forest": _forest_scene}
_FAR_PARALLAX = {"urban": 0.3, "railway": 0.12, "forest": 0.2}
_NEAR_PARALLAX = {"urban": 1.4, "railway": 1.5, "forest": 1.4}
_BAND = (88, _HS)  # rows where transient objects live (they move with the street layer)


def _seed(*parts) -> np.random.Generator:
    ints = [p if isinstance(p, int) else zlib.crc32(str(p).encode()) for p in parts]
    return np.random.default_rng(ints)


class _Scene:
    """The condition-independent part of a route: three layers and the camera step."""

    def __init__(self, preset: str, n_places: int, seed: int, step: float | None = None):
        self.preset = preset
        self.n_places = n_places
        self.step = (PRESETS[preset]["step"] if step is None else step) * _W
        self.x_end = (n_places - 1) * self.step + _W
        rng = _seed(seed, preset, "scene")
        lengths = [int(p * self.x_end) + 2 * _PAD
                   for p in (_FAR_PARALLAX[preset], 1.0, _NEAR_PARALLAX[preset])]
        self.layers = _SCENES[preset](rng, lengths)
        for layer in self.layers:
            layer.finish(rng)
            layer.prep()  # before any thread bakes it


def _transients(preset: str, length: int, rng) -> _Layer:
    """Per-traverse transient objects: cars and pedestrians (urban), walkers elsewhere."""
    layer = _Layer(length, 1.0, 0.9, y0=_BAND[0], height=_BAND[1] - _BAND[0])
    x = rng.uniform(0, 80)
    gap = {"urban": 60.0, "railway": 500.0, "forest": 260.0}[preset]
    while x < length:
        if preset == "urban" and rng.random() < 0.65:
            w, h = rng.uniform(26, 42), rng.uniform(11, 16)
            base = rng.uniform(128, 138)
            oid = layer.new_id()
            col = _jit(rng, _SIGNS[int(rng.integers(len(_SIGNS)))] if rng.random() < 0.6 else (200, 200, 205), 30)
            layer.rect(x, base - h, x + w, base - 3, col, M_PAINT, oid)
            layer.poly([(x + w * 0.2, base - h), (x + w * 0.3, base - h - 7), (x + w * 0.75, base - h - 7),
                        (x + w * 0.85, base - h)], col, M_PAINT, oid)
            layer.rect(x + w * 0.32, base - h - 6, x + w * 0.72, base - h, (40, 50, 60), M_WINDOW, 0)
            for wx in (x + w * 0.2, x + w * 0.8):
                layer.ellipse(wx, base - 3, 3.5, 3.5, (20, 20, 20), M_METAL)
            layer.rect(x + w - 2, base - h + 1, x + w, base - h + 4, (255, 230, 200), M_LIGHT)
            layer.rect(x, base - h + 1, x + 2, base - h + 4, (230, 30, 30), M_LIGHT)
            x += w + rng.uniform(2, gap)
        else:
            base = rng.uniform(118, 128) if preset == "urban" else rng.uniform(122, 132)
            h = rng.uniform(16, 24)
            oid = layer.new_id()
            col = _jit(rng, _SIGNS[int(rng.integers(len(_SIGNS)))], 30)
            layer.rect(x, base - h * 0.55, x + 5, base - h * 0.15, col, M_PAINT, oid)
            layer.rect(x + 0.5, base - h * 0.15, x + 4.5, base, (40, 40, 60), M_PAINT, oid)
            layer.ellipse(x + 2.5, base - h * 0.7, 2.2, 2.6, (220, 180, 150), M_PAINT, oid)
            x += rng.uniform(5, gap)
    return layer


# ---------------------------------------------------------------------------------------
# Conditions: re-colour and light the strips, then per-frame effects
# ---------------------------------------------------------------------------------------
def _hash01(oid: np.ndarray, salt: int) -> np.ndarray:
    h = oid.astype(np.uint32) * np.uint32(2654435761) + np.uint32(salt & 0xFFFFFFFF)
    h ^= h >> np.uint32(15)
    h *= np.uint32(2246822519)
    h ^= h >> np.uint32(13)
    return (h & np.uint32(0xFFFFFF)).astype(np.float32) / float(0x1000000)


def _bake(layer: _Layer, cond: dict, salt: int):
    """Colour and light ``layer`` under ``cond``.

    Returns
    -------
    rgba : (height, L, 4) uint8
        Colour premultiplied by alpha, and ``255 - alpha`` in channel 3 (what the
        per-frame compositing needs: ``frame * (1 - a) + colour``).
    glow : (height, L) uint8 or None
        Additive halo around lamps, lit windows and car lights.
    """
    cv2 = optional_import("cv2")

    p = layer.prep()
    idx = p["idx"]
    season = _SEASONS[cond["season"]]
    bare_frac = _BARE[cond["season"]]
    rgb = layer.rgb.reshape(-1, 3).astype(np.float32)
    alpha = layer.alpha.ravel().copy()
    for m, variants in season.items():
        if idx[m].size:
            table = np.asarray(variants, np.float32)
            v = (p["var"][m] * len(table)).astype(np.int64)
            rgb[idx[m]] = table[v] * p["texf"][m][:, None]
    fol = idx[M_FOLIAGE]
    branch_px = np.empty(0, np.int64)
    if bare_frac > 0 and fol.size:
        bare = p["fol_bare"] < bare_frac
        if cond["season"] == "spring":  # sparse young leaves rather than bare crowns
            bare &= p["fol_sparse"]
        alpha[fol[bare & ~p["fol_branch"]]] = 0
        branch_px = fol[bare & p["fol_branch"]]
        rgb[branch_px] = (70, 58, 48)
    if cond["change"] > 0:  # objects this traverse does not see (moved, felled, built)
        alpha[p["movable"][_hash01(p["movable_oid"], salt ^ 0x5BD1E995) < cond["change"]]] = 0
    water = idx[M_WATER]
    if cond["season"] in _SNOW:
        rgb[p["snow"]] = np.float32(236), np.float32(239), np.float32(246)
        rgb[p["snow"]] *= p["snow_f"]
        rgb[branch_px[::2]] = (225, 228, 235)
        rgb[water] = (200, 205, 212)
    elif water.size:
        rgb[water] = 0.5 * rgb[water] + 0.5 * np.asarray(cond["sky"][1], np.float32) / max(cond["gain"], 0.05)
    if cond["wet"]:
        rgb[p["wet"]] *= 0.6
    light = np.asarray(cond["tint"], np.float32) * cond["gain"]
    if cond["shading"]:
        rgb *= (1.0 + cond["shading"] * p["shade"])[:, None]
    rgb *= light
    emis = None
    if cond["lights"] or cond["lamps"] or cond["car_lights"]:
        emis = np.zeros(alpha.shape, np.float32)
        if cond["lights"]:
            w = idx[M_WINDOW]
            lit = _hash01(p["win_oid"], salt) < cond["lights"]
            warm = _hash01(p["win_oid"][lit], salt + 1)[:, None]
            rgb[w[lit]] = np.asarray((235, 190, 110), np.float32) + warm * np.asarray((20, 40, 60), np.float32)
            emis[w[lit]] = 0.35
        if cond["lamps"]:
            rgb[idx[M_LAMP]] = (255, 240, 200)
            emis[idx[M_LAMP]] = 3.0 * cond["lamps"]
        if cond["car_lights"]:
            lights = idx[M_LIGHT]
            rgb[lights] = layer.rgb.reshape(-1, 3)[lights]
            emis[lights] = 1.5 * cond["car_lights"]
        emis[alpha == 0] = 0
    fog = 1.0 - math.exp(-cond["fog"] * layer.depth * 2.0)
    if fog > 0:
        rgb *= 1.0 - fog
        rgb += np.asarray(cond["fog_col"], np.float32) * (min(1.0, cond["gain"] * 1.1) * fog)
    np.clip(rgb, 0, 255, out=rgb)
    a = alpha.astype(np.float32) * (1.0 / 255.0)
    rgb *= a[:, None]
    out = np.empty((layer.height, layer.length, 4), np.uint8)
    out[..., :3] = rgb.reshape(layer.height, layer.length, 3)
    out[..., 3] = 255 - alpha.reshape(layer.height, layer.length)
    glow = None
    if emis is not None and emis.any():
        g = cv2.GaussianBlur(emis.reshape(layer.height, layer.length), (0, 0), 5.0)
        glow = np.clip(g * 120.0, 0, 255).astype(np.uint8)
    return out, glow


def _sky(length: int, cond: dict, rng) -> np.ndarray:
    """Sky strip (HS, L, 3) uint8: vertical gradient and clouds."""
    cv2 = optional_import("cv2")

    t = (np.arange(_HS, dtype=np.float32) / (_HS * 0.75)).clip(0, 1)[:, None, None]
    top, hor = (np.asarray(c, np.float32) for c in cond["sky"])
    sky = np.broadcast_to(top * (1 - t) + hor * t, (_HS, length, 3)).copy()
    if cond["clouds"] > 0:
        n = rng.standard_normal((_HS // 12 + 2, length // 24 + 2)).astype(np.float32)
        n = cv2.resize(n, (length, _HS), interpolation=cv2.INTER_CUBIC)
        n += 0.4 * cv2.resize(rng.standard_normal((_HS // 4 + 2, length // 8 + 2)).astype(np.float32),
                              (length, _HS), interpolation=cv2.INTER_LINEAR)
        thresh = 1.2 - 2.0 * cond["clouds"]
        c = np.clip((n - thresh) * 0.8, 0, 1)[..., None] * 0.9
        sky = sky * (1 - c) + np.asarray(cond["cloud_col"], np.float32) * c
    return np.clip(sky, 0, 255).astype(np.uint8)


def _warp(strip: np.ndarray, cx: float, cy: float, scale: float, roll: float, border, value=0):
    """Crop a (H, W) view centred at (cx, cy) of ``strip`` at ``scale`` and ``roll`` (rad)."""
    cv2 = optional_import("cv2")

    half = int((_W / scale) * 0.75 + 4)
    x0 = max(int(cx) - half, 0)
    x1 = min(int(cx) + half, strip.shape[1])
    view = strip[:, x0:x1]
    c, s = math.cos(roll) / scale, math.sin(roll) / scale
    m = np.array([[c, -s, cx - x0 - (c * _W / 2 - s * _H / 2)],
                  [s, c, cy - (s * _W / 2 + c * _H / 2)]], np.float64)
    return cv2.warpAffine(view, m, (_W, _H), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                          borderMode=border, borderValue=value)


def _over_band(base: np.ndarray, top: np.ndarray) -> None:
    """Composite premultiplied ``top`` over premultiplied ``base`` in place (same shape)."""
    inv_t = top[..., 3:4].astype(np.float32) * (1.0 / 255.0)
    rgb = base[..., :3] * inv_t + top[..., :3]
    inv = (base[..., 3:4].astype(np.float32) * inv_t)
    base[..., :3] = np.clip(rgb, 0, 255)
    base[..., 3:4] = np.clip(inv + 0.5, 0, 255)


class _Renderer:
    """Renders views of one scene under one condition (one traverse)."""

    def __init__(self, scene: _Scene, cond_name: str, cond: dict, seed: int):
        cv2 = optional_import("cv2")

        self.cond = cond
        rng = _seed(seed, scene.preset, "traverse", cond_name)
        self.rng = rng
        salt = int(rng.integers(1 << 30))
        far, mid, near = scene.layers
        mid_rgba, mid_glow = _bake(mid, cond, salt)
        trans_rgba, trans_glow = _bake(_transients(scene.preset, mid.length, rng), cond, salt)
        _over_band(mid_rgba[_BAND[0]:], trans_rgba)
        if trans_glow is not None:
            if mid_glow is None:
                mid_glow = np.zeros(mid_rgba.shape[:2], np.uint8)
            band = mid_glow[_BAND[0]:]
            band[...] = np.minimum(band.astype(np.uint16) + trans_glow, 255)
        self.baked = [(far.parallax,) + _bake(far, cond, salt), (mid.parallax, mid_rgba, mid_glow),
                      (near.parallax,) + _bake(near, cond, salt)]
        self.sky = _sky(int(0.05 * scene.x_end) + 2 * _PAD, cond, rng)
        self.banks = self._effect_banks(rng)
        yy, xx = np.mgrid[0:_H, 0:_W].astype(np.float32)
        if cond["headlight"]:
            d = ((xx - _W * 0.5) / (_W * 0.45)) ** 2 + ((yy - _H * 0.85) / (_H * 0.6)) ** 2
            hl = (0.01 + 0.9 * np.exp(-d * 2.5)).astype(np.float32)
            self.headlight = cv2.cvtColor(hl, cv2.COLOR_GRAY2RGB)
        if cond["glare"] is not None:
            gx, gy = cond["glare"]
            d2 = (xx - gx * _W) ** 2 + (yy - gy * _H) ** 2
            g = np.exp(-d2 / (2 * 14.0 ** 2)) * 230 + np.exp(-d2 / (2 * 45.0 ** 2)) * 60
            self.glare = (g[..., None] * np.asarray((1.0, 0.85, 0.6), np.float32)).astype(np.float32)
        self.glow_col = np.asarray((1.0, 0.9, 0.7), np.float32)
        self._cv2 = cv2

    def _effect_banks(self, rng, n=12):
        cv2 = optional_import("cv2")

        cond = self.cond
        banks = {"noise": rng.standard_normal((n, _H, _W, 3), dtype=np.float32) * np.float32(cond["noise"])}
        if cond["rain"] > 0 or cond["snowfall"] > 0:
            keep, add = [], []
            level = 200.0 * min(1.0, cond["gain"] * 1.5) if cond["rain"] else 245.0
            for _ in range(n):
                pts = (rng.random((_H, _W)) < 0.012 * max(cond["rain"], cond["snowfall"])).astype(np.float32)
                if cond["rain"] > 0:
                    k = np.zeros((9, 9), np.float32)
                    cv2.line(k, (3, 0), (5, 8), 1.0, 1)
                    k = np.clip(cv2.filter2D(pts, -1, k), 0, 1)
                else:
                    k = np.clip(cv2.GaussianBlur(pts, (0, 0), 0.7) * 3, 0, 1)
                k3 = cv2.cvtColor(k * np.float32(0.45), cv2.COLOR_GRAY2RGB)
                keep.append(1.0 - k3)
                add.append(k3 * np.float32(level))
            banks["streak_keep"], banks["streak_add"] = keep, add
        return banks

    def view(self, cx: float, dy: float = 0.0, scale: float = 1.0, roll: float = 0.0) -> np.ndarray:
        """Render the (H, W, 3) uint8 RGB view centred on ``cx`` (street-layer pixels)."""
        cv2 = self._cv2
        cond, rng = self.cond, self.rng
        cy = _HS / 2 + dy
        rep = cv2.BORDER_REPLICATE
        frame = _warp(self.sky, 0.05 * cx + _PAD, cy, scale, roll, rep).astype(np.float32)
        glow_sum = None
        for parallax, rgba, glow in self.baked:
            px = parallax * cx + _PAD
            v = _warp(rgba, px, cy, scale, roll, rep)
            inv = cv2.cvtColor(np.ascontiguousarray(v[..., 3]), cv2.COLOR_GRAY2RGB)
            frame = cv2.multiply(frame, inv, scale=1.0 / 255.0, dtype=cv2.CV_32F)
            frame = cv2.add(frame, cv2.cvtColor(v, cv2.COLOR_RGBA2RGB), dtype=cv2.CV_32F)
            if glow is not None:
                g = _warp(glow, px, cy, scale, roll, cv2.BORDER_CONSTANT)
                glow_sum = g if glow_sum is None else cv2.add(glow_sum, g)
        if cond["headlight"]:
            frame = cv2.multiply(frame, self.headlight)
        if glow_sum is not None:
            g3 = cv2.cvtColor(glow_sum, cv2.COLOR_GRAY2RGB)
            frame = cv2.add(frame, cv2.multiply(g3, (1.0, 0.9, 0.7, 0.0), dtype=cv2.CV_32F))
        if cond["glare"] is not None:
            frame = cv2.add(frame, self.glare)
        if "streak_keep" in self.banks:
            j = int(rng.integers(len(self.banks["streak_keep"])))
            frame = cv2.add(cv2.multiply(frame, self.banks["streak_keep"][j]), self.banks["streak_add"][j])
        if cond["motion"]:  # long exposure while driving: horizontal smear
            frame = cv2.blur(frame, (int(cond["motion"]), 1))
        if cond["blur"] > 0:
            frame = cv2.GaussianBlur(frame, (0, 0), cond["blur"])
        for _ in range(int(rng.poisson(cond["drops"])) if cond["drops"] else 0):
            r = int(rng.integers(4, 12))
            x, y = int(rng.integers(0, _W)), int(rng.integers(0, _H))
            y0, y1, x0, x1 = max(y - r, 0), min(y + r, _H), max(x - r, 0), min(x + r, _W)
            patch = frame[y0:y1, x0:x1]
            if patch.size:
                frame[y0:y1, x0:x1] = cv2.GaussianBlur(patch, (0, 0), 3.0) * 1.05
        c, s = cond["contrast"], cond["saturation"]
        if c != 1.0 or s != 1.0:
            mean = float(np.mean(cv2.mean(frame)[:3]))
            mix = c * (s * np.eye(3) + (1 - s) / 3.0)
            frame = cv2.transform(frame, np.hstack([mix, np.full((3, 1), (1 - c) * mean)]))
        if cond["gamma"] != 1.0:
            frame = cv2.pow(cv2.max(frame, 0.0) * np.float32(1.0 / 255.0), cond["gamma"]) * np.float32(255.0)
        noise = self.banks["noise"][int(rng.integers(len(self.banks["noise"])))]
        return cv2.add(frame, noise, dtype=cv2.CV_8U)  # rounds and saturates to 0..255


# ---------------------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------------------
def _check_preset(preset) -> str:
    if not isinstance(preset, str) or preset not in PRESETS:
        raise ValueError(f"unknown world preset {preset!r}; expected one of {sorted(PRESETS)}")
    return preset


def _check_seed(seed) -> int:
    from .._validation import check_seed

    if isinstance(seed, np.random.SeedSequence):
        raise TypeError(f"seed must be a non-negative integer; got {seed!r}")
    return check_seed(seed)


_JPEG_QUALITY = 92


def _write_image(path: Path, rgb: np.ndarray) -> None:
    """Write an RGB uint8 image as JPEG (quality 92; lossless PNG would be 5x larger
    and 8x slower to encode, because of the sensor noise)."""
    cv2 = optional_import("cv2")

    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, _JPEG_QUALITY])
    if not ok:  # pragma: no cover
        raise OSError(f"cannot encode {path}")
    buf.tofile(path)


def _write_meta(folder: Path, meta: dict) -> None:
    (folder / "dataset.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")


def _target(root, name: str, key: str) -> Path:
    base = cache_dir("worlds") if root is None else Path(root).expanduser()
    return base / f"{name}-{key[:12]}"


def _run_parallel(fn, jobs) -> list:
    """Run ``fn(*job)`` for every job on up to ``os.cpu_count()`` threads (at most 4).

    cv2 and large NumPy operations release the GIL; cv2's own thread pool is switched
    off meanwhile (its per-call overhead exceeds the gain on 160x120 images). Returns
    the results in the order of ``jobs``.
    """
    cv2 = optional_import("cv2")
    from concurrent.futures import ThreadPoolExecutor

    workers = max(1, min(len(jobs), os.cpu_count() or 1, 4))
    previous = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        if workers == 1:
            return [fn(*job) for job in jobs]
        with ThreadPoolExecutor(workers) as pool:
            return [f.result() for f in [pool.submit(fn, *job) for job in jobs]]
    finally:
        cv2.setNumThreads(previous)


def _traverse_views(scene: _Scene, cond_name: str, cond: dict, seed: int):
    """Yield the (H, W, 3) uint8 view of every place of one traverse, in place order.

    The traverse's camera pose is the preset's random part (along-route offset up to
    ``offset`` steps, lateral offset up to ``zoom``, height and roll) plus the
    condition's own deterministic pose (``pose_scale``, ``pose_dy`` in pixels,
    ``pose_roll`` in degrees, ``pose_shift`` in steps): traverses driven on another
    lane or with the camera re-mounted.
    """
    renderer = _Renderer(scene, cond_name, cond, seed)
    rng = _seed(seed, scene.preset, "camera", cond_name)
    spec = PRESETS[scene.preset]
    ox = (rng.uniform(-1, 1) * spec["offset"] + cond["pose_shift"]) * scene.step  # along-route offset
    s0 = 1.0 + rng.uniform(-1, 1) * spec["zoom"] + cond["pose_scale"]  # lateral offset: closer / farther
    dy0, roll0 = rng.uniform(-3, 3) + cond["pose_dy"], rng.uniform(-1.0, 1.0) + cond["pose_roll"]
    ph = rng.uniform(0, 2 * np.pi, 3)
    for i in range(scene.n_places):
        jitter = scene.step * (0.5 * spec["offset"] * math.sin(2 * math.pi * i / 37 + ph[0])
                               + rng.normal(0, spec["jitter"]))
        cx = _W / 2 + i * scene.step + ox + jitter
        scale = s0 + 0.015 * math.sin(2 * math.pi * i / 53 + ph[1])
        dy = dy0 + 1.5 * math.sin(2 * math.pi * i / 29 + ph[2])
        yield renderer.view(cx, dy, scale, math.radians(roll0 + rng.normal(0, 0.3)))


def _render_traverse(scene: _Scene, cond_name: str, cond: dict, seed: int, folder: Path) -> None:
    """Render one condition (one traverse) of a route into ``folder``."""
    folder.mkdir()
    width = max(5, len(str(scene.n_places - 1)))
    for i, img in enumerate(_traverse_views(scene, cond_name, cond, seed)):
        _write_image(folder / f"{i:0{width}d}.jpg", img)


def _render_once(target: Path, render) -> Dataset:
    """The dataset at ``target``, rendered by ``render()`` unless it is there already,
    another process rendered it while this one waited for the entry's lock, or the
    published cache provides it (:func:`hopslite.data.mirror.fetch_entry`)."""
    marker = target / "dataset.json"  # written last: the folder is complete
    if not marker.is_file():
        with entry_lock(target):
            if not marker.is_file() and not (fetch_entry(target, "folder") and marker.is_file()):
                render()
    return Dataset(target)


def render_world(preset: str, n_places: int, seed: int = 0, root=None) -> Dataset:
    """Render (or reuse) a procedural route of ``n_places`` places under every condition.

    Parameters
    ----------
    preset : str
        ``"urban"`` (RobotCar-like: sunny, overcast, overcast2, dusk, night, rain;
        tolerance 2), ``"railway"`` (Nordland-like: spring, summer, fall, winter;
        tolerance 0) or ``"forest"`` (SFU-Mountain-like: dry, dusk, jan, nov, sept,
        wet, night; tolerance 1). See :data:`PRESETS`.
    n_places : int
        Places on the route (>= 1); each condition holds one image per place.
    seed : int
        Seed of the scene and of every traverse (non-negative). Same arguments, same
        bytes.
    root : path, optional
        Data root to render into; default ``cache_dir("worlds")``. The dataset folder
        is ``<root>/<preset>-<n_places>-s<seed>-<key>``, the key a content hash of
        the arguments and :data:`GENERATOR_VERSION`.

    Returns
    -------
    Dataset
        ``kind="sequence"``, conditions of the preset, :data:`IMAGE_SIZE` RGB PNGs.
        A second call with the same arguments returns the cached render at once.
    """
    preset = _check_preset(preset)
    n_places = check_positive_int(n_places, "n_places")
    seed = _check_seed(seed)
    spec = PRESETS[preset]
    name = f"{preset}-{n_places}-s{seed}"
    key = content_key("world", GENERATOR_VERSION, preset, n_places, seed, IMAGE_SIZE,
                      {k: v for k, v in spec.items() if k != "params"},
                      {c: spec["params"][c] for c in spec["conditions"]})
    target = _target(root, name, key)
    return _render_once(target, lambda: _render_world_into(target, preset, n_places, seed, key))


def _render_world_into(target: Path, preset: str, n_places: int, seed: int, key: str) -> None:
    spec = PRESETS[preset]
    scene = _Scene(preset, n_places, seed)
    with atomic_dir(target) as tmp:
        jobs = [(scene, c, spec["params"][c], seed, tmp / c) for c in spec["conditions"]]
        _run_parallel(_render_traverse, jobs)
        _write_meta(tmp, {
            "name": target.name,
            "kind": "sequence",
            "conditions": list(spec["conditions"]),
            "tolerance": spec["tolerance"],
            "image_size": list(IMAGE_SIZE),
            "places": n_places,
            "source": f"hopslite.data.world procedural generator v{GENERATOR_VERSION}: "
                      f"preset {preset!r} ({spec['description']}), seed {seed}, "
                      f"camera step {spec['step']} of the view width per place",
            "license": "CC0-1.0 (generated)",
            "generator": {"module": "hopslite.data.world", "version": GENERATOR_VERSION,
                          "preset": preset, "n_places": n_places, "seed": seed,
                          "step": spec["step"], "key": key},
        })


_LANDMARK_REF_CONDITIONS = {
    "urban": ("sunny", "overcast", "overcast2", "dusk", "rain"),
    "railway": ("spring", "summer", "fall", "winter"),
    "forest": ("dry", "sept", "wet", "nov", "dusk"),
}

#: Version of the landmark generator (``render_landmarks``), part of its cache key:
#: 2 draws the one query of a landmark like its references (GLDv2 micro's protocol).
LANDMARK_VERSION = 2


def _landmark_view(rng: np.random.Generator, preset: str) -> dict:
    """Draw the photograph conditions of one view of a landmark of ``preset``.

    Every view, reference or query, is drawn from this one distribution: a condition
    of ``_LANDMARK_REF_CONDITIONS[preset]`` (never night), a horizontal offset within
    a quarter of the view width (``dx``, pixels), a vertical offset within 5 pixels
    (``dy``), a zoom in [0.9, 1.15] and a roll within 3 degrees.
    """
    return {"condition": str(rng.choice(_LANDMARK_REF_CONDITIONS[preset])),
            "dx": float(rng.uniform(-0.25, 0.25) * _W), "dy": float(rng.uniform(-5, 5)),
            "scale": float(rng.uniform(0.9, 1.15)), "roll": float(rng.uniform(-3, 3))}


def _landmark_plan(seed: int, lab: int) -> dict:
    """What landmark ``lab`` of ``render_landmarks(..., seed)`` shows, before rendering.

    A landmark is photographed 8 to 10 times from one distribution
    (:func:`_landmark_view`); one photograph, chosen at random, is held out as the
    query and the other 7 to 9 are the references (GLDv2 micro: one query per
    landmark, from the same collection as its references).

    Returns
    -------
    dict with ``preset``, ``scene_seed``, ``references`` and ``queries`` (lists of
    view dicts, one query), ``held_out`` (the query's index among the drawn views)
    and ``renderer_seeds`` {condition: seed}.
    """
    rng = _seed(seed, "landmark", lab)
    preset = str(rng.choice(["urban", "urban", "urban", "forest", "railway"]))
    scene_seed = int(rng.integers(1 << 31))
    views = [_landmark_view(rng, preset) for _ in range(int(rng.integers(8, 11)))]
    held_out = int(rng.integers(len(views)))
    conditions = sorted({v["condition"] for v in views})
    return {"preset": preset, "scene_seed": scene_seed,
            "references": views[:held_out] + views[held_out + 1:], "queries": [views[held_out]],
            "held_out": held_out,
            "renderer_seeds": {c: int(rng.integers(1 << 31)) for c in conditions}}


def landmark_views(n_landmarks: int, seed: int = 0) -> dict[str, dict[str, np.ndarray]]:
    """How every photograph of ``render_landmarks(n_landmarks, seed)`` was taken.

    Read from the generator's plan (no image is rendered), in the order of the
    dataset's images (:meth:`Dataset.labels`: by landmark, then by view), so that row i
    describes image i of its split.

    Parameters
    ----------
    n_landmarks : int
        Number of landmarks (>= 1), as given to :func:`render_landmarks`.
    seed : int
        Its seed.

    Returns
    -------
    dict split -> dict of (N,) arrays for ``"references"`` and ``"queries"``:
    ``label`` (int64), ``preset`` and ``condition`` (str), ``dx``, ``dy`` (pixels),
    ``scale`` and ``roll`` (degrees) (float64).
    """
    n_landmarks = check_positive_int(n_landmarks, "n_landmarks")
    seed = _check_seed(seed)
    rows = {"references": [], "queries": []}
    for lab in range(n_landmarks):
        plan = _landmark_plan(seed, lab)
        for split, out in rows.items():
            out += [dict(v, label=lab, preset=plan["preset"]) for v in plan[split]]
    kinds = {"label": np.int64, "preset": str, "condition": str, "dx": np.float64, "dy": np.float64,
             "scale": np.float64, "roll": np.float64}
    return {split: {key: np.array([v[key] for v in views], dtype=kind) for key, kind in kinds.items()}
            for split, views in rows.items()}


def _render_landmark(seed: int, lab: int, root: Path) -> tuple[int, int]:
    """Render landmark ``lab`` into ``root/references/<lab>`` and ``root/queries/<lab>``.

    Every landmark draws from its own stream (``seed``, ``lab``; see
    :func:`_landmark_plan`), so landmarks can be rendered in any order or in parallel
    with the same bytes. Returns the numbers of reference and query views written.
    """
    plan = _landmark_plan(seed, lab)
    preset = plan["preset"]
    scene = _Scene(preset, 6, plan["scene_seed"], step=0.25)
    centre = _W / 2 + 2.5 * 0.25 * _W
    renderers = {c: _Renderer(scene, c, PRESETS[preset]["params"][c], s)
                 for c, s in plan["renderer_seeds"].items()}
    for split in ("references", "queries"):
        folder = root / split / f"{lab:05d}"
        folder.mkdir(parents=True)
        for j, v in enumerate(plan[split]):
            img = renderers[v["condition"]].view(centre + v["dx"], v["dy"], v["scale"], math.radians(v["roll"]))
            _write_image(folder / f"{j:02d}.jpg", img)
    return len(plan["references"]), len(plan["queries"])


def render_landmarks(n_landmarks: int, seed: int = 0, root=None) -> Dataset:
    """Render (or reuse) a Google-Landmarks-v2-micro-like unstructured set.

    Every landmark is its own small scene (urban 60 %, forest 20 %, railway 20 %),
    photographed 8 to 10 times from one distribution (a day condition of its preset,
    dusk and the railway's snowy winter included, never night; near-frontal
    viewpoints: offsets within a quarter view, zoom 0.9-1.15, roll up to 3 degrees).
    One photograph per landmark, chosen at random, is held out as its query
    (``queries``); the other 7 to 9 are its ``references``, as in GLDv2 micro (one
    query per landmark, drawn from the same collection).

    Parameters
    ----------
    n_landmarks : int
        Number of landmarks (>= 1).
    seed : int
        Non-negative seed.
    root : path, optional
        Data root to render into (default ``cache_dir("worlds")``); the folder is
        ``<root>/landmarks-<n>-s<seed>-<key>``.

    Returns
    -------
    Dataset
        ``kind="landmarks"``, conditions ``("references", "queries")``, images in
        ``<condition>/<label:05d>/<view:02d>.jpg``; labels are 0..n_landmarks-1.
    """
    n_landmarks = check_positive_int(n_landmarks, "n_landmarks")
    seed = _check_seed(seed)
    name = f"landmarks-{n_landmarks}-s{seed}"
    key = content_key("landmarks", GENERATOR_VERSION, LANDMARK_VERSION, n_landmarks, seed, IMAGE_SIZE,
                      {p: PRESETS[p]["params"] for p in PRESETS})
    target = _target(root, name, key)
    return _render_once(target, lambda: _render_landmarks_into(target, n_landmarks, seed, key))


def _render_landmarks_into(target: Path, n_landmarks: int, seed: int, key: str) -> None:
    with atomic_dir(target) as tmp:
        views = _run_parallel(_render_landmark, [(seed, lab, tmp) for lab in range(n_landmarks)])
        counts = {"references": sum(r for r, _ in views), "queries": sum(q for _, q in views)}
        _write_meta(tmp, {
            "name": target.name,
            "kind": "landmarks",
            "conditions": ["references", "queries"],
            "tolerance": 0,
            "image_size": list(IMAGE_SIZE),
            "places": n_landmarks,
            "images": counts,
            "source": f"hopslite.data.world.render_landmarks, procedural landmarks (world generator "
                      f"v{GENERATOR_VERSION}, landmark generator v{LANDMARK_VERSION}), seed {seed}",
            "license": "CC0-1.0 (generated)",
            "generator": {"module": "hopslite.data.world", "function": "render_landmarks",
                          "version": GENERATOR_VERSION,
                          "landmark_version": LANDMARK_VERSION, "n_landmarks": n_landmarks, "seed": seed, "key": key},
        })
    return Dataset(target)
