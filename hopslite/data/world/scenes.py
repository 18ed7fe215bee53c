"""A route's scene: the layers of its strip, built once, and a traverse's transient objects.

:class:`_Scene` builds the far, middle and near layers of a route once per (preset,
places, seed) with the preset's generator (:mod:`~hopslite.data.world.urban`,
:mod:`~hopslite.data.world.landscapes`), each layer as long as its parallax needs, and
:func:`_transients` draws a traverse's own cars, pedestrians and walkers into the
street layer's band.
"""

from __future__ import annotations

import zlib

import numpy as np

from .canvas import _HS, _PAD, _SIGNS, _W, M_LIGHT, M_METAL, M_PAINT, M_WINDOW, _jit, _Layer
from .landscapes import _forest_scene, _railway_scene
from .presets import PRESETS
from .urban import _urban_scene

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
