"""The procedural landmarks: an unstructured reference set like Google Landmarks v2 micro.

:func:`render_landmarks` renders every landmark as its own small scene photographed 8
to 10 times, one photograph held out as its query; :func:`landmark_views` says how each
photograph was taken, from the same plan and without rendering.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..._validation import check_positive_int, check_seed
from ..cache import atomic_dir, content_key
from ..datasets import Dataset
from .canvas import _W, IMAGE_SIZE
from .presets import PRESETS
from .render import (
    GENERATOR_VERSION,
    _render_once,
    _run_parallel,
    _target,
    _write_image,
    _write_meta,
)
from .scenes import _Scene, _seed
from .traverse import _Renderer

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
    return {
        "condition": str(rng.choice(_LANDMARK_REF_CONDITIONS[preset])),
        "dx": float(rng.uniform(-0.25, 0.25) * _W),
        "dy": float(rng.uniform(-5, 5)),
        "scale": float(rng.uniform(0.9, 1.15)),
        "roll": float(rng.uniform(-3, 3)),
    }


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
    return {
        "preset": preset,
        "scene_seed": scene_seed,
        "references": views[:held_out] + views[held_out + 1 :],
        "queries": [views[held_out]],
        "held_out": held_out,
        "renderer_seeds": {c: int(rng.integers(1 << 31)) for c in conditions},
    }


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
    seed = check_seed(seed, allow_sequence=False)
    rows = {"references": [], "queries": []}
    for lab in range(n_landmarks):
        plan = _landmark_plan(seed, lab)
        for split, out in rows.items():
            out += [dict(v, label=lab, preset=plan["preset"]) for v in plan[split]]
    kinds = {
        "label": np.int64,
        "preset": str,
        "condition": str,
        "dx": np.float64,
        "dy": np.float64,
        "scale": np.float64,
        "roll": np.float64,
    }
    return {
        split: {key: np.array([v[key] for v in views], dtype=kind) for key, kind in kinds.items()}
        for split, views in rows.items()
    }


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
    renderers = {
        c: _Renderer(scene, c, PRESETS[preset]["params"][c], s)
        for c, s in plan["renderer_seeds"].items()
    }
    for split in ("references", "queries"):
        folder = root / split / f"{lab:05d}"
        folder.mkdir(parents=True)
        for j, v in enumerate(plan[split]):
            img = renderers[v["condition"]].view(
                centre + v["dx"], v["dy"], v["scale"], math.radians(v["roll"])
            )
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
    seed = check_seed(seed, allow_sequence=False)
    name = f"landmarks-{n_landmarks}-s{seed}"
    key = content_key(
        "landmarks",
        GENERATOR_VERSION,
        LANDMARK_VERSION,
        n_landmarks,
        seed,
        IMAGE_SIZE,
        {p: PRESETS[p]["params"] for p in PRESETS},
    )
    target = _target(root, name, key)
    return _render_once(target, lambda: _render_landmarks_into(target, n_landmarks, seed, key))


def _render_landmarks_into(target: Path, n_landmarks: int, seed: int, key: str) -> None:
    with atomic_dir(target) as tmp:
        views = _run_parallel(_render_landmark, [(seed, lab, tmp) for lab in range(n_landmarks)])
        counts = {"references": sum(r for r, _ in views), "queries": sum(q for _, q in views)}
        _write_meta(
            tmp,
            {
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
                "generator": {
                    "module": "hopslite.data.world",
                    "function": "render_landmarks",
                    "version": GENERATOR_VERSION,
                    "landmark_version": LANDMARK_VERSION,
                    "n_landmarks": n_landmarks,
                    "seed": seed,
                    "key": key,
                },
            },
        )
    return Dataset(target)
