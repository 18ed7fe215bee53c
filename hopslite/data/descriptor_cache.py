"""The descriptor cache: an extractor's output on a set of images, kept on disk.

:func:`describe` runs an extractor (:func:`~hopslite.data.extractors.get_extractor`, or
any callable with a ``config``) on a set of images and, with ``cache=True``, keeps the
result under ``cache_dir("descriptors")``, keyed by the images' bytes, the extractor's
name and full configuration, a hash of the weights file and
:data:`hopslite.data.extractors.VERSION`. Two functions skip decoding the images on a
hit:

- :func:`describe_cached`: keyed by what the caller says identifies the images (a
  procedural world's generator key, say) instead of the pixels;
- :func:`describe_files`: the pixel key of :func:`describe` itself, remembered per list
  of image files (their paths, sizes and modification times), so a hit decodes no image
  and a changed file is decoded and keyed by its pixels again.

A miss is computed once across threads and processes (the entry's lock), or fetched
from the published cache (:func:`hopslite.data.mirror.fetch_entry`); a wrong result
(shape, NaN) is neither returned nor stored.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from .._validation import check_positive_int
from . import extractors
from .cache import atomic_path, cache_dir, content_key, entry_lock, save_npy_atomic
from .mirror import fetch_entry

__all__ = ["describe", "describe_cached", "describe_files"]


def _resolve(extractor):
    if isinstance(extractor, str):
        return extractors.get_extractor(extractor)
    if not callable(extractor):
        raise TypeError(
            "extractor must be a name or a callable extractor object; "
            f"got a {type(extractor).__name__}"
        )
    return extractor


def _extractor_parts(extractor) -> tuple:
    if hasattr(extractor, "cache_parts"):
        return tuple(extractor.cache_parts())
    config = getattr(extractor, "config", None)
    if config is None:
        raise TypeError(
            "caching needs an extractor with a .config dict (or .cache_parts()); "
            f"{extractor!r} has neither"
        )
    return (getattr(extractor, "name", type(extractor).__qualname__), config)


def _cache_file(key: str, extractor, cache) -> Path:
    folder = cache_dir("descriptors") if cache is True else Path(cache)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"cache must be True or a folder; {folder} is a file")
    folder.mkdir(parents=True, exist_ok=True)
    name = str(getattr(extractor, "name", type(extractor).__name__))
    # the name becomes part of a file name: keep it inside the cache folder
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", name).lstrip(".") or "extractor"
    return folder / f"{name}-{key[:40]}.npy"


def _accepts_progress(extractor) -> bool:
    import inspect

    try:
        params = inspect.signature(extractor).parameters
    except (TypeError, ValueError):
        return False
    return "progress" in params or any(
        p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()
    )


def _checked_output(out: np.ndarray, n: int | None, extractor) -> np.ndarray:
    """``out`` if it is (n, dim) (each when known) and finite, else a ValueError naming
    the extractor: a wrong result is neither returned nor cached."""
    dim = _dim(extractor)
    if (
        out.ndim != 2
        or (n is not None and out.shape[0] != n)
        or (dim is not None and out.shape[1] != dim)
    ):
        expected = f"({'N' if n is None else n}, {'D' if dim is None else dim})"
        raise ValueError(
            f"the extractor {extractor!r} returned shape {out.shape}; expected {expected}"
        )
    if not np.isfinite(out).all():
        raise ValueError(f"the extractor {extractor!r} returned NaN or inf")
    return out


def _call(extractor, images, batch_size, progress) -> np.ndarray:
    if batch_size is not None and hasattr(extractor, "batch_size"):
        batch_size = check_positive_int(batch_size, "batch_size")
        old, extractor.batch_size = extractor.batch_size, batch_size
        try:
            return _call(extractor, images, None, progress)
        finally:
            extractor.batch_size = old
    if progress is not None and _accepts_progress(extractor):
        return np.asarray(extractor(images, progress=progress), dtype=np.float32)
    return np.asarray(extractor(images), dtype=np.float32)


def _dim(extractor) -> int | None:
    """The extractor's descriptor length when it states one (``.dim``), else None."""
    dim = getattr(extractor, "dim", None)
    return (
        int(dim)
        if isinstance(dim, (int, np.integer)) and not isinstance(dim, bool) and dim > 0
        else None
    )


def _load(path: Path, n: int | None, dim: int | None) -> np.ndarray | None:
    from .cache import load_npy_entry

    # an entry of another shape than the caller needs is a miss, with a warning
    return load_npy_entry(path, n_rows=n, n_cols=dim)


def _describe_once(path: Path, n_images: int | None, dim: int | None, compute) -> np.ndarray:
    """The entry at ``path`` after a miss: computed by ``compute()`` and saved, unless
    another process wrote it while this one waited for the entry's lock or the
    published cache provides it (:func:`hopslite.data.mirror.fetch_entry`)."""
    with entry_lock(path):
        cached = _load(path, n_images, dim)
        if cached is None and fetch_entry(
            path, "npy"
        ):  # the published cache ($HOPSLITE_CACHE_URL)
            cached = _load(path, n_images, dim)  # read back like any entry: a bad copy is a miss
        if cached is not None:
            return cached
        out = compute()
        save_npy_atomic(path, out)
    return out


def describe(
    images,
    extractor="default",
    *,
    cache=None,
    batch_size: int | None = None,
    progress: bool | None = None,
) -> np.ndarray:
    """Describe every image with ``extractor``, optionally through the disk cache.

    Parameters
    ----------
    images : uint8 array (N, H, W) or (N, H, W, 3), or a list of (H, W[, 3]) arrays
        RGB or greyscale images of any size. A single image must be passed as a batch
        of one (``image[None]`` or ``[image]``).
    extractor : str or extractor object
        A name for :func:`~hopslite.data.extractors.get_extractor` (``"default"``,
        ``"efficientnet-lite0"``, ``"patchnorm"``) or an object with
        ``__call__(images) -> (N, D)``.
    cache : None, bool or path
        ``None``/``False``: compute. ``True``: look the result up in (and store it to)
        ``cache_dir("descriptors")``; a path: use that folder instead. The key covers
        every image's bytes and shape, the extractor's name and configuration, the
        weights file's SHA-256 and :data:`~hopslite.data.extractors.VERSION`. Hashing the
        bytes costs little next to describing the images (``benchmarks/bench_timings.py``
        measures a cache hit against the miss that filled it).
    batch_size : int, optional
        Images per forward pass (the extractor's own default otherwise).
    progress : bool, optional
        Show a progress bar (default: only for runs of more than 500 images).

    Returns
    -------
    (N, D) float32 array, one row per image.
    """
    extractor = _resolve(extractor)
    if cache is None or cache is False:
        out = _call(extractor, images, batch_size, progress)
        return _checked_output(out, len(images) if hasattr(images, "__len__") else None, extractor)
    imgs = extractors.as_image_list(images)
    return _describe_by_pixels(
        imgs, _pixel_key(imgs, extractor), extractor, cache, batch_size, progress
    )


def _pixel_key(imgs: list[np.ndarray], extractor) -> str:
    """The cache key of :func:`describe` for ``imgs`` (a list from ``as_image_list``).

    It covers :data:`~hopslite.data.extractors.VERSION` (read at each call), the
    extractor's cache parts (name, configuration and, for the CNN, the weights' hash),
    the number of images and every image's dtype, shape and bytes, image by image, so a
    batch array and a list of the same images share an entry.
    """
    parts = _extractor_parts(extractor)
    return content_key("descriptors", extractors.VERSION, *parts, len(imgs), *imgs)


def _describe_by_pixels(imgs, key: str, extractor, cache, batch_size, progress) -> np.ndarray:
    """The entry of ``key`` (:func:`_pixel_key` of ``imgs``), computed on a miss."""
    path = _cache_file(key, extractor, cache)
    cached = _load(path, len(imgs), _dim(extractor))
    if cached is not None:
        return cached
    return _describe_once(
        path,
        len(imgs),
        _dim(extractor),
        lambda: _checked_output(
            _call(extractor, imgs, batch_size, progress), len(imgs), extractor
        ),
    )


def describe_cached(
    images,
    extractor="default",
    *,
    key_parts,
    cache=True,
    n_images: int | None = None,
    batch_size: int | None = None,
    progress: bool | None = None,
) -> np.ndarray:
    """Like :func:`describe` with the cache, keyed by ``key_parts`` instead of the pixels.

    Use it when the images have a cheaper identity than their bytes (a dataset name, a
    procedural world's seed and parameters, file names with sizes and modification
    times) or when loading them is the expensive part: ``images`` may be a function of
    no arguments that returns them, and it is only called on a cache miss.

    Parameters
    ----------
    images : images as for :func:`describe`, or a callable returning them
    extractor : str or extractor object
    key_parts : JSON-serialisable value, bytes or array, or a tuple of them
        Must identify the images completely: two different image sets with equal
        ``key_parts`` would share a cache entry.
    cache : True or path
        Cache folder (``True``: ``cache_dir("descriptors")``).
    n_images : int, optional
        How many images ``images`` holds, when a callable gives them; a cache entry
        with another row count is a miss. For images given directly it is their count.
        A hit is also checked against the extractor's ``dim`` when it has one.
    batch_size, progress
        As for :func:`describe`.

    Returns
    -------
    (N, D) float32 array.
    """
    extractor = _resolve(extractor)
    if cache is None or cache is False:
        raise ValueError("describe_cached needs cache=True or a folder; use describe otherwise")
    lazy = callable(images) and not isinstance(images, np.ndarray)
    if not lazy:
        images = extractors.as_image_list(images)
        if n_images is not None and check_positive_int(n_images, "n_images") != len(images):
            raise ValueError(f"n_images is {n_images}, but {len(images)} images were given")
        n_images = len(images)
    elif n_images is not None:
        n_images = check_positive_int(n_images, "n_images")
    parts = key_parts if isinstance(key_parts, tuple) else (key_parts,)
    key = content_key(
        "descriptors-by-key", extractors.VERSION, *_extractor_parts(extractor), *parts
    )
    path = _cache_file(key, extractor, cache)
    cached = _load(path, n_images, _dim(extractor))
    if cached is not None:
        return cached

    def compute():
        source = images() if lazy else images
        return _checked_output(_call(extractor, source, batch_size, progress), n_images, extractor)

    return _describe_once(path, n_images, _dim(extractor), compute)


def describe_files(
    images,
    extractor="default",
    *,
    files,
    cache=True,
    batch_size: int | None = None,
    progress: bool | None = None,
) -> np.ndarray:
    """:func:`describe` of images read from ``files``, decoding them only when a file changed.

    The result and the cache entry are those of ``describe(images(), extractor,
    cache=cache)``: the entry is keyed by the pixels. What is saved is the decoding on
    a hit: a small memo (``cache_dir("file-keys")/<key>.json``, or ``file-keys/`` inside
    a ``cache`` folder) remembers, for these files with their sizes and modification
    times, the pixel key that :func:`describe` computed for them. A call whose files
    all have the memo's size and modification time, and whose entry loads with the
    right shape, returns that entry without calling ``images``; any other call (no
    memo, an unreadable one, a missing or bad entry) decodes the images, describes them
    exactly as :func:`describe` does (same key, same entry, same lock) and writes the
    memo again.

    The memo never changes which entry a given set of pixels maps to; it only skips
    the decoding. It assumes that a file rewritten with other pixels changes its size
    or its modification time (to the nanosecond): a file rewritten with the same size
    and the same modification time, e.g. by a copy that preserves timestamps of another
    file of equal size, would not be noticed. Memos are machine-local (they name
    resolved paths) and the published cache (:mod:`hopslite.data.mirror`) does not
    publish them: it copies ``.npy`` entries and dataset folders only.

    Parameters
    ----------
    images : callable of no arguments returning images as for :func:`describe`, or the
        images themselves
        Called only when the files changed (or were never described).
    extractor : str or extractor object
        As for :func:`describe`; it must have a ``config`` (or ``cache_parts()``).
    files : sequence of path-like
        The image files, one per row of the result and in the same order.
    cache : True or path
        Cache folder of the entry (``True``: ``cache_dir("descriptors")``).
    batch_size, progress
        As for :func:`describe`.

    Returns
    -------
    (N, D) float32 array, N = ``len(files)``.

    Raises
    ------
    ValueError
        ``cache`` is None or False, or ``images`` gives another number of images than
        ``files`` names.
    """
    extractor = _resolve(extractor)
    if cache is None or cache is False:
        raise ValueError("describe_files needs cache=True or a folder; use describe otherwise")
    if isinstance(files, (str, bytes, os.PathLike)) or not hasattr(files, "__len__"):
        raise TypeError(f"files must be a sequence of paths; got a {type(files).__name__}")
    stats = [_file_stat(f) for f in files]
    memo_key = content_key("file-keys", extractors.VERSION, *_extractor_parts(extractor), stats)
    folder = cache_dir("file-keys") if cache is True else Path(cache) / "file-keys"
    memo = folder / f"{memo_key[:40]}.json"
    key = _read_memo(memo, len(stats))
    if key is not None:
        cached = _load(_cache_file(key, extractor, cache), len(stats), _dim(extractor))
        if cached is not None:
            return cached
    lazy = callable(images) and not isinstance(images, np.ndarray)
    imgs = extractors.as_image_list(images() if lazy else images)
    if len(imgs) != len(stats):
        raise ValueError(f"images gave {len(imgs)} images for {len(stats)} files")
    key = _pixel_key(imgs, extractor)
    out = _describe_by_pixels(imgs, key, extractor, cache, batch_size, progress)
    with atomic_path(memo) as tmp:
        tmp.write_text(json.dumps({"key": key, "rows": len(imgs)}))
    return out


def _file_stat(path) -> tuple[str, int, int]:
    """``(resolved path, size, modification time in ns)``: what a memo's key covers."""
    st = os.stat(path)
    return (str(Path(path).resolve()), st.st_size, st.st_mtime_ns)


def _read_memo(path: Path, rows: int) -> str | None:
    """The pixel key a memo of :func:`describe_files` holds, or None (no memo, a memo that
    does not parse, of another row count or not naming a key: a miss, never an error)."""
    try:
        memo = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(memo, dict) or type(memo.get("rows")) is not int or memo["rows"] != rows:
        return None
    key = memo.get("key")
    if not isinstance(key, str) or not re.fullmatch(r"[0-9a-f]{64}", key):
        return None
    return key
