"""The on-disk cache: the only state hopslite keeps.

Everything cached is keyed by content (a SHA-256 over every input that changes the
result) and written under a temporary name, then renamed, so an interrupted run never
leaves a half-written entry behind.

The cache folder is ``$HOPSLITE_CACHE`` when set, else ``~/.cache/hopslite``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

import numpy as np

__all__ = ["cache_dir", "content_key", "atomic_path", "atomic_dir", "save_npy_atomic"]


def cache_dir(*parts: str) -> Path:
    """Return (and create) the cache folder, or a subfolder of it.

    Parameters
    ----------
    *parts : str
        Subfolder names below the cache root, e.g. ``cache_dir("descriptors")``.
    """
    root = Path(os.environ.get("HOPSLITE_CACHE") or Path.home() / ".cache" / "hopslite")
    path = root.joinpath(*parts)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _feed(h, part) -> None:
    if isinstance(part, np.ndarray):
        h.update(f"ndarray{part.dtype.str}{part.shape}".encode())
        h.update(np.ascontiguousarray(part).tobytes())
    elif isinstance(part, (bytes, bytearray, memoryview)):
        h.update(b"bytes")
        h.update(bytes(part))
    elif isinstance(part, Path):
        h.update(b"path")
        h.update(str(part).encode())
    else:
        h.update(json.dumps(part, sort_keys=True, default=repr).encode())
    h.update(b"\x00")


def content_key(*parts) -> str:
    """Hex SHA-256 of ``parts`` (JSON-serialisable values, bytes or NumPy arrays).

    Arrays contribute their dtype, shape and bytes; dicts are serialised with sorted
    keys, so ``content_key({"a": 1, "b": 2}) == content_key({"b": 2, "a": 1})``.
    """
    h = hashlib.sha256()
    for part in parts:
        _feed(h, part)
    return h.hexdigest()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary file path beside ``path``; rename it to ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched.
    The temporary name keeps the final suffix, so writers that add one do not
    (``np.save`` would turn ``x.tmp`` into ``x.tmp.npy``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix or ".tmp")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; rename it to ``path`` on success.

    If ``path`` appeared meanwhile (another process finished first), the new copy
    is discarded and the existing one kept.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}."))
    try:
        yield tmp
        try:
            os.replace(tmp, path)
        except OSError:
            if not path.is_dir():
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def save_npy_atomic(path: str | os.PathLike, array: np.ndarray) -> Path:
    """Save ``array`` to ``path`` (.npy) atomically and return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, np.asarray(array), allow_pickle=False)
    return path
