"""Datasets on disk: the folder layout every chapter, test and benchmark reads.

A dataset is a folder holding a ``dataset.json`` and one subfolder per condition
(traverse, season, time of day, or the ``references`` / ``queries`` split of a landmark
set); ``docs/data_layout.md`` describes the layout in full. Two kinds exist:

``"sequence"``
    ``<condition>/<index>.png|jpg``: every condition holds the same N images and index
    i shows place i in every condition. Labels are ``arange(N)``; a match is correct
    when ``|i - j| <= tolerance``.
``"landmarks"``
    ``<condition>/<label>/<name>.png|jpg``: unstructured sets (Google Landmarks v2
    micro, :func:`hopslite.data.world.render_landmarks`) with a variable number of images
    per landmark; a match is correct when the labels are equal.

Precomputed descriptors may be stored beside the images, in
``descriptors/<method>/<condition>.npy`` (row i = image i of that condition in loader
order), with an optional ``descriptors/<method>/meta.json``.

What a loader reads: only ``dataset.json``, the condition folders it lists, their image
files and ``descriptors/<method>/`` inside the dataset folder. Condition and method names
that leave the folder (``..``, a path) are refused, and so is a symbolic link (folder,
image, descriptor file) that resolves outside it, unless the dataset is opened with
``allow_external_links=True``. Image headers are checked before decoding: a file that
is not a PNG or JPEG, or claims more than
:data:`~hopslite.data.images.MAX_IMAGE_PIXELS` pixels, is refused with a ValueError
naming it. The checks of the folder are :mod:`~hopslite.data.layout`'s, the decoding
:mod:`~hopslite.data.images`'.

Datasets are found by name in the *data roots* (:mod:`~hopslite.data.roots`): the
``root`` argument when given, else the folders listed in ``$HOPSLITE_DATA`` (separated
by ``os.pathsep``), else ``~/.local/share/hopslite``; rendered procedural worlds in
``cache_dir("worlds")`` are always searched last.
"""

from __future__ import annotations

import json
import os
import re
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .._optional import optional_import
from .cache import atomic_path, save_npy_atomic
from .images import MAX_IMAGE_PIXELS, decode_image  # noqa: F401 (the limit, re-exported)
from .layout import (  # noqa: F401 (KINDS, IMAGE_SUFFIXES, re-exported)
    DESCRIPTORS,
    IMAGE_SUFFIXES,
    KINDS,
    check_inside,
    check_plain_name,
    image_files,
    natural_key,
    read_dataset_json,
)
from .roots import DEFAULT_DATA_ROOT, data_roots, dataset_folders, list_datasets

__all__ = ["Dataset", "load_dataset", "list_datasets", "data_roots", "DEFAULT_DATA_ROOT"]

_CACHE_ENTRIES = 4  # decoded conditions kept in memory per Dataset


class Dataset:
    """A place-recognition dataset in the hopslite folder layout.

    Create it with :func:`load_dataset` (or ``Dataset(path)``). The folder is
    validated on construction (``dataset.json``, condition folders, file naming);
    images are decoded only when asked for and the last few decoded conditions are
    kept in memory.

    Parameters
    ----------
    path : path-like
        The dataset folder.
    allow_external_links : bool
        Follow symbolic links (condition or label folders, images, descriptor files)
        that resolve outside the dataset folder. Off by default: such a link raises a
        ValueError naming it.

    Attributes
    ----------
    name : str
        ``dataset.json``'s name.
    kind : str
        ``"sequence"`` or ``"landmarks"``.
    path : Path
        The dataset folder.
    conditions : tuple of str
        Condition folder names, in ``dataset.json`` order.
    tolerance : int
        Sequence frames: a match j for query i is correct when ``|i - j| <= tolerance``.
        Landmarks: 0 (labels must be equal).
    meta : dict
        The whole of ``dataset.json``.
    """

    def __init__(self, path: str | os.PathLike, *, allow_external_links: bool = False):
        self.path = Path(path).expanduser().resolve()
        self.allow_external_links = bool(allow_external_links)
        if not self.path.is_dir():
            raise FileNotFoundError(f"dataset folder {self.path} does not exist")
        if (self.path / "dataset.json").is_symlink():
            self._inside(self.path / "dataset.json")
        meta = read_dataset_json(self.path / "dataset.json")
        self.meta = meta
        self.name: str = meta["name"]
        self.kind: str = meta["kind"]
        self.conditions: tuple[str, ...] = tuple(meta["conditions"])
        self.tolerance: int = int(meta["tolerance"])
        self._files: dict[str, list[Path]] = {}
        self._labels: dict[str, np.ndarray] = {}
        self._label_names: tuple[str, ...] = ()
        self._cache: OrderedDict = OrderedDict()
        for cond in self.conditions:
            if not (self.path / cond).is_dir():
                raise FileNotFoundError(
                    f"condition folder {self.path / cond} listed in dataset.json is missing"
                )
            self._inside(self.path / cond)
        if self.kind == "sequence":
            self._index_sequence()
        else:
            self._index_landmarks()

    def _inside(self, path: Path) -> Path:
        return check_inside(path, self.path, self.allow_external_links)

    def _images_of(self, folder: Path) -> list[Path]:
        return image_files(folder, self.path, self.allow_external_links)

    # -- indexing -------------------------------------------------------------------
    def _index_sequence(self) -> None:
        for cond in self.conditions:
            folder = self.path / cond
            by_index: dict[int, Path] = {}
            for p in self._images_of(folder):
                if not (p.stem.isascii() and p.stem.isdigit()):
                    raise ValueError(
                        f"{p}: sequence images must be named <index>{p.suffix} "
                        f"(an integer in ASCII digits 0-9, zero-padding allowed)"
                    )
                i = int(p.stem)
                if i in by_index:
                    raise ValueError(
                        f"{folder}: index {i} appears twice ({by_index[i].name}, {p.name})"
                    )
                by_index[i] = p
            if not by_index:
                raise ValueError(f"condition folder {folder} holds no .png/.jpg images")
            n = len(by_index)
            missing = sorted(set(range(n)) - set(by_index))
            if missing:
                extra = sorted(i for i in by_index if i >= n)
                raise ValueError(
                    f"{folder}: indices must be contiguous 0..{n - 1}; "
                    f"missing {missing[:5]}{'...' if len(missing) > 5 else ''}, "
                    f"beyond the end {extra[:5]}{'...' if len(extra) > 5 else ''}"
                )
            self._files[cond] = [by_index[i] for i in range(n)]
        lengths = {c: len(f) for c, f in self._files.items()}
        first = self.conditions[0]
        for cond, n in lengths.items():
            if n != lengths[first]:
                raise ValueError(
                    f"{self.path}: condition {cond!r} has {n} images; expected "
                    f"{lengths[first]} like {first!r} (a sequence needs 1:1 correspondence)"
                )
        places = self.meta.get("places")
        if places is not None and places != lengths[first]:
            raise ValueError(
                f"{self.path / 'dataset.json'} says places={places}, but the condition "
                f"folders hold {lengths[first]} images each"
            )
        labels = np.arange(lengths[first], dtype=np.int64)
        for cond in self.conditions:
            self._labels[cond] = labels
        self._label_names = tuple(str(i) for i in range(lengths[first]))

    def _index_landmarks(self) -> None:
        groups: dict[str, dict[str, list[Path]]] = {}
        for cond in self.conditions:
            folder = self.path / cond
            stray = self._images_of(folder)
            if stray:
                raise ValueError(
                    f"{stray[0]}: landmark images must sit in a label folder, "
                    f"<condition>/<label>/<name>{stray[0].suffix}"
                )
            groups[cond] = {}
            for sub in sorted(
                p for p in folder.iterdir() if p.is_dir() and not p.name.startswith(".")
            ):
                if sub.is_symlink():
                    self._inside(sub)
                files = sorted(self._images_of(sub), key=lambda p: natural_key(p.name))
                if files:
                    groups[cond][sub.name] = files
            if not groups[cond]:
                raise ValueError(
                    f"condition folder {folder} holds no <label>/ folders with images"
                )
        names = sorted({n for g in groups.values() for n in g}, key=natural_key)
        numeric = all(re.fullmatch(r"[0-9]+", n) for n in names)
        code = {n: (int(n) if numeric else k) for k, n in enumerate(names)}
        self._label_names = tuple(names)
        for cond in self.conditions:
            order = sorted(groups[cond], key=natural_key)
            files, labels = [], []
            for n in order:
                files += groups[cond][n]
                labels += [code[n]] * len(groups[cond][n])
            self._files[cond] = files
            self._labels[cond] = np.asarray(labels, dtype=np.int64)

    def _check_condition(self, condition: str) -> str:
        if not isinstance(condition, str) or condition not in self._files:
            raise ValueError(
                f"unknown condition {condition!r} for dataset {self.name!r}; "
                f"expected one of {list(self.conditions)}"
            )
        return condition

    # -- public API -----------------------------------------------------------------
    @property
    def n_places(self) -> int:
        """Number of places: N images per condition (sequence) or distinct labels (landmarks)."""
        if self.kind == "sequence":
            return len(self._files[self.conditions[0]])
        return len(self._label_names)

    @property
    def label_names(self) -> tuple[str, ...]:
        """Label folder names (landmarks) or ``str(i)`` (sequence), sorted naturally.

        For landmark folders that are not all integers, ``labels()`` returns the
        position of the folder's name in this tuple.
        """
        return self._label_names

    def image_paths(self, condition: str) -> list[Path]:
        """Return the N image files of ``condition`` in loader order (row order).

        Sequence: sorted by numeric index. Landmarks: by label folder, then file name
        (natural sort, so ``img2`` comes before ``img10``).
        """
        return list(self._files[self._check_condition(condition)])

    def __len__(self) -> int:
        return self.n_places

    def labels(self, condition: str) -> np.ndarray:
        """Return the (N,) int64 place label of every image of ``condition``.

        Sequence: ``arange(N)``. Landmarks: the label folder as an integer when every
        label folder name is an integer, else its index in :attr:`label_names`.
        """
        return self._labels[self._check_condition(condition)].copy()

    def images(self, condition: str, size: tuple[int, int] | None = None) -> np.ndarray:
        """Decode every image of ``condition``.

        Parameters
        ----------
        condition : str
            One of :attr:`conditions`.
        size : (width, height), optional
            Resize every image to this size (``cv2.INTER_AREA``). Required when the
            images of the condition differ in size (typical of landmark sets).

        Returns
        -------
        (N, H, W, 3) uint8 array, RGB, in :meth:`image_paths` order (a fresh copy).

        Raises
        ------
        ValueError
            An image cannot be decoded (the message names the file), the sizes differ
            and ``size`` is None, or ``size`` is not two positive integers.
        """
        cv2 = optional_import("cv2")

        self._check_condition(condition)
        if size is not None:
            if (
                len(size) != 2
                or not all(
                    isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in size
                )
                or min(size) < 1
            ):
                raise ValueError(f"size must be (width, height) positive integers; got {size!r}")
            size = (int(size[0]), int(size[1]))
        key = (condition, size)
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key].copy()
        paths = self._files[condition]
        workers = min(4, os.cpu_count() or 1)
        if len(paths) > 64 and workers > 1:
            with ThreadPoolExecutor(workers) as pool:  # cv2 decodes without the GIL
                imgs = list(pool.map(decode_image, paths, chunksize=64))
        else:
            imgs = [decode_image(p) for p in paths]
        if size is not None:
            imgs = [
                im
                if im.shape[1::-1] == size
                else cv2.resize(im, size, interpolation=cv2.INTER_AREA)
                for im in imgs
            ]
        else:
            shapes = {im.shape for im in imgs}
            if len(shapes) > 1:
                raise ValueError(
                    f"images of {self.path / condition} differ in size "
                    f"({len(shapes)} sizes, e.g. {sorted(shapes)[:3]}); pass size=(width, height)"
                )
        out = np.stack(imgs)
        self._cache[key] = out
        while len(self._cache) > _CACHE_ENTRIES:
            self._cache.popitem(last=False)
        return out.copy()

    def descriptor_methods(self) -> list[str]:
        """Return the sorted names of methods with stored descriptors (any condition)."""
        folder = self.path / DESCRIPTORS
        if not folder.is_dir():
            return []
        return sorted(p.name for p in folder.iterdir() if p.is_dir() and any(p.glob("*.npy")))

    def descriptors(self, method: str, condition: str) -> np.ndarray | None:
        """Return stored descriptors of ``condition`` computed by ``method``.

        Parameters
        ----------
        method : str
            Folder name below ``descriptors/``.
        condition : str
            One of :attr:`conditions`.

        Returns
        -------
        (N, D) float32 array, row i for image i of :meth:`image_paths`, or None when
        ``descriptors/<method>/<condition>.npy`` does not exist.

        Raises
        ------
        ValueError
            The file is not a 2-D numeric array, has a row count other than N, or holds
            NaN/inf; the message names the file.
        """
        self._check_condition(condition)
        check_plain_name(method, "method")
        path = self.path / DESCRIPTORS / method / f"{condition}.npy"
        if not path.is_file():
            return None
        self._inside(path)
        try:
            arr = np.load(path, allow_pickle=False)
        except Exception as exc:  # noqa: BLE001 - corrupt file of any sort
            raise ValueError(f"cannot read descriptors {path}: {exc}") from None
        n = len(self._files[condition])
        if arr.ndim != 2 or arr.dtype.kind not in "biuf" or arr.shape[1] == 0:
            raise ValueError(
                f"descriptors {path} must be a 2-D numeric array (N, D); "
                f"got shape {arr.shape} and dtype {arr.dtype}"
            )
        if arr.shape[0] != n:
            raise ValueError(
                f"descriptors {path} has {arr.shape[0]} rows; expected {n}, "
                f"one per image of condition {condition!r}"
            )
        arr = np.ascontiguousarray(arr, dtype=np.float32)
        if not np.isfinite(arr).all():
            row = int(np.argwhere(~np.isfinite(arr))[0][0])
            raise ValueError(f"descriptors {path} contains NaN or inf (first at row {row})")
        return arr

    def descriptor_meta(self, method: str) -> dict:
        """Return ``descriptors/<method>/meta.json`` as a dict ({} when absent)."""
        check_plain_name(method, "method")
        path = self.path / DESCRIPTORS / method / "meta.json"
        if not path.is_file():
            return {}
        self._inside(path)
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"{path} is not valid JSON: {exc}") from None

    def save_descriptors(
        self, method: str, condition: str, descriptors, meta: dict | None = None
    ) -> Path:
        """Store (N, D) descriptors of ``condition`` atomically; return the file path.

        ``meta`` (JSON-serialisable: extractor, image size, dimension...) is written to
        ``descriptors/<method>/meta.json`` when given.
        """
        from .._validation import check_matrix

        self._check_condition(condition)
        check_plain_name(method, "method")
        if method.startswith("."):
            raise ValueError(f"method must be a plain folder name; got {method!r}")
        arr = check_matrix(descriptors, "descriptors", dtype=np.float32)
        n = len(self._files[condition])
        if arr.shape[0] != n:
            raise ValueError(
                f"descriptors has {arr.shape[0]} rows; expected {n}, one per image of {condition!r}"
            )
        folder = self.path / DESCRIPTORS / method
        path = save_npy_atomic(folder / f"{condition}.npy", arr)
        if meta is not None:
            with atomic_path(folder / "meta.json") as tmp:
                tmp.write_text(json.dumps(meta, indent=2, sort_keys=True, default=repr))
        return path

    def summary(self) -> str:
        """One line for a reader: name, kind, places, tolerance and images per condition.

        Unlike the repr it leaves out the folder, a path of the machine that ran it.
        """
        counts = ", ".join(f"{c}={len(self._files[c])}" for c in self.conditions)
        return (
            f"{self.name} ({self.kind}): {self.n_places} places, tolerance {self.tolerance}, "
            f"images: {counts}"
        )

    def __repr__(self) -> str:
        counts = ", ".join(f"{c}={len(self._files[c])}" for c in self.conditions)
        return (
            f"Dataset({self.name!r}, kind={self.kind!r}, places={self.n_places}, "
            f"tolerance={self.tolerance}, images: {counts}, path='{self.path}')"
        )


def load_dataset(
    name_or_path: str | os.PathLike, root=None, *, allow_external_links: bool = False
) -> Dataset:
    """Open a dataset by folder path or by name.

    Parameters
    ----------
    name_or_path : str or path
        A dataset folder (holding ``dataset.json``), or the name of a folder in one
        of the data roots (see :func:`data_roots`). A name also matches the ``name``
        in a dataset's ``dataset.json``.
    root : path or sequence of paths, optional
        Data roots to search instead of ``$HOPSLITE_DATA`` / the default root.
    allow_external_links : bool
        Follow symbolic links that resolve outside the dataset folder (refused by
        default, see the module docstring).

    Returns
    -------
    Dataset

    Raises
    ------
    FileNotFoundError
        No such dataset; the message lists the roots searched and the datasets found.
    ValueError
        The dataset folder breaks the layout (see :class:`Dataset`).
    """
    if isinstance(name_or_path, Dataset):
        return name_or_path
    text = os.fspath(name_or_path)
    direct = Path(text).expanduser()
    looks_like_path = (
        isinstance(name_or_path, os.PathLike)
        or os.sep in text
        or (os.altsep is not None and os.altsep in text)
    )
    if looks_like_path or (direct / "dataset.json").is_file():
        if not direct.is_dir():
            raise FileNotFoundError(f"dataset folder {direct} does not exist")
        return Dataset(direct, allow_external_links=allow_external_links)
    roots = data_roots(root)
    try:
        check_plain_name(text, "dataset name")
    except ValueError:
        raise ValueError(
            f"dataset name {text!r} is not a plain folder name; give a path to a dataset "
            "folder, or the name of a folder in the data roots"
        ) from None
    for r in roots:
        if (r / text / "dataset.json").is_file():
            return Dataset(r / text, allow_external_links=allow_external_links)
    for r in roots:  # fall back to the name declared inside dataset.json
        for p in dataset_folders(r):
            try:
                declared = json.loads((p / "dataset.json").read_text(encoding="utf-8")).get("name")
            except (OSError, ValueError, AttributeError):
                continue
            if declared == text:
                return Dataset(p, allow_external_links=allow_external_links)
    found = sorted({p.name for r in roots for p in dataset_folders(r)})
    raise FileNotFoundError(
        f"dataset {text!r} not found; searched {[str(r) for r in roots]} "
        f"(set HOPSLITE_DATA or pass root=); datasets found: {found or 'none'}"
    )
