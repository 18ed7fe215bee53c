"""The rules of a dataset folder: ``dataset.json``, plain names, links that stay inside.

:class:`hopslite.data.datasets.Dataset` opens a folder through these checks
(``docs/data_layout.md`` describes the layout): :func:`read_dataset_json` validates the
keys of ``dataset.json``, :func:`check_plain_name` refuses a condition, method or
dataset name that would leave its folder, :func:`check_inside` refuses a symbolic link
that resolves outside the dataset, and :func:`image_files` lists a folder's images in
the order :func:`natural_key` sorts them. Every refusal is a ValueError naming the file
or the name.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

__all__ = [
    "KINDS",
    "IMAGE_SUFFIXES",
    "DESCRIPTORS",
    "check_plain_name",
    "check_inside",
    "natural_key",
    "image_files",
    "read_dataset_json",
]

#: The two kinds of dataset: one image per place in every condition, or labelled sets.
KINDS = ("sequence", "landmarks")
#: File suffixes (lower case) the loader reads as images.
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
#: The folder of a dataset that holds stored descriptors (never a condition).
DESCRIPTORS = "descriptors"
_REQUIRED_KEYS = {"name": str, "kind": str, "conditions": list, "tolerance": int}


def check_plain_name(value, what: str) -> str:
    """Return ``value`` if it names one entry inside a folder, else raise ValueError.

    Refused: non-strings, empty names, ``.`` and ``..``, and names holding a path
    separator or a NUL byte (they would leave the folder).
    """
    if not isinstance(value, str) or not value:
        raise ValueError(f"{what} must be a non-empty folder name; got {value!r}")
    if (
        value in (".", "..")
        or any(c in value for c in ("/", "\\", "\0"))
        or (os.altsep and os.altsep in value)
    ):
        raise ValueError(f"{what} must be a plain folder name inside the dataset; got {value!r}")
    return value


def check_inside(path: Path, root: Path, allow_external_links: bool) -> Path:
    """Return ``path``, or raise ValueError when it resolves outside ``root`` (a link).

    ``root`` is a resolved dataset folder; with ``allow_external_links`` nothing is
    checked.
    """
    if allow_external_links:
        return path
    real = path.resolve()
    if real != root and root not in real.parents:
        raise ValueError(
            f"{path} resolves to {real}, outside the dataset folder {root}; the loader "
            "does not follow links out of a dataset (open it with allow_external_links=True "
            "to allow them)"
        )
    return path


def natural_key(name: str):
    """Sort key that orders the digit runs of ``name`` by value (``img2`` before ``img10``)."""
    # ASCII digits only: "²" is a digit to str.isdigit but not to int()
    return [int(t) if t.isascii() and t.isdigit() else t for t in re.split(r"([0-9]+)", name)]


def image_files(
    folder: Path, root: Path | None = None, allow_external_links: bool = True
) -> list[Path]:
    """Image files of ``folder`` (not hidden, an :data:`IMAGE_SUFFIXES` suffix), unsorted.

    A symbolic link among them must resolve inside ``root`` (:func:`check_inside`)
    when ``root`` is given.
    """
    out = []
    with os.scandir(folder) as entries:
        for e in entries:
            if e.name.startswith(".") or Path(e.name).suffix.lower() not in IMAGE_SUFFIXES:
                continue
            p = Path(e.path)
            if e.is_symlink() and root is not None:
                check_inside(p, root, allow_external_links)
            if e.is_file():
                out.append(p)
    return out


def read_dataset_json(path: Path) -> dict:
    """Read and validate a ``dataset.json``; return it as a dict.

    Required: ``name`` (str), ``kind`` (one of :data:`KINDS`), ``conditions`` (a
    non-empty list of distinct plain folder names, not :data:`DESCRIPTORS`) and
    ``tolerance`` (int >= 0); optional: ``image_size`` ([width, height]) and ``places``
    (int >= 1). FileNotFoundError when the file is missing, ValueError naming the file
    and the key otherwise.
    """
    if not path.is_file():
        raise FileNotFoundError(f"no dataset.json in {path.parent}: expected {path}")
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path} must hold a JSON object; got {type(meta).__name__}")
    for key, typ in _REQUIRED_KEYS.items():
        if key not in meta:
            raise ValueError(f"{path} lacks the key {key!r} (required: {sorted(_REQUIRED_KEYS)})")
        value = meta[key]
        if not isinstance(value, typ) or isinstance(value, bool):
            raise ValueError(f"{path}: {key!r} must be a JSON {typ.__name__}; got {value!r}")
    if meta["kind"] not in KINDS:
        raise ValueError(f"{path}: 'kind' must be one of {KINDS}; got {meta['kind']!r}")
    conds = meta["conditions"]
    if not conds or not isinstance(conds, list):
        raise ValueError(
            f"{path}: 'conditions' must be a non-empty list of folder names; got {conds!r}"
        )
    for c in conds:
        try:
            check_plain_name(c, "condition")
        except ValueError:
            raise ValueError(
                f"{path}: 'conditions' must be a non-empty list of plain folder names inside "
                f"the dataset; got {c!r} in {conds!r}"
            ) from None
    if len(set(conds)) != len(conds):
        raise ValueError(f"{path}: 'conditions' lists a folder twice: {conds!r}")
    if DESCRIPTORS in conds:
        raise ValueError(f"{path}: {DESCRIPTORS!r} is reserved and cannot be a condition")
    if meta["tolerance"] < 0:
        raise ValueError(f"{path}: 'tolerance' must be >= 0; got {meta['tolerance']}")
    size = meta.get("image_size")
    if size is not None and not (
        isinstance(size, list)
        and len(size) == 2
        and all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in size)
    ):
        raise ValueError(f"{path}: 'image_size' must be [width, height]; got {size!r}")
    places = meta.get("places")
    if places is not None and (
        not isinstance(places, int) or isinstance(places, bool) or places < 1
    ):
        raise ValueError(f"{path}: 'places' must be a positive integer; got {places!r}")
    return meta
