"""The on-disk cache: the only state hopslite keeps.

Everything cached is keyed by content (a SHA-256 over every input that changes the
result) and written under a temporary name, then renamed, so an interrupted run never
leaves a half-written entry behind. The temporary name records the writer's process id
and host; a temporary whose writer is gone (a run killed mid-write) is removed by the
next write into the same folder. Two processes that miss the same entry at once (two
notebooks, two test workers) compute it once: the second waits under
:func:`entry_lock` and then reads what the first wrote. An entry that cannot be read back as what was stored
(empty, truncated, a folder, a link, the wrong shape or dtype, NaN) is a miss: it is removed with
a :class:`CacheWarning`, recomputed and replaced atomically (:func:`load_npy_entry`).

The cache folder is ``$HOPSLITE_CACHE`` when set, else ``~/.cache/hopslite``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import socket
import tempfile
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

__all__ = [
    "CacheWarning",
    "cache_dir",
    "content_key",
    "source_key",
    "cached_json",
    "cached_frame",
    "atomic_path",
    "atomic_dir",
    "entry_lock",
    "save_npy_atomic",
    "load_npy_entry",
    "remove_stale_temporaries",
]

#: Age after which a temporary is stale whatever its writer (another host, old format).
STALE_AFTER_S = 24 * 3600


class CacheWarning(UserWarning):
    """A cache entry was unreadable or wrong and is recomputed."""


def cache_dir(*parts: str) -> Path:
    """Return (and create) the cache folder, or a subfolder of it.

    Parameters
    ----------
    *parts : str
        Subfolder names below the cache root, e.g. ``cache_dir("descriptors")``.
    """
    root = Path(os.environ.get("HOPSLITE_CACHE") or Path.home() / ".cache" / "hopslite")
    path = root.joinpath(*parts)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # a file in the way, no permission: say which folder and why
        raise OSError(
            exc.errno,
            f"cannot use the cache folder {path} ($HOPSLITE_CACHE, else "
            f"~/.cache/hopslite): {exc.strerror or exc}",
        ) from None
    return path


def _holds_array(part) -> bool:
    if isinstance(part, np.ndarray):
        return True
    if isinstance(part, dict):
        return any(_holds_array(v) for v in part.values())
    return isinstance(part, (list, tuple)) and any(_holds_array(v) for v in part)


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
    elif isinstance(part, dict) and _holds_array(part):  # arrays inside: by their bytes
        h.update(f"dict{len(part)}".encode())
        for name in sorted(part, key=str):
            _feed(h, str(name))
            _feed(h, part[name])
    elif isinstance(part, (list, tuple)) and _holds_array(part):
        h.update(f"sequence{len(part)}".encode())
        for item in part:
            _feed(h, item)
    else:
        h.update(json.dumps(part, sort_keys=True, default=repr).encode())
    h.update(b"\x00")


def content_key(*parts) -> str:
    """Hex SHA-256 of ``parts`` (JSON-serialisable values, bytes or NumPy arrays).

    Arrays contribute their dtype, shape and bytes, also inside lists, tuples and dicts
    (at any depth); dicts are serialised with sorted keys, so
    ``content_key({"a": 1, "b": 2}) == content_key({"b": 2, "a": 1})``.
    """
    h = hashlib.sha256()
    for part in parts:
        _feed(h, part)
    return h.hexdigest()


def source_key(*modules) -> str:
    """Hex SHA-256 of the source files of ``modules``: a key part for a cached result.

    A result computed by code keyed this way is recomputed after any edit of those
    modules, so a cache never returns what older code computed.

    Examples
    --------
    >>> import hopslite.metrics
    >>> len(source_key(hopslite.metrics))
    64
    """
    h = hashlib.sha256()
    for module in modules:
        h.update(module.__name__.encode() + b"\x00" + Path(module.__file__).read_bytes())
    return h.hexdigest()


def cached_json(folder: str, key: str, compute: Callable[[], object], decode=None):
    """``decode(compute())`` through a JSON entry ``cache_dir(folder)/<key>.json``.

    The first call computes the value under the entry's lock (:func:`entry_lock`) and
    writes it atomically; later calls, in any process, read it back. A miss and a hit
    return the same thing: the value is decoded from its JSON text either way (tuples
    come back as lists). An entry that does not parse, or that ``decode`` rejects
    (KeyError, TypeError, ValueError), is recomputed and replaced.

    Parameters
    ----------
    folder : str
        Subfolder of the cache, e.g. ``"results"``.
    key : str
        The entry's name: a :func:`content_key` of everything that changes the value.
    compute : callable of no arguments returning JSON-serialisable data
    decode : callable, optional
        Turns the parsed JSON into the returned value (default: returned as parsed).
    """
    decode = (lambda found: found) if decode is None else decode
    path = cache_dir(folder) / f"{key}.json"
    with entry_lock(path):
        if path.is_file():
            try:
                return decode(json.loads(path.read_text()))
            except (OSError, KeyError, TypeError, ValueError):
                pass  # unreadable: recomputed and replaced below
        text = json.dumps(compute())
        with atomic_path(path) as tmp:
            tmp.write_text(text)
    return decode(json.loads(text))


#: The column dtypes :func:`cached_frame` stores (their values are JSON numbers,
#: booleans or strings).
_FRAME_KINDS = "biufO"


def cached_frame(folder: str, key: str, compute: Callable[[], object]):
    """A pandas DataFrame through :func:`cached_json`: what ``compute()`` returns, exactly.

    ``compute`` returns a DataFrame with a default index (0..n-1) and columns of
    integers, floats, booleans or Python objects (strings); their values and dtypes
    come back equal, floats to the bit (JSON keeps a float's shortest repr), NaN
    included. Anything else is a ValueError before anything is written.
    """
    from .._optional import optional_import

    pd = optional_import("pandas")

    def encode():
        frame = compute()
        if not isinstance(frame, pd.DataFrame) or not frame.index.equals(
            pd.RangeIndex(len(frame))
        ):
            raise ValueError("cached_frame needs a DataFrame with a default index (0..n-1)")
        kinds = {str(c): t.kind for c, t in frame.dtypes.items()}
        if len(kinds) != frame.shape[1] or set(kinds.values()) - set(_FRAME_KINDS):
            raise ValueError(
                f"cached_frame stores distinct column names with dtypes of kinds "
                f"{_FRAME_KINDS!r}; got {dict(frame.dtypes.astype(str))}"
            )
        return {
            "columns": [str(c) for c in frame.columns],
            "dtypes": [str(t) for t in frame.dtypes],
            "data": [frame[c].tolist() for c in frame.columns],
        }

    def decode(found):
        columns, dtypes, data = found["columns"], found["dtypes"], found["data"]
        if not len(columns) == len(dtypes) == len(data):
            raise ValueError("columns, dtypes and data differ in length")
        frame = pd.DataFrame(dict(zip(columns, data)), columns=columns)
        return frame.astype(dict(zip(columns, dtypes)))

    return cached_json(folder, key, encode, decode)


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname()) or "host"


def _temp_prefix(path: Path) -> str:
    """``.<name>.tmp-<pid>-<host>-``: the writer of a temporary can be told from its name."""
    return f".{path.name}.tmp-{os.getpid()}-{_host()}-"


_MARKED = re.compile(r"^\..+\.tmp-(\d+)-(.+)-[a-z0-9_]{8}(\.[^.]*)?$")
_LEGACY = re.compile(r"^\.(.+)\.[a-z0-9_]{8}(\.[^.]*)?$")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # exists (another user's) or cannot tell: keep it
    return True


def _is_stale(entry: os.DirEntry, now: float) -> bool:
    try:
        age = now - entry.stat(follow_symlinks=False).st_mtime
    except OSError:
        return False
    marked = _MARKED.match(entry.name)
    if marked:
        if marked.group(2) == _host() and not _pid_alive(int(marked.group(1))):
            return True
        return age > STALE_AFTER_S
    legacy = _LEGACY.match(entry.name)  # temporaries written before the pid marker
    if legacy and age > STALE_AFTER_S:
        final_suffix = Path(legacy.group(1)).suffix
        if entry.is_dir(follow_symlinks=False):
            return legacy.group(2) is None
        return legacy.group(2) == (final_suffix or ".tmp")
    return False


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Remove the temporaries that killed writers left in ``folder``; return them.

    A temporary (``.<name>.tmp-<pid>-<host>-XXXXXXXX[.suffix]``) is stale when its
    writer ran on this host and is no longer alive, or when it is older than
    :data:`STALE_AFTER_S` seconds. Temporaries of live writers are never touched.
    """
    folder = Path(folder)
    removed = []
    now = time.time()
    try:
        entries = [e for e in os.scandir(folder) if e.name.startswith(".")]
    except OSError:
        return removed
    for entry in entries:
        if not _is_stale(entry, now):
            continue
        path = Path(entry.path)
        if entry.is_dir(follow_symlinks=False):
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed.append(path)
    return removed


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary file path beside ``path``; rename it to ``path`` on success.

    On an exception the temporary file is removed and ``path`` is left untouched;
    a writer killed outright leaves a temporary that the next write into the same
    folder removes (:func:`remove_stale_temporaries`).
    The temporary name keeps the final suffix, so writers that add one do not
    (``np.save`` would turn ``x.tmp`` into ``x.tmp.npy``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path.parent)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=_temp_prefix(path), suffix=path.suffix or ".tmp"
    )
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
    is discarded and the existing one kept. Stale temporaries of killed writers in
    the same folder are removed first (:func:`remove_stale_temporaries`).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(path.parent)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=_temp_prefix(path)))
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


def _lock_file(path: Path) -> Path:
    folder = (
        Path(tempfile.gettempdir())
        / f"hopslite-locks-{os.getuid() if hasattr(os, 'getuid') else 0}"
    )
    folder.mkdir(mode=0o700, exist_ok=True)
    return folder / (hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:32] + ".lock")


@contextlib.contextmanager
def entry_lock(path: str | os.PathLike) -> Iterator[None]:
    """Hold the inter-process lock of the cache entry ``path`` while it is produced.

    Use it around the computation of a missed entry, and look the entry up again once
    inside: a process that missed the entry while another was computing it waits here,
    then finds it written instead of computing it a second time. The lock is an
    ``flock`` on a file named after the entry's absolute path, in a folder of the
    system's temporary directory (the cache folder holds its entries only); the
    operating system releases it when its holder exits, even killed. Without ``fcntl``
    (Windows) nothing is locked: both processes compute, one write wins.
    """
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    with open(_lock_file(Path(path)), "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def save_npy_atomic(path: str | os.PathLike, array: np.ndarray) -> Path:
    """Save ``array`` to ``path`` (.npy) atomically and return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.save(f, np.asarray(array), allow_pickle=False)
    return path


def _discard(path: Path, why: str) -> None:
    warnings.warn(
        f"cache entry {path} {why}; it is removed and recomputed", CacheWarning, stacklevel=3
    )
    try:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink(missing_ok=True)
    except OSError:
        pass  # replaced by the atomic write, or reported by it


def _npy_header(path: Path) -> tuple[tuple, np.dtype, int]:
    """``(shape, dtype, data offset)`` from a ``.npy`` header, without reading the data.

    Raises ValueError for a file that is not a ``.npy`` (or holds objects) and for one
    shorter than its header says, so that a header claiming a huge shape is caught
    before anything of that size is allocated.
    """
    with open(path, "rb") as f:
        version = np.lib.format.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(f)
        elif version in ((2, 0), (3, 0)):
            shape, _, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise ValueError(f"unsupported .npy version {version}")
        offset = f.tell()
    if dtype.hasobject:
        raise ValueError("it holds Python objects")
    needed = offset + int(np.prod(shape, dtype=object)) * dtype.itemsize
    if path.stat().st_size != needed:
        raise ValueError(
            f"its header says {shape} {dtype} ({needed} bytes), the file has {path.stat().st_size}"
        )
    return shape, dtype, offset


def load_npy_entry(
    path: str | os.PathLike,
    *,
    n_rows: int | None = None,
    n_cols: int | None = None,
    dtype=np.float32,
) -> np.ndarray | None:
    """Read a cached (N, D) array, or None for a miss.

    A missing entry is a silent miss. An entry that is not what the cache stores (a
    symbolic link or not a regular file, empty or truncated, not a ``.npy``, not 2-D
    with D > 0, another dtype than ``dtype``, another row count than ``n_rows`` or
    column count than ``n_cols``, NaN or inf) is removed with a :class:`CacheWarning`
    and reported as a miss, so that the caller recomputes and atomically replaces it.
    The header is checked against what is expected before the data are read (a
    header claiming a huge shape allocates nothing). Pickles are never loaded, and a
    link is never followed (the cache writes regular files only).
    """
    path = Path(path)
    if not os.path.lexists(path):
        return None
    if path.is_symlink():
        _discard(path, "is a symbolic link, which the cache never writes")
        return None
    if not path.is_file():
        _discard(path, "is not a regular file")
        return None
    try:
        shape, stored, _ = _npy_header(path)
    except (OSError, ValueError, EOFError) as exc:
        _discard(path, f"cannot be read ({type(exc).__name__}: {exc})")
        return None
    problem = None
    if len(shape) != 2 or shape[1] == 0:
        problem = f"has shape {shape}, not (N, D)"
    elif stored != np.dtype(dtype):
        problem = f"has dtype {stored}, not {np.dtype(dtype)}"
    elif n_rows is not None and shape[0] != n_rows:
        problem = f"has {shape[0]} rows, not {n_rows}"
    elif n_cols is not None and shape[1] != n_cols:
        problem = f"has {shape[1]} columns, not {n_cols}"
    if problem is not None:
        _discard(path, problem)
        return None
    try:
        arr = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, MemoryError) as exc:
        _discard(path, f"cannot be read ({type(exc).__name__}: {exc})")
        return None
    if not isinstance(arr, np.ndarray) or arr.shape != shape:
        problem = "changed while it was read"
    elif not np.isfinite(arr).all():
        problem = "holds NaN or inf"
    if problem is not None:
        _discard(path, problem)
        return None
    return arr
