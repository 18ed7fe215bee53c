"""The three scene generators (urban street, railway, forest trail) and a route's scene.

Each generator paints the far, middle and near layers of a route's strip
(:mod:`~hopslite.data.world.canvas`); :class:`_Scene` builds them once per (preset,
places, seed), and :func:`_transients` draws a traverse's own cars, pedestrians and walkers.
"""

from __future__ import annotations

import zlib

import numpy as np

from ..._optional import optional_import
from .canvas import (
    _HS,
    _PAD,
    _W,
    M_CONIFER,
    M_FOLIAGE,
    M_GRASS,
    M_GROUND,
    M_HILL,
    M_LAMP,
    M_LIGHT,
    M_METAL,
    M_PAINT,
    M_ROCK,
    M_ROOF,
    M_SNOWCAP,
    M_TRUNK,
    M_WALL,
    M_WATER,
    M_WINDOW,
    _jit,
    _Layer,
    _tree,
    _window_grid,
)
from .presets import PRESETS

_FACADES = [
    (150, 70, 55),
    (190, 170, 140),
    (140, 140, 145),
    (220, 215, 200),
    (70, 80, 110),
    (200, 180, 90),
    (110, 130, 100),
    (170, 110, 80),
    (95, 95, 100),
    (210, 195, 170),
    (120, 60, 50),
    (160, 160, 175),
]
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


def _urban_scene(rng, lengths):
    far, mid, near = (
        _Layer(lengths[0], 0.3, 3.0),
        _Layer(lengths[1], 1.0, 1.0),
        _Layer(lengths[2], 1.4, 0.4),
    )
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
                mid.poly(
                    [(x - 2, top), (x + w / 2, top - rng.uniform(8, 25)), (x + w + 2, top)],
                    _jit(rng, (110, 60, 50), 25),
                    M_ROOF,
                    oid,
                )
            elif roof == 1:  # parapet
                mid.rect(x - 1, top - 3, x + w + 1, top, _jit(rng, (80, 80, 85)), M_ROOF, oid)
            else:
                mid.rect(
                    x + w * 0.2,
                    top - rng.uniform(4, 10),
                    x + w * 0.4,
                    top,
                    (90, 90, 95),
                    M_ROOF,
                    oid,
                )
            shop = rng.random() < 0.5
            ground_h = 20 if shop else 4
            _window_grid(
                mid,
                rng,
                x,
                x + w,
                top,
                gy - ground_h,
                _jit(rng, (55, 65, 85), 15),
                frame=_jit(rng, (230, 230, 225), 20) if rng.random() < 0.5 else None,
            )
            if shop:
                mid.rect(
                    x + 2,
                    gy - 19,
                    x + w - 2,
                    gy - 14,
                    _SIGNS[int(rng.integers(len(_SIGNS)))],
                    M_PAINT,
                    oid,
                )
                sw = mid.new_id()
                mid.rect(x + 3, gy - 12, x + w * 0.7, gy - 2, (60, 75, 90), M_WINDOW, sw)
                mid.rect(
                    x + w * 0.75,
                    gy - 12,
                    x + w * 0.75 + 5,
                    gy,
                    _jit(rng, (70, 50, 40)),
                    M_WALL,
                    oid,
                )
            x += w + (rng.uniform(0, 3) if rng.random() < 0.7 else 0)
        elif kind == "gap":
            w = rng.uniform(10, 40)
            mid.rect(
                x,
                gy - rng.uniform(5, 15),
                x + w,
                gy,
                _jit(rng, (130, 125, 115)),
                M_WALL,
                mid.new_id(),
            )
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

    far, mid, near = (
        _Layer(lengths[0], 0.12, 6.0),
        _Layer(lengths[1], 1.0, 1.2),
        _Layer(lengths[2], 1.5, 0.4),
    )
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
                _tree(
                    mid,
                    rng,
                    tx + rng.uniform(-2, 2),
                    gy + rng.uniform(0, 4),
                    rng.uniform(25, 60),
                    conifer=rng.random() < conif,
                )
        elif kind == "sparse":
            for tx in rng.uniform(x, x + w, int(rng.integers(1, 5))):
                _tree(mid, rng, tx, gy + 2, rng.uniform(20, 55))
        elif kind == "house":
            for hx in np.arange(x + rng.uniform(0, 20), x + w - 20, rng.uniform(30, 60)):
                hw, hh = rng.uniform(16, 34), rng.uniform(10, 22)
                col = [(160, 40, 35), (230, 225, 210), (210, 180, 80), (150, 110, 60)][
                    int(rng.integers(4))
                ]
                oid = mid.new_id()
                mid.rect(hx, gy - hh, hx + hw, gy + 2, _jit(rng, col, 12), M_WALL, oid)
                mid.poly(
                    [
                        (hx - 2, gy - hh),
                        (hx + hw / 2, gy - hh - rng.uniform(6, 12)),
                        (hx + hw + 2, gy - hh),
                    ],
                    _jit(rng, (60, 55, 55), 15),
                    M_ROOF,
                    oid,
                )
                _window_grid(
                    mid, rng, hx, hx + hw, gy - hh, gy - 2, (50, 60, 75), frame=(240, 240, 235)
                )
        elif kind == "lake":
            mid.rect(x, gy + 3, x + w, _HS, (95, 120, 140), M_WATER, mid.new_id())
        elif kind == "rock":
            pts = (
                [(x, gy + 2)]
                + [(x + t * w, gy - rng.uniform(5, 30)) for t in (0.2, 0.5, 0.8)]
                + [(x + w, gy + 2)]
            )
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
            near.rect(
                px + 2, 92, px + 12, 101, _SIGNS[int(rng.integers(len(_SIGNS)))], M_PAINT, oid
            )
    for bx in rng.uniform(0, near.length, near.length // 70):
        near.ellipse(
            bx, 124, rng.uniform(5, 14), rng.uniform(4, 9), (70, 120, 45), M_FOLIAGE, near.new_id()
        )
    return [far, mid, near]


def _forest_scene(rng, lengths):
    cv2 = optional_import("cv2")

    far, mid, near = (
        _Layer(lengths[0], 0.2, 4.0),
        _Layer(lengths[1], 1.0, 1.0),
        _Layer(lengths[2], 1.4, 0.35),
    )
    n = far.length // 10 + 2
    walk = cv2.GaussianBlur(
        (np.cumsum(rng.standard_normal(n)) * 3).reshape(1, -1), (0, 0), 2
    ).ravel()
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
                _tree(
                    mid,
                    rng,
                    tx + rng.uniform(-3, 3),
                    g + rng.uniform(0, 5),
                    rng.uniform(45, 100),
                    conifer=rng.random() < conif,
                    scale=rng.uniform(1.0, 2.2),
                )
        elif kind == "clearing":
            for bx in rng.uniform(x, x + w, int(rng.integers(1, 4))):
                mid.ellipse(
                    bx,
                    g,
                    rng.uniform(4, 12),
                    rng.uniform(3, 8),
                    (60, 110, 40),
                    M_FOLIAGE,
                    mid.new_id(),
                )
        elif kind == "rocks":
            for rx in rng.uniform(x, x + w, int(rng.integers(1, 4))):
                rw = rng.uniform(8, 25)
                mid.poly(
                    [
                        (rx, g + 3),
                        (rx + rw * 0.2, g - rw * 0.5),
                        (rx + rw * 0.7, g - rw * 0.6),
                        (rx + rw, g + 3),
                    ],
                    _jit(rng, (125, 120, 112)),
                    M_ROCK,
                    mid.new_id(),
                )
        elif kind == "sign":
            oid = mid.new_id()
            mid.rect(x + 5, g - 30, x + 8, g + 2, (100, 75, 50), M_TRUNK, oid)
            mid.rect(
                x - 3, g - 36, x + 16, g - 26, _SIGNS[int(rng.integers(len(_SIGNS)))], M_PAINT, oid
            )
            for tx in np.arange(x + 20, x + w, rng.uniform(6, 12)):
                _tree(mid, rng, tx, g + 3, rng.uniform(45, 90), conifer=True)
        else:  # hut
            hw, hh = rng.uniform(20, 40), rng.uniform(14, 24)
            oid = mid.new_id()
            mid.rect(x, g - hh, x + hw, g + 2, _jit(rng, (120, 85, 55)), M_WALL, oid)
            mid.poly(
                [(x - 3, g - hh), (x + hw / 2, g - hh - 10), (x + hw + 3, g - hh)],
                _jit(rng, (70, 60, 55)),
                M_ROOF,
                oid,
            )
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
            near.ellipse(
                x,
                128,
                rng.uniform(6, 18),
                rng.uniform(5, 14),
                (65, 115, 45),
                M_FOLIAGE,
                near.new_id(),
            )
        else:
            near.rect(
                x,
                120,
                x + rng.uniform(20, 50),
                127,
                _jit(rng, (95, 75, 55)),
                M_TRUNK,
                near.new_id(),
            )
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
        lengths = [
            int(p * self.x_end) + 2 * _PAD
            for p in (_FAR_PARALLAX[preset], 1.0, _NEAR_PARALLAX[preset])
        ]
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
            col = _jit(
                rng,
                _SIGNS[int(rng.integers(len(_SIGNS)))] if rng.random() < 0.6 else (200, 200, 205),
                30,
            )
            layer.rect(x, base - h, x + w, base - 3, col, M_PAINT, oid)
            layer.poly(
                [
                    (x + w * 0.2, base - h),
                    (x + w * 0.3, base - h - 7),
                    (x + w * 0.75, base - h - 7),
                    (x + w * 0.85, base - h),
                ],
                col,
                M_PAINT,
                oid,
            )
            layer.rect(
                x + w * 0.32, base - h - 6, x + w * 0.72, base - h, (40, 50, 60), M_WINDOW, 0
            )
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
