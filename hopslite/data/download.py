"""Resumable, verified, atomic downloads and safe archive extraction.

The machinery behind ``data_scripts/`` (the real datasets) and
:mod:`hopslite.data.mirror` (the published cache). Standard library only (``urllib``,
``tarfile``, ``zipfile``), plus ``tqdm`` for an optional progress bar. The rules every
helper follows:

- A download streams into ``<dest>.part`` and is renamed to ``<dest>`` only once its
  size and SHA-256 check out, so a final file is always a complete, verified file.
- A ``.part`` left by an interrupted run is resumed with an HTTP ``Range`` request; a
  server that ignores ``Range`` (answers 200), answers 206 from another offset, or
  answers 416 with a total that is not the ``.part``'s size, is read again from byte 0.
- A body shorter than its ``Content-Length`` / ``Content-Range`` (a connection closed
  early) is never promoted: it stays in ``.part`` for a resume and the call raises
  :class:`NetworkError`; a longer one is removed (:class:`ChecksumError`).
- A body is never written past the expected ``size`` (or ``max_bytes``): an answer
  that announces more is refused before its body is read, one that sends more is cut
  off there and removed. ``deadline`` bounds the whole call, not only each read: a
  server that trickles its answer is disconnected when the time is up
  (:mod:`hopslite.data.deadline`).
- Where no checksum is published, the SHA-256 of the first complete download is
  recorded in a sidecar ``<dest>.sha256`` and every later use is checked against it.
- Archives are extracted into a temporary folder beside the target and renamed into
  place (:func:`hopslite.data.cache.atomic_dir`); members that would escape it are
  refused, and so are links when the caller asks (:func:`extract_members`).
- Failures raise :class:`DataError` subclasses with one-line messages.
"""

from __future__ import annotations

import errno
import hashlib
import http.client
import os
import shutil
import socket
import sys
import tarfile
import urllib.error
import urllib.request
import zipfile
from collections.abc import Mapping
from pathlib import Path

from .deadline import Watchdog, watched_opener

__all__ = [
    "DataError",
    "NetworkError",
    "DownloadError",
    "ChecksumError",
    "sha256_file",
    "download",
    "extract",
    "extract_members",
]

USER_AGENT = "hopslite/0.1 (+urllib)"
_CHUNK = 1 << 16
#: What a network failure's message suggests by default.
NETWORK_HINT = "Check the internet connection"


class DataError(Exception):
    """A download, its verification or an extraction failed; the message says why in one line."""


class NetworkError(DataError):
    """The host could not be reached (no network, DNS failure, refused, timed out)."""


class DownloadError(DataError):
    """The server answered, but not with the file (HTTP 404, 403, ...)."""


class ChecksumError(DataError):
    """A downloaded file has the wrong size or SHA-256; it was removed."""


def progress_disabled() -> bool:
    """True when ``$HOPSLITE_PROGRESS`` turns hopslite's progress bars off ("0", "false",
    "no" or "off", any case): ``make book`` and ``make test`` set it."""
    return os.environ.get("HOPSLITE_PROGRESS", "").strip().lower() in {"0", "false", "no", "off"}


def sha256_file(path: str | os.PathLike) -> str:
    """Hex SHA-256 of a file's bytes, read in 64 KiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _sidecar(dest: Path) -> Path:
    return dest.with_name(dest.name + ".sha256")


# ----------------------------------------------------------------------- network


def _explain_network(url: str, reason, hint: str) -> str:
    try:
        host = urllib.request.urlparse(url).netloc or url
    except ValueError:
        host = url
    if isinstance(reason, socket.gaierror):
        why = "the host name could not be resolved (no network or DNS failure)"
    elif (
        isinstance(reason, ConnectionRefusedError)
        or getattr(reason, "errno", None) == errno.ECONNREFUSED
    ):
        why = "the connection was refused"
    elif isinstance(reason, (socket.timeout, TimeoutError)):
        why = "the connection timed out"
    elif isinstance(reason, OSError) and getattr(reason, "errno", None) in (
        errno.ENETUNREACH,
        errno.EHOSTUNREACH,
    ):
        why = "the network is unreachable"
    else:
        why = " ".join(str(reason).split()) or type(reason).__name__  # one line, whatever came
    return f"cannot download {url}: {why} (host {host}). {hint}"


def _open(
    url: str,
    headers: Mapping[str, str],
    timeout: float,
    hint: str,
    watchdog: Watchdog | None = None,
):
    watchdog = watchdog or Watchdog(None)
    try:
        request = urllib.request.Request(url, headers={"User-Agent": USER_AGENT, **headers})
        return watched_opener(watchdog).open(request, timeout=watchdog.remaining(timeout))
    except urllib.error.HTTPError as exc:
        if exc.code == 416:  # range not satisfiable: handled by the caller
            return exc
        exc.close()
        raise DownloadError(f"cannot download {url}: HTTP {exc.code} {exc.reason}") from None
    except urllib.error.URLError as exc:
        raise NetworkError(_explain_network(url, exc.reason, hint)) from None
    except (ConnectionError, TimeoutError, OSError, http.client.HTTPException) as exc:
        if watchdog.expired:
            raise NetworkError(_explain_network(url, watchdog.reason(), hint)) from None
        raise NetworkError(_explain_network(url, exc, hint)) from None
    except ValueError as exc:  # a malformed address (e.g. "http://[::1")
        raise NetworkError(f"cannot download {url}: not a valid address ({exc})") from None


def _content_range_start(value: str | None) -> int | None:
    # "bytes 100-199/200" -> 100
    if not value or not value.startswith("bytes "):
        return None
    try:
        return int(value[6:].split("-", 1)[0])
    except ValueError:
        return None


def _content_range_total(value: str | None) -> int | None:
    # "bytes 100-199/200" or "bytes */200" -> 200; "bytes 0-99/*" -> None
    if not value or not value.startswith("bytes ") or "/" not in value:
        return None
    tail = value.rsplit("/", 1)[1].strip()
    return int(tail) if tail.isdigit() else None


def _verify(path: Path, url: str, size: int | None, sha256: str | None) -> str:
    """Check ``path``'s size and SHA-256; remove it and raise on a mismatch."""
    actual_size = path.stat().st_size
    if size is not None and actual_size != size:
        path.unlink(missing_ok=True)
        raise ChecksumError(
            f"{url}: downloaded {actual_size} bytes; expected {size}. "
            "The partial file was removed; run again to retry"
        )
    digest = sha256_file(path)
    if sha256 is not None and digest.lower() != sha256.lower():
        path.unlink(missing_ok=True)
        raise ChecksumError(
            f"{url}: SHA-256 {digest} does not match the expected {sha256.lower()}. "
            "The corrupted file was removed; run again to retry"
        )
    return digest


def download(
    url: str,
    dest: str | os.PathLike,
    *,
    sha256: str | None = None,
    size: int | None = None,
    headers: Mapping[str, str] | None = None,
    progress: bool = True,
    timeout: float = 60.0,
    deadline: float | None = None,
    max_bytes: int | None = None,
    record_checksum: bool = True,
    network_hint: str = NETWORK_HINT,
) -> Path:
    """Download ``url`` to ``dest``, resuming a ``.part`` file and verifying it.

    Parameters
    ----------
    url : str
        HTTP(S) (or ``file://``) address of the file.
    dest : path-like
        Final path. Nothing is written there until the file is complete and verified.
    sha256 : str, optional
        Published hex SHA-256. Without it, the digest of the first complete download
        is recorded in ``<dest>.sha256`` (when ``record_checksum``) and later runs
        verify the existing file against that sidecar.
    size : int, optional
        Expected size in bytes. No more than this is ever written: an answer announcing
        more is refused unread, one sending more is cut off and removed.
    headers : mapping, optional
        Extra request headers (e.g. ``Authorization`` for Kaggle).
    progress : bool
        Show a tqdm progress bar on stderr.
    timeout : float
        Socket timeout in seconds: the longest wait for the connection or for any byte.
    deadline : float, optional
        Seconds the whole call may take (connection, every read, both attempts); when
        they are up the connection is shut and :class:`NetworkError` raised, the bytes
        received staying in ``.part``. Default: no bound beyond ``timeout`` per read.
    max_bytes : int, optional
        Refuse a file larger than this (when ``size`` is not given), as for ``size``.
    record_checksum : bool
        Write the sidecar when no ``sha256`` is given.
    network_hint : str
        The advice that ends a :class:`NetworkError`'s message.

    Returns
    -------
    Path to the verified file.

    Raises
    ------
    NetworkError
        No network, DNS failure, connection refused or timed out.
    DownloadError
        The server answered with an HTTP error (404, 403, ...).
    ChecksumError
        Size or SHA-256 mismatch, or more bytes than ``size`` / ``max_bytes``; the bad
        file is removed and no final file is left.
    """
    watchdog = Watchdog(deadline)
    try:
        return _download(
            url,
            Path(dest),
            sha256,
            size,
            headers,
            progress,
            timeout,
            watchdog,
            size if size is not None else max_bytes,
            record_checksum,
            network_hint,
        )
    finally:
        watchdog.cancel()


def _too_long(url: str, limit: int, part: Path) -> ChecksumError:
    part.unlink(missing_ok=True)
    return ChecksumError(
        f"{url}: the server sends more than the {limit} bytes expected; "
        "the partial file was removed"
    )


def _download(
    url,
    dest,
    sha256,
    size,
    headers,
    progress,
    timeout,
    watchdog,
    limit,
    record_checksum,
    network_hint,
) -> Path:
    """:func:`download`'s body; ``limit`` is the most bytes the file may have."""
    dest.parent.mkdir(parents=True, exist_ok=True)
    expected = sha256
    sidecar = _sidecar(dest)
    if expected is None and sidecar.is_file():
        expected = sidecar.read_text().split()[0]

    if dest.is_file():  # already there: verify it once more, else fetch again
        try:
            _verify(dest, url, size, expected)
            return dest
        except ChecksumError:
            print(
                f"warning: {dest} failed verification and was removed; downloading again",
                file=sys.stderr,
            )

    part = dest.with_name(dest.name + ".part")
    headers = dict(headers or {})
    for attempt in range(2):
        offset = part.stat().st_size if part.is_file() else 0
        if size is not None and offset > size:
            part.unlink()
            offset = 0
        if size is not None and offset == size:
            break  # complete .part from an earlier run: only verify
        request_headers = dict(headers)
        if offset:
            request_headers["Range"] = f"bytes={offset}-"
        response = _open(url, request_headers, timeout, network_hint, watchdog)
        if isinstance(response, urllib.error.HTTPError):  # 416
            remote = _content_range_total(response.headers.get("Content-Range"))
            response.close()
            if offset and attempt == 0:
                if remote == offset:  # the .part is already the whole file: verify below
                    break
                # A .part longer than the remote file, or of unknown relation to it: junk.
                print(
                    f"note: {part.name} holds {offset} bytes but the server has "
                    f"{'an unknown number of' if remote is None else remote} bytes; starting again from byte 0",
                    file=sys.stderr,
                )
                part.unlink()
                continue
            raise DownloadError(f"cannot download {url}: HTTP 416 Range Not Satisfiable")
        with response:
            status = getattr(response, "status", 200)
            content_range = response.headers.get("Content-Range")
            length = response.headers.get("Content-Length")
            length = int(length) if length and length.strip().isdigit() else None
            if status == 206:
                start = _content_range_start(content_range)
                if start != offset:
                    if offset and attempt == 0:
                        print(
                            f"note: asked {url} for bytes from {offset}, the server answered from "
                            f"{start}; starting again from byte 0",
                            file=sys.stderr,
                        )
                        part.unlink()
                        continue
                    raise DownloadError(
                        f"cannot download {url}: HTTP 206 from byte {start} when byte {offset} "
                        f"was asked for (Content-Range {content_range!r})"
                    )
                mode = "ab" if offset else "wb"
                total = _content_range_total(content_range)
                if total is None and length is not None:
                    total = offset + length
            else:
                if offset:
                    print(
                        f"note: the server did not resume {url} (HTTP {status}); starting again from byte 0",
                        file=sys.stderr,
                    )
                mode, offset = "wb", 0
                total = length
            if limit is not None and total is not None and total > limit:
                raise _too_long(url, limit, part)
            bar = None
            if progress:
                from tqdm.auto import tqdm

                bar = tqdm(
                    total=total if total is not None else size,
                    initial=offset,
                    unit="B",
                    unit_scale=True,
                    unit_divisor=1024,
                    desc=dest.name,
                    file=sys.stderr,
                    leave=False,
                )
            try:
                # read1: what has arrived, so that a stall keeps every byte received
                read = getattr(response, "read1", response.read)
                written = offset
                with open(part, mode) as f:
                    while True:
                        try:
                            chunk = read(_CHUNK)
                        except (
                            ConnectionError,
                            TimeoutError,
                            OSError,
                            http.client.HTTPException,
                        ) as exc:
                            chunk, error = b"", exc
                        else:
                            error = None
                        if watchdog.expired or error is not None:
                            f.flush()
                            why = watchdog.reason() if watchdog.expired else error
                            raise NetworkError(
                                _explain_network(url, why, network_hint)
                                + f"; {part.stat().st_size if part.exists() else 0} bytes kept in {part.name} for a resume"
                            ) from None
                        if not chunk:
                            break
                        if limit is not None and written + len(chunk) > limit:
                            f.close()
                            raise _too_long(url, limit, part)
                        written += len(chunk)
                        f.write(chunk)
                        if bar is not None:
                            bar.update(len(chunk))
            finally:
                if bar is not None:
                    bar.close()
        received = part.stat().st_size
        if total is not None and received < total:
            # http.client returns b"" when the connection closes early: never promote that.
            raise NetworkError(
                f"cannot download {url}: the connection closed after {received} of {total} "
                f"bytes; {received} bytes kept in {part.name} for a resume (run again)"
            )
        if total is not None and received > total:
            part.unlink(missing_ok=True)
            raise ChecksumError(
                f"{url}: received {received} bytes but the server announced {total}. "
                "The partial file was removed; run again to retry"
            )
        break

    digest = _verify(part, url, size, expected)
    os.replace(part, dest)
    if sha256 is None and record_checksum and not sidecar.is_file():
        sidecar.write_text(f"{digest}  {dest.name}\n")
    return dest


# -------------------------------------------------------------------- archives


def _is_within(base: Path, target: Path) -> bool:
    try:
        target.resolve().relative_to(base.resolve())
        return True
    except ValueError:
        return False


def _check_member_name(archive: Path, name: str, base: Path) -> None:
    """Refuse an archive member whose path is absolute or leaves ``base``."""
    parts = name.replace("\\", "/").split("/")
    if (
        name.startswith(("/", "\\"))
        or (len(name) > 1 and name[1] == ":")  # a Windows drive
        or ".." in parts
        or not _is_within(base, base / name)
    ):
        raise DataError(
            f"{archive}: refusing member {name!r}: its path is absolute or outside the target folder"
        )


def _archive_kind(path: Path) -> str:
    name = path.name.lower()
    if zipfile.is_zipfile(path):
        return "zip"
    if tarfile.is_tarfile(path):
        return "tar"
    raise DataError(f"{path} is not a zip or tar archive (name {name!r})")


def extract_members(
    archive: str | os.PathLike, folder: str | os.PathLike, *, links: bool = True
) -> None:
    """Unpack a zip or tar(.gz/.bz2/.xz) archive into the existing folder ``folder``.

    Every member is checked before anything is written: a member with an absolute
    path or a ``..`` component, a device file, a link pointing outside ``folder``, a
    zip member that is a symbolic link (zipfile cannot create one) and, with
    ``links=False``, any symbolic or hard link, is refused with a one-line
    :class:`DataError`, as is an unreadable archive. Use it inside a temporary folder
    that is renamed into place afterwards (as :func:`extract` does), so that a refused
    or broken archive leaves nothing behind.

    Parameters
    ----------
    archive : path-like
        The archive file.
    folder : path-like
        The folder to unpack into (normally a fresh temporary folder).
    links : bool
        Whether (in-folder) symbolic and hard links are allowed.
    """
    archive, folder = Path(archive), Path(folder)
    kind = _archive_kind(archive)
    try:
        if kind == "zip":
            with zipfile.ZipFile(archive) as zf:
                for member in zf.infolist():
                    _check_member_name(archive, member.filename, folder)
                    if (member.external_attr >> 16) & 0o170000 == 0o120000:
                        # zipfile would write the link's target path as the file's content
                        raise DataError(
                            f"{archive}: refusing member {member.filename!r}: a symbolic link"
                        )
                zf.extractall(folder)
            return
        with tarfile.open(archive) as tf:
            members = tf.getmembers()
            for member in members:
                _check_member_name(archive, member.name, folder)
                if member.isdev():
                    raise DataError(f"{archive}: refusing member {member.name!r}: a device file")
                if not links and (member.issym() or member.islnk()):
                    raise DataError(f"{archive}: refusing member {member.name!r}: a link")
            if hasattr(tarfile, "data_filter"):
                tf.extractall(folder, members=members, filter="data")
            else:  # pragma: no cover - Python < 3.11.4
                for member in members:
                    if (member.issym() or member.islnk()) and not _is_within(
                        folder, (folder / member.name).parent / member.linkname
                    ):
                        raise DataError(f"{archive}: refusing member {member.name!r}")
                tf.extractall(folder, members=members)
    except DataError:
        raise
    except getattr(tarfile, "FilterError", ()) as exc:  # refused by the data filter
        name = getattr(getattr(exc, "tarinfo", None), "name", "?")
        raise DataError(f"{archive}: refusing member {name!r}: {exc}") from None
    except (tarfile.TarError, zipfile.BadZipFile, EOFError, OSError) as exc:
        raise DataError(f"cannot extract {archive}: {type(exc).__name__}: {exc}") from None


def extract(
    archive: str | os.PathLike, dest: str | os.PathLike, *, strip_single_root: bool = False
) -> Path:
    """Extract a zip or tar(.gz/.bz2/.xz) archive into ``dest``, atomically.

    The archive is unpacked (:func:`extract_members`) into a temporary folder beside
    ``dest``, which is renamed to ``dest`` only when every member was written. Members
    with absolute paths or ``..`` components, links pointing outside, and device files
    are refused with a one-line :class:`DataError` (nothing is extracted), as are
    unreadable archives.

    Parameters
    ----------
    archive : path-like
        The archive file.
    dest : path-like
        Target folder; must not exist yet (an existing one is returned untouched).
    strip_single_root : bool
        When the archive holds one top-level folder only, put its contents directly
        in ``dest``.

    Returns
    -------
    Path to ``dest``.
    """
    from .cache import atomic_dir

    archive, dest = Path(archive), Path(dest)
    if dest.is_dir():
        return dest
    _archive_kind(archive)  # not an archive: refused before a temporary folder is made
    with atomic_dir(dest) as tmp:
        extract_members(archive, tmp)
        if strip_single_root:
            entries = [p for p in tmp.iterdir() if p.name != "__MACOSX"]
            if len(entries) == 1 and entries[0].is_dir():
                inner = entries[0]
                for child in list(inner.iterdir()):
                    shutil.move(str(child), str(tmp / child.name))
                inner.rmdir()
    return dest
