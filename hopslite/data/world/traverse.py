"""One traverse of a route: the scene's layers under a condition, seen by a moving camera.

A condition re-colours and lights a scene's layers (:func:`_bake`: seasons, bare trees,
snow, wet ground, lit windows and lamps, fog) in front of its sky (:func:`_sky`);
:class:`_Renderer` composes a camera view from them with the per-frame effects (rain
streaks and lens drops, blur, contrast, sensor noise, glare, a headlight), and
:func:`_traverse_views` moves the camera along the route, with the traverse's pose.
"""

from __future__ import annotations

import math

import numpy as np

from ..._optional import optional_import
from .canvas import (
    _H,
    _HS,
    _PAD,
    _W,
    M_FOLIAGE,
    M_LAMP,
    M_LIGHT,
    M_WATER,
    M_WINDOW,
    _hash01,
    _Layer,
)
from .presets import _BARE, _SEASONS, _SNOW, PRESETS
from .scenes import _BAND, _Scene, _seed, _transients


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
        rgb[water] = 0.5 * rgb[water] + 0.5 * np.asarray(cond["sky"][1], np.float32) / max(
            cond["gain"], 0.05
        )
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
            rgb[w[lit]] = np.asarray((235, 190, 110), np.float32) + warm * np.asarray(
                (20, 40, 60), np.float32
            )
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
        n += 0.4 * cv2.resize(
            rng.standard_normal((_HS // 4 + 2, length // 8 + 2)).astype(np.float32),
            (length, _HS),
            interpolation=cv2.INTER_LINEAR,
        )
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
    m = np.array(
        [[c, -s, cx - x0 - (c * _W / 2 - s * _H / 2)], [s, c, cy - (s * _W / 2 + c * _H / 2)]],
        np.float64,
    )
    return cv2.warpAffine(
        view,
        m,
        (_W, _H),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=border,
        borderValue=value,
    )


def _over_band(base: np.ndarray, top: np.ndarray) -> None:
    """Composite premultiplied ``top`` over premultiplied ``base`` in place (same shape)."""
    inv_t = top[..., 3:4].astype(np.float32) * (1.0 / 255.0)
    rgb = base[..., :3] * inv_t + top[..., :3]
    inv = base[..., 3:4].astype(np.float32) * inv_t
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
        _over_band(mid_rgba[_BAND[0] :], trans_rgba)
        if trans_glow is not None:
            if mid_glow is None:
                mid_glow = np.zeros(mid_rgba.shape[:2], np.uint8)
            band = mid_glow[_BAND[0] :]
            band[...] = np.minimum(band.astype(np.uint16) + trans_glow, 255)
        self.baked = [
            (far.parallax,) + _bake(far, cond, salt),
            (mid.parallax, mid_rgba, mid_glow),
            (near.parallax,) + _bake(near, cond, salt),
        ]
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
            g = np.exp(-d2 / (2 * 14.0**2)) * 230 + np.exp(-d2 / (2 * 45.0**2)) * 60
            self.glare = (g[..., None] * np.asarray((1.0, 0.85, 0.6), np.float32)).astype(
                np.float32
            )
        self.glow_col = np.asarray((1.0, 0.9, 0.7), np.float32)
        self._cv2 = cv2

    def _effect_banks(self, rng, n=12):
        cv2 = optional_import("cv2")

        cond = self.cond
        banks = {
            "noise": rng.standard_normal((n, _H, _W, 3), dtype=np.float32)
            * np.float32(cond["noise"])
        }
        if cond["rain"] > 0 or cond["snowfall"] > 0:
            keep, add = [], []
            level = 200.0 * min(1.0, cond["gain"] * 1.5) if cond["rain"] else 245.0
            for _ in range(n):
                pts = (rng.random((_H, _W)) < 0.012 * max(cond["rain"], cond["snowfall"])).astype(
                    np.float32
                )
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

    def view(
        self, cx: float, dy: float = 0.0, scale: float = 1.0, roll: float = 0.0
    ) -> np.ndarray:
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
            frame = cv2.add(
                cv2.multiply(frame, self.banks["streak_keep"][j]), self.banks["streak_add"][j]
            )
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
            frame = cv2.pow(
                cv2.max(frame, 0.0) * np.float32(1.0 / 255.0), cond["gamma"]
            ) * np.float32(255.0)
        noise = self.banks["noise"][int(rng.integers(len(self.banks["noise"])))]
        return cv2.add(frame, noise, dtype=cv2.CV_8U)  # rounds and saturates to 0..255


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
    ox = (
        rng.uniform(-1, 1) * spec["offset"] + cond["pose_shift"]
    ) * scene.step  # along-route offset
    s0 = (
        1.0 + rng.uniform(-1, 1) * spec["zoom"] + cond["pose_scale"]
    )  # lateral offset: closer / farther
    dy0, roll0 = rng.uniform(-3, 3) + cond["pose_dy"], rng.uniform(-1.0, 1.0) + cond["pose_roll"]
    ph = rng.uniform(0, 2 * np.pi, 3)
    for i in range(scene.n_places):
        jitter = scene.step * (
            0.5 * spec["offset"] * math.sin(2 * math.pi * i / 37 + ph[0])
            + rng.normal(0, spec["jitter"])
        )
        cx = _W / 2 + i * scene.step + ox + jitter
        scale = s0 + 0.015 * math.sin(2 * math.pi * i / 53 + ph[1])
        dy = dy0 + 1.5 * math.sin(2 * math.pi * i / 29 + ph[2])
        yield renderer.view(cx, dy, scale, math.radians(roll0 + rng.normal(0, 0.3)))
