"""The cached ``render_world``: a route's traverses written as JPEGs into a cache entry.

:func:`render_world` builds a route's scene (:mod:`~hopslite.data.world.scenes`),
renders every condition's traverse (:mod:`~hopslite.data.world.traverse`), one thread
per condition at a time, and writes it as JPEGs into a cache entry keyed by the
arguments, the preset's settings and :data:`GENERATOR_VERSION`; an entry already there,
rendered by another process meanwhile or fetched from the published cache is reused.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..._optional import optional_import
from ..._validation import check_positive_int, check_seed
from ..cache import atomic_dir, cache_dir, content_key, entry_lock
from ..datasets import Dataset
from ..mirror import fetch_entry
from .canvas import IMAGE_SIZE
from .presets import PRESETS
from .scenes import _Scene
from .traverse import _traverse_views

#: Bump whenever a change alters rendered pixels: it is part of every cache key.
GENERATOR_VERSION = 11


def _check_preset(preset) -> str:
    if not isinstance(preset, str) or preset not in PRESETS:
        raise ValueError(f"unknown world preset {preset!r}; expected one of {sorted(PRESETS)}")
    return preset


_JPEG_QUALITY = 92


def _write_image(path: Path, rgb: np.ndarray) -> None:
    """Write an RGB uint8 image as JPEG (quality 92; lossless PNG would be 5x larger
    and 8x slower to encode, because of the sensor noise)."""
    cv2 = optional_import("cv2")

    ok, buf = cv2.imencode(
        ".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, _JPEG_QUALITY]
    )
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
    seed = check_seed(seed, allow_sequence=False)
    spec = PRESETS[preset]
    name = f"{preset}-{n_places}-s{seed}"
    key = content_key(
        "world",
        GENERATOR_VERSION,
        preset,
        n_places,
        seed,
        IMAGE_SIZE,
        {k: v for k, v in spec.items() if k != "params"},
        {c: spec["params"][c] for c in spec["conditions"]},
    )
    target = _target(root, name, key)
    return _render_once(target, lambda: _render_world_into(target, preset, n_places, seed, key))


def _render_world_into(target: Path, preset: str, n_places: int, seed: int, key: str) -> None:
    spec = PRESETS[preset]
    scene = _Scene(preset, n_places, seed)
    with atomic_dir(target) as tmp:
        jobs = [(scene, c, spec["params"][c], seed, tmp / c) for c in spec["conditions"]]
        _run_parallel(_render_traverse, jobs)
        _write_meta(
            tmp,
            {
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
                "generator": {
                    "module": "hopslite.data.world",
                    "version": GENERATOR_VERSION,
                    "preset": preset,
                    "n_places": n_places,
                    "seed": seed,
                    "step": spec["step"],
                    "key": key,
                },
            },
        )
