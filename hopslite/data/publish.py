"""Publishing a filled cache: one file per complete entry, and their manifest.

:func:`publish` writes what a cold machine fetches instead of computing
(:mod:`hopslite.data.mirror` fetches it): every complete cache entry
(:func:`cache_entries`) as one file, and a ``manifest.json`` that lists them.

Published layout (``dest``)::

    manifest.json                                   {"format": 1, "entries": {...}}
    descriptors/<extractor>-<key>.npy               a descriptor entry, copied as is
    worlds/<preset>-<places>-s<seed>-<key>.tar      a rendered dataset folder

The manifest maps each entry's path relative to the cache folder (``/`` separators)
to ``{"file": path relative to dest, "size": bytes, "sha256": hex, "kind": "npy" |
"folder"}``. A folder is stored as one uncompressed tar (its images are JPEGs, which
do not compress) whose members are sorted, with mtime 0 and no owner, so the same
cache always publishes the same bytes.
"""

from __future__ import annotations

import json
import os
import shutil
import tarfile
from pathlib import Path

import numpy as np

from .cache import atomic_path, cache_dir
from .download import sha256_file

__all__ = ["FORMAT", "MANIFEST", "COMPLETE_MARKER", "is_entry_name", "cache_entries", "publish"]

#: Version of the manifest layout; a mirror with another one is not used.
FORMAT = 1
#: The manifest's file name, at the base URL.
MANIFEST = "manifest.json"
#: The file that marks a rendered dataset folder complete (written last by
#: :mod:`hopslite.data.world`, inside the temporary folder that is renamed into place).
COMPLETE_MARKER = "dataset.json"


def is_entry_name(name: str) -> bool:
    """Whether ``name`` (one path part) may name a cache entry or a file inside one.

    Hidden names are not: they are temporaries (``.<entry>.tmp-<pid>-<host>-...``) or
    the staging folder of downloads in progress.
    """
    return not name.startswith(".")


def cache_entries(cache: str | os.PathLike | None = None) -> dict[str, tuple[Path, str]]:
    """The complete entries of a cache folder, sorted by their relative path.

    An entry is a ``.npy`` file whose header reads as an array, or a folder holding
    its ``dataset.json`` marker (a rendered world or landmark set); the search does not
    descend into an entry. Temporaries and other hidden names (a killed writer's
    leftovers, downloads in progress), partial downloads (``.part``), folders without
    their marker (a render still running) and symbolic links are left out.

    Parameters
    ----------
    cache : path-like, optional
        The cache folder (default :func:`hopslite.data.cache.cache_dir`).

    Returns
    -------
    dict
        ``"descriptors/x.npy" -> (absolute path, "npy" | "folder")``.
    """
    root = cache_dir() if cache is None else Path(cache).expanduser()
    if not root.is_dir():
        raise FileNotFoundError(f"no cache folder {root}")
    found: dict[str, tuple[Path, str]] = {}

    def visit(folder: Path) -> None:
        for child in sorted(folder.iterdir()):
            if not is_entry_name(child.name) or child.is_symlink():
                continue
            if child.is_dir():
                if (child / COMPLETE_MARKER).is_file():
                    found[child.relative_to(root).as_posix()] = (child, "folder")
                else:
                    visit(child)
            elif child.is_file() and child.suffix == ".npy" and _readable_npy(child):
                found[child.relative_to(root).as_posix()] = (child, "npy")

    visit(root)
    return dict(sorted(found.items()))


def _readable_npy(path: Path) -> bool:
    try:
        array = np.load(path, mmap_mode="r", allow_pickle=False)  # the header only; no data read
    except (OSError, ValueError, EOFError):
        return False
    return isinstance(array, np.ndarray)


def _folder_members(folder: Path) -> list[tuple[str, Path]]:
    """``(tar name, path)`` of a dataset folder's subfolders and files, sorted by name."""
    members = []
    for path in folder.rglob("*"):
        rel = path.relative_to(folder)
        if any(not is_entry_name(part) for part in rel.parts):
            continue  # a temporary inside the folder (e.g. of stored descriptors)
        if path.is_symlink() or not (path.is_dir() or path.is_file()):
            raise ValueError(
                f"{path} is not a regular file or folder; the entry {folder} is not published"
            )
        members.append((rel.as_posix(), path))
    return sorted(members, key=lambda m: m[0].split("/"))


def _write_tar(folder: Path, out: Path) -> None:
    """One uncompressed tar of ``folder``'s contents: sorted members, mtime 0, no owner."""
    with tarfile.open(out, "w", format=tarfile.PAX_FORMAT) as tar:
        for name, path in _folder_members(folder):
            info = tarfile.TarInfo(name)
            info.mtime, info.uid, info.gid, info.uname, info.gname = 0, 0, 0, "", ""
            if path.is_dir():
                info.type, info.mode = tarfile.DIRTYPE, 0o755
                tar.addfile(info)
            else:
                info.size, info.mode = path.stat().st_size, 0o644
                with open(path, "rb") as f:
                    tar.addfile(info, f)


def publish(dest: str | os.PathLike, cache: str | os.PathLike | None = None) -> Path:
    """Write every complete entry of a filled cache, and their manifest, into ``dest``.

    A descriptor ``.npy`` is copied as is; a rendered dataset folder becomes one
    uncompressed ``.tar`` (:func:`cache_entries` says which entries are complete).
    Every file and the manifest are written under a temporary name and renamed, and the
    same cache always gives the same bytes. Files already in ``dest`` that the manifest
    does not list are left alone (they are never fetched).

    Parameters
    ----------
    dest : path-like
        Folder to publish into (created); serve it over HTTP and point
        ``$HOPSLITE_CACHE_URL`` at its address.
    cache : path-like, optional
        The filled cache folder (default :func:`hopslite.data.cache.cache_dir`).

    Returns
    -------
    Path
        ``dest/manifest.json``.

    Raises
    ------
    FileNotFoundError
        ``cache`` does not exist.
    ValueError
        ``dest`` lies inside the cache, the cache holds no complete entry, or a dataset
        folder holds something other than regular files and folders (a link).
    """
    root = (cache_dir() if cache is None else Path(cache).expanduser()).resolve()
    dest = Path(dest).expanduser().resolve()
    if dest == root or root in dest.parents:
        raise ValueError(f"the published folder {dest} must lie outside the cache {root}")
    entries = cache_entries(root)
    if not entries:
        raise ValueError(f"the cache {root} holds no complete entry: nothing to publish")
    listed = {}
    for rel, (path, kind) in entries.items():
        file = rel if kind == "npy" else rel + ".tar"
        with atomic_path(dest / file) as tmp:
            if kind == "npy":
                shutil.copyfile(path, tmp)
            else:
                _write_tar(path, tmp)
            listed[rel] = {
                "file": file,
                "size": tmp.stat().st_size,
                "sha256": sha256_file(tmp),
                "kind": kind,
            }
    manifest = dest / MANIFEST
    with atomic_path(manifest) as tmp:
        tmp.write_text(
            json.dumps({"format": FORMAT, "entries": listed}, indent=1, sort_keys=True) + "\n"
        )
    return manifest
