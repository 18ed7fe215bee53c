"""The open-country scenes: the railway (Nordland-like) and the forest trail (SFU-Mountain-like).

:func:`_railway_scene` paints snow-capped mountain ridges, a rolling terrain of forest,
fields, houses, lakes and rocks, and the embankment with rails and catenary poles;
:func:`_forest_scene` a wooded ridge, dense and mixed forest with clearings, rocks,
signs and huts, and the trail with trunks and undergrowth. Both draw on a route's
layers (:mod:`~hopslite.data.world.canvas`); their ridges are smoothed random walks.
"""

from __future__ import annotations

import numpy as np

from ..._optional import optional_import
from .canvas import (
    _HS,
    _SIGNS,
    M_CONIFER,
    M_FOLIAGE,
    M_GRASS,
    M_GROUND,
    M_HILL,
    M_METAL,
    M_PAINT,
    M_ROCK,
    M_ROOF,
    M_SNOWCAP,
    M_TRUNK,
    M_WALL,
    M_WATER,
    _jit,
    _Layer,
    _tree,
    _window_grid,
)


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
