"""The urban street scene (RobotCar-like): skyline, buildings and shops, kerbside furniture.

:func:`_urban_scene` paints the far layer (a distant skyline), the middle layer (a row
of buildings with roofs, windows and shop fronts, gaps, street trees and parks over the
pavement, kerb and road) and the near layer (lamp posts, signs, bollards, kerb trees) of
a route's strip (:mod:`~hopslite.data.world.canvas`).
"""

from __future__ import annotations

import numpy as np

from .canvas import (
    _HS,
    _SIGNS,
    M_GRASS,
    M_GROUND,
    M_LAMP,
    M_METAL,
    M_PAINT,
    M_ROOF,
    M_WALL,
    M_WINDOW,
    _jit,
    _Layer,
    _tree,
    _window_grid,
)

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
