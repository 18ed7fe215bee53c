"""The published cache: a filled cache that a cold machine downloads instead of computing.

A fresh Colab runtime starts with an empty cache, and every chapter that uses the
procedural worlds would first render them and describe their images (minutes on two
cores). The book's build computes all of it anyway, so it also publishes it:
:func:`~hopslite.data.publish.publish` writes one file per complete cache entry and a
``manifest.json`` that lists them (:mod:`hopslite.data.publish` describes the published
layout), and a machine with ``$HOPSLITE_CACHE_URL`` set to where that folder is
served fetches each entry it misses, one at a time, when it misses it
(:func:`fetch_entry`, called by :mod:`hopslite.data.descriptor_cache` and
:mod:`hopslite.data.world` inside their per-entry locks), like pooch's registry-based
lazy fetching.

Nothing fetched is trusted beyond its checksum: a download whose size or SHA-256
differs from the manifest's is discarded, and no download is written past the size the
manifest gives (``manifest.json`` itself past :data:`MANIFEST_MAX_BYTES`); every
download has a total deadline (:func:`entry_deadline`), not only a per-read timeout,
and a mirror that misses one (a stalled or trickling server) or cannot be reached is
not used again in the process. Only the published format is accepted: a ``.npy``
file, or an uncompressed tar of regular files and folders (no links, no compression,
no zip), whose ``dataset.json`` must parse as a dataset named like the entry and whose
images must decode as JPEGs before it is placed. A manifest naming an unsafe path is
rejected whole. The entry is then placed atomically
(:func:`hopslite.data.cache.atomic_path` or :func:`~hopslite.data.cache.atomic_dir`)
and the caller reads it through its usual validated path (:func:`hopslite.data.cache.load_npy_entry` for descriptors), so a bad
entry is still a miss. Any failure (server down, HTTP 404, checksum mismatch, corrupt
tar, bad manifest) is one :class:`MirrorWarning` naming the address, the entry and the
reason, and the caller computes the entry locally as it always did: the mirror can
make a chapter faster, never change a number or stop it.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import tarfile
import tempfile
import threading
import time
import urllib.parse
import warnings
from pathlib import Path

from .cache import atomic_dir, atomic_path, cache_dir
from .download import DataError, NetworkError, download, progress_disabled
from .publish import COMPLETE_MARKER, FORMAT, MANIFEST, cache_entries, is_entry_name, publish

__all__ = [
    "FORMAT",
    "URL_VARIABLE",
    "MirrorWarning",
    "cache_entries",
    "publish",
    "fetch_entry",
    "entry_deadline",
]

#: The environment variable that names the published cache (a base URL, http(s) or file://).
URL_VARIABLE = "HOPSLITE_CACHE_URL"
#: Folder of the cache where downloads in progress wait (a ``.part`` resumes there).
STAGING = ".mirror-downloads"
#: Download attempts per entry when the connection breaks after some bytes arrived.
ATTEMPTS = 3
#: Entries at least this large show a download progress bar (unless ``HOPSLITE_PROGRESS=0``).
PROGRESS_FROM_BYTES = 20 * 2**20
#: The longest wait for the connection or for any byte of an answer, in seconds.
READ_TIMEOUT_S = 20.0
#: The most bytes ``manifest.json`` may have (a manifest of 10,000 entries is ~2.5 MB).
MANIFEST_MAX_BYTES = 16 * 2**20
#: Seconds the manifest's download may take in all.
MANIFEST_DEADLINE_S = 60.0
#: An entry's download may take ``ENTRY_DEADLINE_S`` seconds plus its size at
#: ``MIN_BYTES_PER_S`` (:func:`entry_deadline`), over all its attempts.
ENTRY_DEADLINE_S = 60.0
MIN_BYTES_PER_S = 2**20
#: The largest entry the mirror fetches; the manifest may not list more.
MAX_ENTRY_BYTES = 4 * 2**30

_KINDS = ("npy", "folder")
_HEX64 = re.compile(r"^[0-9a-f]{64}$")


class MirrorWarning(UserWarning):
    """The published cache could not provide an entry; it is computed locally instead."""


_manifests: dict[str, dict | None] = {}  # base URL -> its checked entries, or None (unusable)
_manifest_lock = threading.Lock()


def _safe_relative(path) -> bool:
    """A relative ``/``-separated path with no empty, ``.``, ``..`` or hidden part."""
    if (
        not isinstance(path, str)
        or not path
        or "\\" in path
        or "\x00" in path
        or path.startswith("/")
    ):
        return False
    parts = path.split("/")
    return ":" not in parts[0] and all(part and is_entry_name(part) for part in parts)


def _checked_entries(doc) -> dict[str, dict]:
    """The manifest's entries, or ValueError saying what is wrong with it."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise ValueError(f"it is not a format-{FORMAT} manifest (format {found!r})")
    entries = doc.get("entries")
    if not isinstance(entries, dict):
        raise ValueError("its 'entries' is not an object")
    for rel, entry in entries.items():
        if not _safe_relative(rel):
            raise ValueError(f"entry {rel!r} is not a relative path inside the cache")
        if not isinstance(entry, dict) or not _safe_relative(entry.get("file")):
            raise ValueError(f"entry {rel!r} has no 'file' that is a relative path")
        size, digest, kind = entry.get("size"), entry.get("sha256"), entry.get("kind")
        if isinstance(size, bool) or not isinstance(size, int) or size < 0:
            raise ValueError(f"entry {rel!r} has size {size!r}, not a byte count")
        if not isinstance(digest, str) or not _HEX64.match(digest):
            raise ValueError(f"entry {rel!r} has sha256 {digest!r}, not 64 hex digits")
        if kind not in _KINDS:
            raise ValueError(f"entry {rel!r} has kind {kind!r}, not one of {_KINDS}")
    return entries


def _base_url(value: str) -> str:
    return value.strip().rstrip("/") + "/"


def _check_base_url(base: str) -> None:
    """ValueError unless ``base`` is an http(s) address with a host, or a file:// one."""
    try:
        parts = urllib.parse.urlsplit(base)
        parts.port  # noqa: B018 - raises for a port that is not a number in range
    except ValueError as exc:
        raise ValueError(f"it is not a valid address ({exc})") from None
    if parts.scheme not in ("http", "https", "file"):
        raise ValueError(f"its scheme is {parts.scheme or 'missing'!r}, not http, https or file")
    if parts.scheme != "file" and not parts.hostname:
        raise ValueError("it names no host")


def entry_deadline(size: int) -> float:
    """Seconds an entry of ``size`` bytes may take to download, over all attempts:
    :data:`ENTRY_DEADLINE_S` plus the size at :data:`MIN_BYTES_PER_S` (60 s plus one
    second per MiB by default)."""
    return ENTRY_DEADLINE_S + size / MIN_BYTES_PER_S


def _entry_url(base: str, file: str) -> str:
    return urllib.parse.urljoin(base, urllib.parse.quote(file))


def _warn(message: str, stacklevel: int) -> None:
    warnings.warn(message, MirrorWarning, stacklevel=stacklevel + 1)


def _manifest(base: str) -> dict | None:
    """The checked entries of the manifest at ``base``, fetched once per process."""
    with _manifest_lock:
        if base in _manifests:
            return _manifests[base]
        url = base + MANIFEST
        try:
            _check_base_url(base)
            url = _entry_url(base, MANIFEST)
            with tempfile.TemporaryDirectory(prefix="hopslite-manifest-") as tmp:
                path = download(
                    url,
                    Path(tmp) / MANIFEST,
                    progress=False,
                    timeout=READ_TIMEOUT_S,
                    deadline=MANIFEST_DEADLINE_S,
                    max_bytes=MANIFEST_MAX_BYTES,
                    record_checksum=False,
                    network_hint=f"Check {URL_VARIABLE}",
                )
                try:
                    doc = json.loads(path.read_text(encoding="utf-8"))
                except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                    raise ValueError(f"it is not JSON: {exc}") from None
                entries = _checked_entries(doc)
        except Exception as exc:  # noqa: BLE001 - whatever went wrong, the chapter computes
            entries = None
            _warn(
                f"the published cache {url} cannot be used ({_reason(exc)}); every entry "
                "is computed locally in this session",
                stacklevel=4,
            )
        _manifests[base] = entries
        return entries


def _give_up(base: str) -> None:
    """Use no more of the mirror at ``base`` in this process (it timed out or is unreachable)."""
    with _manifest_lock:
        _manifests[base] = None


def _reason(exc: BaseException) -> str:
    return str(exc) if isinstance(exc, (DataError, ValueError)) else f"{type(exc).__name__}: {exc}"


def _relative_to_cache(path: Path) -> str | None:
    try:
        return path.resolve().relative_to(cache_dir().resolve()).as_posix()
    except ValueError:
        return None  # an entry outside the cache folder (an explicit root or folder)


def _progress_wanted(size: int) -> bool:
    return not progress_disabled() and size >= PROGRESS_FROM_BYTES


def _download_entry(url: str, entry: dict, rel: str) -> Path:
    """Download one entry into the staging folder, verified; resume a broken transfer."""
    name = hashlib.sha256(rel.encode()).hexdigest()[:32] + (
        ".npy" if entry["kind"] == "npy" else ".tar"
    )
    staged = cache_dir(STAGING) / name
    part = staged.with_name(staged.name + ".part")
    end = time.monotonic() + entry_deadline(entry["size"])
    for attempt in range(1, ATTEMPTS + 1):
        before = part.stat().st_size if part.is_file() else 0
        try:
            return download(
                url,
                staged,
                sha256=entry["sha256"],
                size=entry["size"],
                progress=_progress_wanted(entry["size"]),
                record_checksum=False,
                timeout=READ_TIMEOUT_S,
                deadline=max(end - time.monotonic(), 0.0),
                network_hint=f"Check {URL_VARIABLE}",
            )
        except NetworkError:
            grew = part.is_file() and part.stat().st_size > before
            if attempt == ATTEMPTS or not grew or time.monotonic() >= end:
                raise  # the .part stays: a later miss resumes it


def _unpack_published_tar(archive: Path, folder: Path) -> None:
    """Unpack a tar as :func:`~hopslite.data.publish.publish` writes it into ``folder``, or raise DataError.

    Uncompressed, members with safe relative names (:func:`_safe_relative`), regular
    files and folders only (no links, devices, FIFOs or sparse files), each name once;
    every member is checked before anything is written.
    """
    with open(archive, "rb") as f:
        head = f.read(512)
    if head.startswith(
        (b"\x1f\x8b", b"BZh", b"\xfd7zXZ\x00", b"PK\x03\x04")
    ):  # gzip, bzip2, xz, zip
        raise DataError(
            "the archive is compressed or a zip; the published format is an uncompressed tar"
        )
    try:
        with tarfile.open(archive, mode="r:") as tar:
            members = tar.getmembers()
            seen, total = set(), 0
            for member in members:
                name = member.name.rstrip("/") if member.isdir() else member.name
                if not _safe_relative(name):
                    raise DataError(
                        f"refusing member {member.name!r}: its path is absolute or "
                        "outside the target folder"
                    )
                if not (
                    member.isdir()
                    or (
                        member.type in (tarfile.REGTYPE, tarfile.AREGTYPE)
                        and not member.issparse()
                    )
                ):
                    what = (
                        "a link"
                        if member.issym() or member.islnk()
                        else "not a regular file or folder"
                    )
                    raise DataError(f"refusing member {member.name!r}: {what}")
                if name in seen:
                    raise DataError(f"refusing member {member.name!r}: it appears twice")
                seen.add(name)
                total += member.size
            if total > archive.stat().st_size:
                raise DataError(
                    f"its members claim {total} bytes, more than the archive's "
                    f"{archive.stat().st_size}"
                )
            for member in members:
                target = folder / member.name.rstrip("/")
                if member.isdir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                with tar.extractfile(member) as src, open(target, "xb") as dst:
                    shutil.copyfileobj(src, dst)
                if target.stat().st_size != member.size:
                    raise DataError(f"member {member.name!r} is truncated")
    except (tarfile.TarError, EOFError, OSError) as exc:
        raise DataError(
            f"the archive cannot be read as an uncompressed tar ({type(exc).__name__}: {exc})"
        ) from None


def _check_world(folder: Path, name: str) -> None:
    """Raise DataError unless ``folder`` is a dataset named ``name`` whose images are JPEGs.

    ``dataset.json`` must be what :class:`hopslite.data.datasets.Dataset` accepts, with
    ``name`` equal to the entry's folder name (and a generator key that starts with the
    folder's key suffix, when it has one); every image listed must be a complete JPEG
    that decodes (to ``image_size``, when given).
    """
    from .datasets import Dataset

    if not (folder / COMPLETE_MARKER).is_file():
        raise DataError(f"the archive has no {COMPLETE_MARKER}, which marks a dataset complete")

    def hide(exc: Exception) -> str:
        return str(exc).replace(str(folder), "<entry>")  # the temporary folder's name says nothing

    try:
        dataset = Dataset(folder)
    except (ValueError, OSError) as exc:
        raise DataError(f"the world is not a valid dataset ({hide(exc)})") from None
    if dataset.name != name:
        raise DataError(f"its {COMPLETE_MARKER} names {dataset.name!r}, not {name!r}")
    generator = dataset.meta.get("generator")
    suffix = name.rsplit("-", 1)[-1]
    key = generator.get("key") if isinstance(generator, dict) else None
    if isinstance(key, str) and not key.startswith(suffix):
        raise DataError(f"its generator key {key[:12]!r}... does not match the entry's {suffix!r}")
    size = dataset.meta.get("image_size")
    for condition in dataset.conditions:
        for image in dataset.image_paths(condition):
            data = image.read_bytes()
            complete = data.startswith(b"\xff\xd8") and data.endswith(b"\xff\xd9")  # SOI ... EOI
            if image.suffix.lower() not in (".jpg", ".jpeg") or not complete:
                raise DataError(
                    f"{image.relative_to(folder).as_posix()} is not a complete JPEG file"
                )
        try:
            pixels = dataset.images(condition)  # decodes every image; a failure names the file
        except ValueError as exc:
            raise DataError(f"an image does not decode ({hide(exc)})") from None
        if size is not None and pixels.shape[2:0:-1] != tuple(size):
            raise DataError(
                f"the images of {condition} are {pixels.shape[2]} x {pixels.shape[1]} pixels; "
                f"{COMPLETE_MARKER} says {size[0]} x {size[1]}"
            )


def _place(staged: Path, path: Path, kind: str) -> None:
    """Move a verified download into the cache at ``path``, atomically, once it is
    in the published format (a ``.npy`` file; a tar of a valid world)."""
    try:
        if kind == "npy":
            with open(staged, "rb") as f:
                if f.read(6) != b"\x93NUMPY":
                    raise DataError("the file is not a .npy array")
            with atomic_path(path) as tmp:
                shutil.move(staged, tmp)
            return
        with atomic_dir(path) as tmp:
            _unpack_published_tar(staged, tmp)
            _check_world(tmp, path.name)
    finally:
        staged.unlink(missing_ok=True)


def fetch_entry(path: str | os.PathLike, kind: str) -> bool:
    """Fetch the missing cache entry at ``path`` from the published cache, if it has it.

    Does nothing (returns False) unless ``$HOPSLITE_CACHE_URL`` names a published
    cache (:func:`publish`), ``path`` lies in the cache folder and the manifest lists
    it with this ``kind``. The manifest is fetched once per process. The entry is
    downloaded into the cache's staging folder (a broken transfer resumes with an HTTP
    ``Range`` request), checked against the manifest's size and SHA-256, and renamed
    (``npy``) or unpacked (``folder``: no absolute paths, no ``..``, no links; the
    ``dataset.json`` marker required) into place atomically. Call it while holding the
    entry's :func:`hopslite.data.cache.entry_lock`, after a miss, and then read the
    entry through the usual validated path.

    Parameters
    ----------
    path : path-like
        Where the entry belongs (a ``.npy`` file or a dataset folder in the cache).
    kind : {"npy", "folder"}
        What the caller expects there.

    Returns
    -------
    bool
        True when the entry was fetched and placed. False when there is no mirror or
        it lacks the entry; and after any failure, which is reported as one
        :class:`MirrorWarning` (the caller then computes the entry locally).
    """
    if kind not in _KINDS:
        raise ValueError(f"kind must be one of {_KINDS}; got {kind!r}")
    value = os.environ.get(URL_VARIABLE, "").strip()
    if not value:
        return False
    path = Path(path)
    rel = _relative_to_cache(path)
    if rel is None:
        return False
    base = _base_url(value)
    entries = _manifest(base)
    entry = None if entries is None else entries.get(rel)
    if entry is None:
        return False
    url = _entry_url(base, entry["file"])
    try:
        if entry["kind"] != kind:
            raise ValueError(f"the manifest lists it as {entry['kind']!r}, not {kind!r}")
        if entry["size"] > MAX_ENTRY_BYTES:
            raise ValueError(
                f"the manifest lists {entry['size']} bytes, more than the "
                f"{MAX_ENTRY_BYTES} the mirror fetches (MAX_ENTRY_BYTES)"
            )
        _place(_download_entry(url, entry, rel), path, kind)
    except NetworkError as exc:  # unreachable, stalled or too slow: not tried again
        _give_up(base)
        _warn(
            f"cannot fetch the cache entry {rel} from {url} ({_reason(exc)}); it is computed "
            "locally, and so is every entry in this session",
            stacklevel=3,
        )
        return False
    except Exception as exc:  # noqa: BLE001 - whatever went wrong, the caller computes
        _warn(
            f"cannot fetch the cache entry {rel} from {url} ({_reason(exc)}); it is computed locally",
            stacklevel=3,
        )
        return False
    return True
