"""Synthetic reference sets: several "conditions" made from one traverse (paper Sec. 4.6).

When only one reference traverse exists, extra reference sets can be made by degrading
its images (darkening, photon noise, resolution loss, see :mod:`hopslite.data.augment`).
Row i of every synthetic set is still place i, so the sets are aligned like real
traverses and any multi-reference map (HOPS, pooling, distance-matrix averaging) can
fuse them.

- :func:`augment_images` applies one named augmentation to a batch, seeding every
  image separately, so image i gets the same result whether it is degraded alone or
  in a batch;
- :func:`augmented_sets` builds ``{name: images}`` for several augmentations;
- :func:`describe_augmented` describes the original and the augmented sets through
  the descriptor cache, keyed by the source images, the augmentation's full parameter
  set and the seed (a cache hit does not even compute the augmented images).
"""

from __future__ import annotations

import inspect
import zlib
from collections.abc import Mapping, Sequence

import numpy as np

from .._validation import check_seed
from . import augment
from .cache import content_key
from .descriptor_cache import describe, describe_cached
from .extractors import as_image_list

__all__ = [
    "AUGMENTATIONS",
    "augmentation_params",
    "augment_images",
    "augmented_sets",
    "describe_augmented",
]

#: The augmentations of the paper's Table 4, by name (functions of :mod:`hopslite.data.augment`).
AUGMENTATIONS = {
    "darken": augment.darken,
    "poisson_noise": augment.poisson_noise,
    "down_up": augment.down_up,
}

_VERSION = 1  # bump when the per-image seeding below changes


def _check_name(name) -> str:
    if not isinstance(name, str):
        raise TypeError(f"augmentation names must be strings; got {name!r}")
    if name not in AUGMENTATIONS:
        raise ValueError(f"unknown augmentation {name!r}; choose from {list(AUGMENTATIONS)}")
    return name


def augmentation_params(name: str, params: Mapping | None = None) -> dict:
    """The complete keyword parameters of augmentation ``name``: defaults, then ``params``.

    Parameters
    ----------
    name : {"darken", "poisson_noise", "down_up"}
    params : mapping, optional
        Overrides of the function's keyword defaults (``seed`` is not a parameter
        here: it is an argument of :func:`augment_images`).

    Returns
    -------
    dict parameter name -> value, sorted by name (used in cache keys, so that a
    change of a default in :mod:`hopslite.data.augment` changes the key).

    Raises
    ------
    ValueError
        Unknown augmentation or parameter name.
    """
    name = _check_name(name)
    defaults = {
        p.name: p.default
        for p in inspect.signature(AUGMENTATIONS[name]).parameters.values()
        if p.default is not inspect.Parameter.empty and p.name != "seed"
    }
    params = dict(params or {})
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise ValueError(
            f"augmentation {name!r} has no parameter(s) {unknown}; its parameters: {sorted(defaults)}"
        )
    defaults.update(params)
    return dict(sorted(defaults.items()))


def _image_seed(seed: int, name: str, index: int) -> np.random.SeedSequence:
    """Independent stream per (seed, augmentation, image index)."""
    return np.random.SeedSequence([int(seed), zlib.crc32(name.encode()), int(index)])


def augment_images(
    images, name: str, *, seed: int = 0, params: Mapping | None = None
) -> np.ndarray:
    """Apply augmentation ``name`` to every image, each with its own seed.

    Parameters
    ----------
    images : uint8 array (N, H, W, 3) or a list of (H, W, 3) uint8 arrays of one shape
    name : {"darken", "poisson_noise", "down_up"}
    seed : int >= 0
        Image i is degraded with ``SeedSequence([seed, crc32(name), i])``: the result
        of image i does not depend on the other images or on the batch size.
    params : mapping, optional
        Keyword parameters of the augmentation (defaults of :mod:`hopslite.data.augment`
        otherwise).

    Returns
    -------
    uint8 array (N, H, W, 3).
    """
    seed = check_seed(seed, allow_sequence=False)
    kwargs = augmentation_params(name, params)
    imgs = as_image_list(images)
    fn = AUGMENTATIONS[name]
    takes_seed = "seed" in inspect.signature(fn).parameters
    out = [
        fn(im, seed=_image_seed(seed, name, i), **kwargs) if takes_seed else fn(im, **kwargs)
        for i, im in enumerate(imgs)
    ]
    try:
        return np.stack(out)
    except ValueError:
        raise ValueError("images must all have the same shape to form one reference set") from None


def _check_augmentations(augmentations) -> list[str]:
    if isinstance(augmentations, str):
        augmentations = [augmentations]
    names = [_check_name(a) for a in augmentations]
    if not names:
        raise ValueError(f"augmentations is empty; choose from {list(AUGMENTATIONS)}")
    if len(set(names)) != len(names):
        raise ValueError(f"augmentations lists a name twice: {names}")
    return names


def augmented_sets(
    images,
    augmentations: Sequence[str] = tuple(AUGMENTATIONS),
    *,
    seed: int = 0,
    params: Mapping[str, Mapping] | None = None,
) -> dict[str, np.ndarray]:
    """Synthetic reference sets made from one traverse: ``{augmentation: images}``.

    Parameters
    ----------
    images : uint8 array (N, H, W, 3)
        The one real reference traverse (row i = place i).
    augmentations : sequence of str
        Names from :data:`AUGMENTATIONS`, in the order of the returned dict.
    seed : int >= 0
        Seed of every augmentation (see :func:`augment_images`).
    params : mapping {augmentation: {parameter: value}}, optional
        Overrides of the augmentations' defaults.

    Returns
    -------
    dict name -> uint8 array (N, H, W, 3), aligned with ``images``.
    """
    names = _check_augmentations(augmentations)
    params = _check_params(params, names)
    return {a: augment_images(images, a, seed=seed, params=params.get(a)) for a in names}


def _check_params(params, names) -> dict:
    if params is None:
        return {}
    if not isinstance(params, Mapping):
        raise TypeError(
            f"params must be a mapping {{augmentation: {{parameter: value}}}}; got {params!r}"
        )
    extra = sorted(set(params) - set(names))
    if extra:
        raise ValueError(f"params names augmentation(s) {extra} that are not in {names}")
    return dict(params)


def describe_augmented(
    images,
    augmentations: Sequence[str] = tuple(AUGMENTATIONS),
    *,
    seed: int = 0,
    params: Mapping[str, Mapping] | None = None,
    extractor="default",
    original: str | None = "original",
    progress: bool | None = None,
) -> dict[str, np.ndarray]:
    """Descriptors of a traverse and of its augmented copies, through the disk cache.

    Parameters
    ----------
    images : uint8 array (N, H, W, 3)
        The real reference traverse.
    augmentations, seed, params
        As for :func:`augmented_sets`.
    extractor : str or extractor object
        As for :func:`hopslite.describe`.
    original : str or None
        Key of the original images' descriptors in the result (first entry); None
        leaves them out.
    progress : bool, optional
        Progress bar on a cache miss.

    Returns
    -------
    dict name -> (N, D) float32 descriptors, row i = place i: ``original`` first, then
    the augmentations in order.

    Notes
    -----
    The original's descriptors are cached by their pixels (the entry
    :func:`hopslite.dataset_descriptors` uses). The cache key of augmentation ``a`` covers the bytes of every source image, ``a``,
    its complete parameters (:func:`augmentation_params`, defaults included), the seed
    and the extractor, so changing any of them recomputes; on a hit the augmented
    images are never made.
    """
    names = _check_augmentations(augmentations)
    params = _check_params(params, names)
    seed = check_seed(seed, allow_sequence=False)
    if original is not None and original in names:
        raise ValueError(f"original={original!r} clashes with an augmentation name")
    imgs = as_image_list(images)
    source = content_key("synthetic-source", len(imgs), *imgs)
    out: dict[str, np.ndarray] = {}
    if original is not None:
        # keyed by the pixels: the same cache entry as hl.dataset_descriptors
        out[original] = describe(imgs, extractor, cache=True, progress=progress)
    for a in names:
        full = augmentation_params(a, params.get(a))
        key = ("synthetic", _VERSION, source, a, full, seed)
        out[a] = describe_cached(
            lambda a=a: augment_images(imgs, a, seed=seed, params=params.get(a)),
            extractor,
            key_parts=key,
            n_images=len(imgs),
            progress=progress,
        )
    return out
