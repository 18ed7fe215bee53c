"""Shared machinery for the data scripts: resumable, verified, atomic downloads.

The downloader, its checks and the safe extraction live in the package
(:mod:`hopslite.data.download`, also used by the published cache,
:mod:`hopslite.data.mirror`); this module re-exports them under the names the scripts
and their tests use, with the scripts' advice on a network failure (``--from``), and
adds what only the scripts need: the data root, Kaggle credentials and
:func:`run_cli`. Every download follows the rules of :mod:`hopslite.data.download`
(a ``.part`` renamed only once verified, resumed with ``Range``, a sidecar SHA-256
where none is published, archives unpacked atomically with escaping members refused).
Failures raise :class:`DataScriptError` subclasses with one-line messages; the
command-line entry points turn them into ``error: ...`` on stderr and exit code 1
(2 for a bad argument, :class:`ArgumentError`, including argparse's own errors).
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from hopslite.data import download as _core
from hopslite.data.download import (  # noqa: F401 - re-exported for the scripts
    ChecksumError,
    DownloadError,
    NetworkError,
    _archive_kind,
    extract,
    sha256_file,
)

__all__ = [
    "DataScriptError",
    "NetworkError",
    "DownloadError",
    "ChecksumError",
    "CredentialsError",
    "ArgumentError",
    "ArgumentParser",
    "data_root",
    "writable_folder",
    "plain_name",
    "sha256_file",
    "download",
    "extract",
    "kaggle_credentials",
    "basic_auth_header",
    "run_cli",
]

#: A failure the data scripts explain in one line (no traceback for the user); every
#: download and extraction error of :mod:`hopslite.data.download` is one.
DataScriptError = _core.DataError

_FROM_HINT = "Check the internet connection, or fetch the file elsewhere and pass it with --from"


def download(url: str, dest: str | os.PathLike, **kwargs) -> Path:
    """:func:`hopslite.data.download.download` (same arguments), advising ``--from``
    when the host cannot be reached."""
    kwargs.setdefault("network_hint", _FROM_HINT)
    return _core.download(url, dest, **kwargs)


class CredentialsError(DataScriptError):
    """Credentials needed for a download (Kaggle) are missing."""


class ArgumentError(DataScriptError):
    """A command-line argument (or the function argument behind it) is wrong; the
    scripts exit with status 2."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse, with its errors as :class:`ArgumentError` (one ``error:`` line, exit 2,
    through :func:`run_cli`) instead of a usage block."""

    def error(self, message):
        raise ArgumentError(message)


def plain_name(value: str, what: str) -> str:
    """``value`` if it is a plain folder name
    (:func:`hopslite.data.datasets.check_plain_name`), else :class:`ArgumentError`."""
    from hopslite.data.datasets import check_plain_name

    try:
        return check_plain_name(value, what)
    except ValueError as exc:
        raise ArgumentError(str(exc)) from None


def writable_folder(path: str | os.PathLike, what: str) -> Path:
    """Create the folder ``path`` if needed and check that files can be written in it;
    :class:`ArgumentError` naming ``what`` otherwise (a file, an unwritable folder)."""
    path = Path(path).expanduser()
    if path.exists() and not path.is_dir():
        raise ArgumentError(f"{what} {path} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise ArgumentError(
            f"{what} {path} cannot be written to ({exc.strerror or exc})"
        ) from None
    return path


# --------------------------------------------------------------------------- paths


def data_root(root: str | os.PathLike | None = None) -> Path:
    """Return the data root: ``root``, else ``$HOPSLITE_DATA``'s first entry, else
    ``~/.local/share/hopslite``.

    Parameters
    ----------
    root : path-like, optional
        An explicit root (the scripts' ``--root``); ``~`` is expanded.

    Returns
    -------
    Path (not created).
    """
    if root:
        return Path(root).expanduser()
    env = os.environ.get("HOPSLITE_DATA", "")
    first = next((p for p in env.split(os.pathsep) if p.strip()), None)
    if first:
        return Path(first.strip()).expanduser()
    return Path.home() / ".local" / "share" / "hopslite"


# ------------------------------------------------------------------ credentials


def kaggle_credentials() -> tuple[str, str]:
    """Return the Kaggle ``(username, key)``.

    Read from ``$KAGGLE_USERNAME`` and ``$KAGGLE_KEY``, else from
    ``$KAGGLE_CONFIG_DIR/kaggle.json`` (default ``~/.kaggle/kaggle.json``).

    Raises
    ------
    CredentialsError
        Neither source holds both values; the message says how to get them.
    """
    user, key = os.environ.get("KAGGLE_USERNAME"), os.environ.get("KAGGLE_KEY")
    if user and key:
        return user, key
    config = Path(os.environ.get("KAGGLE_CONFIG_DIR") or Path.home() / ".kaggle") / "kaggle.json"
    if config.is_file():
        try:
            data = json.loads(config.read_text())
            if data.get("username") and data.get("key"):
                return str(data["username"]), str(data["key"])
        except (OSError, ValueError):
            pass
        problem = f"{config} does not hold a 'username' and a 'key'"
    else:
        problem = f"no {config} and no KAGGLE_USERNAME/KAGGLE_KEY in the environment"
    raise CredentialsError(
        f"Kaggle credentials are missing: {problem}. Create an API token at "
        "https://www.kaggle.com/settings (Account > API > Create New Token), save it as "
        "~/.kaggle/kaggle.json (chmod 600) or set KAGGLE_USERNAME and KAGGLE_KEY, accept the "
        "data set's terms on its Kaggle page, then run again (or download the archive "
        "yourself and pass it with --from)"
    )


def basic_auth_header(user: str, key: str) -> dict[str, str]:
    """``{"Authorization": "Basic ..."}`` for HTTP basic authentication."""
    token = base64.b64encode(f"{user}:{key}".encode()).decode("ascii")
    return {"Authorization": f"Basic {token}"}


# ------------------------------------------------------------------------- CLI


def run_cli(main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """Run ``main(argv)``, turning :class:`DataScriptError` into a one-line error.

    Returns the exit code: ``main``'s own, 2 for a bad argument, 1 for another
    data-script error, 130 on Ctrl-C.
    """
    try:
        return int(main(argv) or 0)
    except ArgumentError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except DataScriptError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(
            "interrupted; a partial download is kept as .part and resumed next time",
            file=sys.stderr,
        )
        return 130
