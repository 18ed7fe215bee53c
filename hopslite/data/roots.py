"""Where datasets are found: the data roots, and the dataset folders in them.

The *data roots* are the ``root`` argument when given, else the folders listed in
``$HOPSLITE_DATA`` (separated by ``os.pathsep``), else :data:`DEFAULT_DATA_ROOT`;
``cache_dir("worlds")``, where :mod:`hopslite.data.world` renders, is always searched
last. A dataset is a subfolder of a root holding a ``dataset.json``
(:func:`dataset_folders`); :func:`hopslite.data.datasets.load_dataset` opens one by
name.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .cache import cache_dir

__all__ = ["DEFAULT_DATA_ROOT", "data_roots", "dataset_folders", "list_datasets"]

#: Data root used when neither ``root`` nor ``$HOPSLITE_DATA`` is given.
DEFAULT_DATA_ROOT = Path("~/.local/share/hopslite")


def data_roots(root: str | os.PathLike | Sequence[str | os.PathLike] | None = None) -> list[Path]:
    """Return the folders searched for datasets, in search order.

    Parameters
    ----------
    root : path or sequence of paths, optional
        Use these instead of ``$HOPSLITE_DATA`` / the default root.

    Returns
    -------
    list of Path: ``root`` if given, else the entries of ``$HOPSLITE_DATA``
    (``os.pathsep``-separated), else ``~/.local/share/hopslite``; then
    ``cache_dir("worlds")``, where :mod:`hopslite.data.world` renders.
    """
    if root is not None:
        roots = [root] if isinstance(root, (str, os.PathLike)) else list(root)
    else:
        env = os.environ.get("HOPSLITE_DATA", "")
        roots = [p for p in env.split(os.pathsep) if p.strip()] or [DEFAULT_DATA_ROOT]
    out = [Path(p).expanduser() for p in roots]
    worlds = cache_dir("worlds")
    if worlds not in out:
        out.append(worlds)
    return out


def dataset_folders(root: Path) -> list[Path]:
    """The sorted subfolders of ``root`` that hold a ``dataset.json`` ([] if no folder)."""
    if not root.is_dir():
        return []
    return sorted(p for p in root.iterdir() if (p / "dataset.json").is_file())


def list_datasets(root=None) -> list[str]:
    """Return the sorted folder names of the datasets in the data roots.

    Parameters
    ----------
    root : path or sequence of paths, optional
        Search these instead of ``$HOPSLITE_DATA`` / ``~/.local/share/hopslite``
        (rendered worlds in ``cache_dir("worlds")`` are always included).
    """
    return sorted({p.name for r in data_roots(root) for p in dataset_folders(r)})
