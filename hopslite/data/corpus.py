"""The datasets the book runs on, and their descriptors, in one call each.

Every chapter uses the same procedural worlds (always available: they are rendered on
first use and cached) and the real datasets found in the data roots
(``$HOPSLITE_DATA``), so that figures agree across chapters.
"""

from __future__ import annotations

import numpy as np

from .datasets import Dataset, list_datasets, load_dataset

__all__ = ["BOOK_WORLDS", "book_worlds", "real_datasets", "dataset_descriptors"]

#: The procedural worlds of the book: preset -> number of places, after the paper's
#: datasets (RobotCar-like urban route, Nordland-like railway, SFU-like forest trail,
#: whose 385 places match SFU-Mountain's).
BOOK_WORLDS = {"urban": 1000, "railway": 1000, "forest": 385}


def book_worlds(seed: int = 0) -> dict[str, Dataset]:
    """Render (or load from the cache) the book's procedural worlds.

    Returns
    -------
    dict preset name -> Dataset, in the order of :data:`BOOK_WORLDS`.
    """
    from .world import render_world

    return {preset: render_world(preset, n, seed=seed) for preset, n in BOOK_WORLDS.items()}


def real_datasets(kind: str | None = "sequence", root=None) -> dict[str, Dataset]:
    """The real datasets found in the data roots (not the rendered worlds).

    Parameters
    ----------
    kind : "sequence", "landmarks" or None (any)
    root : data root(s), as for :func:`hopslite.data.datasets.load_dataset`

    Returns
    -------
    dict name -> Dataset, sorted by name; empty when no real data is installed.
    """
    from .cache import cache_dir

    worlds = cache_dir("worlds").resolve()
    found = {}
    for name in sorted(list_datasets(root)):
        ds = load_dataset(name, root)
        if worlds in ds.path.resolve().parents:
            continue
        if kind is None or ds.kind == kind:
            found[ds.name] = ds
    return found


def dataset_descriptors(
    dataset: Dataset, extractor: str = "default", conditions=None, *, progress: bool = False
) -> dict[str, np.ndarray]:
    """Descriptors of every image of ``dataset``, one (N, D) array per condition.

    Stored descriptors (``<dataset>/descriptors/<extractor>/<condition>.npy``) are used
    when present; otherwise the images are described with ``extractor`` through the
    disk cache, so the second call returns in a fraction of a second. A procedural
    dataset (one whose ``dataset.json`` carries the generator's content key) is keyed
    by that key, the condition and the names and sizes of its image files, so a cache
    hit reads no image; any other dataset is keyed by the pixels of its images, which
    are decoded again only when an image file's size or modification time changed
    (:func:`hopslite.data.descriptor_cache.describe_files`).

    Parameters
    ----------
    dataset : Dataset
    extractor : str
        A stored-descriptor method name, or an extractor name for
        :func:`hopslite.data.features.get_extractor` (``"default"``, ``"patchnorm"``).
    conditions : sequence of str, optional
        Default: all of ``dataset.conditions``.

    Returns
    -------
    dict condition -> (N, D) float32 array, row i = image i of that condition.
    """
    from .descriptor_cache import describe_cached, describe_files

    conditions = list(dataset.conditions if conditions is None else conditions)
    out = {}
    for condition in conditions:
        stored = dataset.descriptors(extractor, condition)
        if stored is None:
            identity = _generated_identity(dataset, condition)
            if identity is None:
                stored = describe_files(
                    lambda c=condition: dataset.images(c),
                    extractor,
                    files=dataset.image_paths(condition),
                    progress=progress,
                )
            else:
                stored = describe_cached(
                    lambda c=condition: dataset.images(c),
                    extractor,
                    key_parts=identity,
                    n_images=len(dataset.image_paths(condition)),
                    progress=progress,
                )
        out[condition] = np.asarray(stored, dtype=np.float32)
    return out


def _generated_identity(dataset: Dataset, condition: str):
    """Cache key parts of a procedural dataset's condition, or None for other datasets.

    The generator's content key fixes every pixel; the file names and sizes guard
    against a folder edited by hand (a changed file changes the key).
    """
    generator = dataset.meta.get("generator")
    if not isinstance(generator, dict) or not isinstance(generator.get("key"), str):
        return None
    files = [(p.name, p.stat().st_size) for p in dataset.image_paths(condition)]
    return ("generated", generator["key"], condition, files)
