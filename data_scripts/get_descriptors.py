"""Download descriptors that their authors computed and published, for a prepared data set.

Usage::

    python -m data_scripts.get_descriptors --list
    python -m data_scripts.get_descriptors DATASET --method M [--root R] [--from DIR] [--force]

``get_dataset`` fetches images and ``extract_descriptors`` computes descriptors here;
this script fetches descriptors computed elsewhere (e.g. HDC-DELF of Gardens Point,
from the authors' MATLAB pipeline). It writes the same layout as ``extract_descriptors``:
``<root>/<DATASET>/descriptors/<method>/<condition>.npy`` (N, D) float32, row i = image
i of the condition, and ``meta.json``. The data set must have been prepared first
(``python -m data_scripts.get_dataset DATASET``).

Every source is one entry of :data:`SOURCES`: the repository and pinned commit the files
come from, one MATLAB file per condition (with its size and SHA-256), the variable that
holds the matrix, and the ``meta.json`` fields. The files are downloaded with the
resumable, verified downloads of :mod:`data_scripts._download`; every matrix is checked
(the variable exists, one row per image, one dimension for all conditions, finite values)
before anything is written, and the method folder is assembled in a temporary folder
and renamed into place, so a failed run leaves no folder that looks complete.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np

from data_scripts import _download as dl
from data_scripts._download import ArgumentError, DataScriptError

__all__ = ["SOURCES", "get", "read_matrix", "main"]

_VPR_LOIHI = "vidurayashan/VPR_Loihi"
_VPR_LOIHI_COMMIT = "0f74e0084eda36fa41258b297a0ff0965dc1f19a"
_GP_HDC_DELF = "datasets/descriptors/GardensPointWalking/{}/delf_hdc_4096_ortho_sigma_nx5ny7.mat"

#: Stored descriptor sources, keyed by (data set, method). ``base_url`` + ``/`` + a
#: file's ``path`` is its address; the same ``path`` below a checkout of the repository
#: is what ``--from DIR`` reads. ``size`` and ``sha256`` are pins (``None``: recorded on
#: first download, as in ``get_dataset``). ``meta`` becomes ``meta.json``, completed with
#: the dimension, the source dtype and the SHA-256 of each file.
SOURCES: dict[tuple[str, str], dict] = {
    ("gardens-point", "hdc-delf"): {
        "title": "HDC-DELF (Neubert and Schubert, CVPR 2021), 4096-D, as published in "
        f"{_VPR_LOIHI}",
        "repository": _VPR_LOIHI,
        "commit": _VPR_LOIHI_COMMIT,
        "base_url": f"https://raw.githubusercontent.com/{_VPR_LOIHI}/{_VPR_LOIHI_COMMIT}",
        "variable": "Y",
        "dimensions": 4096,
        "files": {
            # sizes and digests of the git blobs at the pinned commit (not published by
            # the authors; computed from a snapshot of the repository)
            "day_left": {
                "path": _GP_HDC_DELF.format("day_left"),
                "size": 3788404,
                "sha256": "7b263e1f62c103d34b7a7fb73b5d89894b2a5339ecbbb18ae292d6a4a85931f0",
            },
            "day_right": {
                "path": _GP_HDC_DELF.format("day_right"),
                "size": 3788440,
                "sha256": "be7d582c2aeefd64ff185ece7cfcf87ee53604e3c6b553db19160600ebe84ec2",
            },
            "night_right": {
                "path": _GP_HDC_DELF.format("night_right"),
                "size": 3782069,
                "sha256": "ceeb06642f6650d6b89b5c039ed4b0e3651e21d7405d1848534d2f014054f18c",
            },
        },
        "meta": {
            "extractor": "HDC-DELF: DELF local features (1024-D at the keypoints) projected to "
            "4096-D and bundled with their image positions (5 x 7 grid encoding), Neubert and "
            "Schubert, 'Hyperdimensional computing as a framework for systematic aggregation "
            "of image descriptors', CVPR 2021",
            "source": f"public repository {_VPR_LOIHI} at commit {_VPR_LOIHI_COMMIT}, "
            + _GP_HDC_DELF.format("<condition>")
            + " (MATLAB variable Y, 200 x 4096); row i is image i of the condition",
            "license": "not stated in the source repository",
        },
    }
}


def read_matrix(path: str | os.PathLike, variable: str, rows: int) -> np.ndarray:
    """Read the matrix ``variable`` of the MATLAB file ``path`` and check it.

    Parameters
    ----------
    path : path-like
        A MATLAB ``.mat`` file (versions 4 to 7.2, what :func:`scipy.io.loadmat` reads).
    variable : str
        Name of the variable holding the descriptors, one row per image.
    rows : int
        The number of images the matrix must have rows for.

    Returns
    -------
    (rows, D) array in the file's dtype (real, finite).

    Raises
    ------
    DataScriptError
        The file cannot be read, has no ``variable``, or it is not a real (rows, D)
        matrix of finite values; the one-line message names the file.
    """
    from scipy.io import loadmat

    path = Path(path)
    try:
        data = loadmat(path, variable_names=[variable])
    except Exception as exc:  # noqa: BLE001 - a corrupt file fails in many ways
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise DataScriptError(f"{path}: not a readable MATLAB file ({reason})") from None
    if variable not in data:
        raise DataScriptError(f"{path}: no variable {variable!r} in the MATLAB file")
    matrix = np.asarray(data[variable])
    if matrix.dtype.kind not in "fiu":
        raise DataScriptError(
            f"{path}: {variable} is not a real numeric matrix (MATLAB class {matrix.dtype})"
        )
    if matrix.ndim != 2 or matrix.shape[0] != rows or matrix.shape[1] < 1:
        raise DataScriptError(
            f"{path}: {variable} has shape {matrix.shape}; expected ({rows}, D), one row per image"
        )
    if not np.isfinite(matrix).all():
        raise DataScriptError(f"{path}: {variable} holds NaN or infinite values")
    return matrix


def _dataset_info(dataset_dir: Path) -> dict:
    """``dataset.json`` of a prepared data set; :class:`ArgumentError` when there is none."""
    meta_file = dataset_dir / "dataset.json"
    if not meta_file.is_file():
        raise ArgumentError(
            f"{dataset_dir} is not a prepared data set (no dataset.json); run "
            f"python -m data_scripts.get_dataset {dataset_dir.name} first"
        )
    try:
        info = json.loads(meta_file.read_text(encoding="utf-8"))
        conditions, places = list(info["conditions"]), int(info["places"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DataScriptError(f"cannot read {meta_file}: {exc}") from None
    return {"conditions": conditions, "places": places}


def _fetch(entry: dict, condition: str, work: Path, source: Path | None, progress: bool):
    """The verified file of ``condition``: downloaded into ``work`` or taken from ``source``."""
    spec = entry["files"][condition]
    if source is not None:
        path = source / spec["path"]
        if not path.is_file():
            raise ArgumentError(f"--from {source}: no file {spec['path']}")
        digest = dl.sha256_file(path)
        if spec.get("sha256") and digest != spec["sha256"]:
            raise dl.ChecksumError(
                f"{path}: SHA-256 {digest} does not match {spec['sha256']} (the file at commit "
                f"{entry['commit']}); check out that commit"
            )
        return path
    return dl.download(
        f"{entry['base_url'].rstrip('/')}/{spec['path']}",
        work / f"{condition}.mat",
        sha256=spec.get("sha256"),
        size=spec.get("size"),
        progress=progress,
    )


def _discard_download(path: Path) -> None:
    """Remove a downloaded file whose content is bad, with its recorded digest, so the next
    run fetches it again instead of trusting it."""
    path.unlink(missing_ok=True)
    path.with_name(path.name + ".sha256").unlink(missing_ok=True)


def _write(out_dir: Path, arrays: dict[str, np.ndarray], meta: dict, force: bool) -> None:
    """Write the method folder in a temporary folder and rename it to ``out_dir``; an older
    folder (with ``force``) is put back when writing fails and removed when it succeeds."""
    from hopslite.data.cache import atomic_dir, save_npy_atomic

    old = None
    if out_dir.exists():
        if not force:  # appeared while downloading
            raise ArgumentError(f"{out_dir} exists; pass --force to replace it")
        old = out_dir.with_name(f".{out_dir.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        os.replace(out_dir, old)
    try:
        with atomic_dir(out_dir) as tmp:
            for condition, matrix in arrays.items():
                save_npy_atomic(tmp / f"{condition}.npy", matrix)
            (tmp / "meta.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    except BaseException:
        if old is not None and not out_dir.exists():
            os.replace(old, out_dir)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def get(
    dataset: str,
    method: str,
    root: str | os.PathLike | None = None,
    *,
    source: str | os.PathLike | None = None,
    force: bool = False,
    progress: bool = True,
    keep_downloads: bool = False,
) -> Path:
    """Download the stored descriptors ``(dataset, method)`` of :data:`SOURCES`.

    Parameters
    ----------
    dataset, method : str
        A key of :data:`SOURCES`, e.g. ``("gardens-point", "hdc-delf")``.
    root : path-like, optional
        Data root (default: :func:`data_scripts._download.data_root`); ``<root>/<dataset>``
        must be a prepared data set.
    source : path-like, optional
        A checkout of the source repository at the pinned commit, read instead of
        downloading.
    force : bool
        Replace existing ``descriptors/<method>/``.
    progress : bool
        Show download progress bars.
    keep_downloads : bool
        Keep ``<root>/.downloads/<dataset>-<method>/`` after success.

    Returns
    -------
    Path of ``<root>/<dataset>/descriptors/<method>/``: one (N, D) float32 ``.npy`` per
    condition of the source and ``meta.json`` (the entry's ``meta`` plus ``dimensions``,
    ``dtype`` and each file's address, size and SHA-256 under ``files``).
    """
    if (dataset, method) not in SOURCES:
        known = ", ".join(f"{d} --method {m}" for d, m in SOURCES)
        raise ArgumentError(f"no stored descriptors {method!r} for {dataset!r}; known: {known}")
    entry = SOURCES[(dataset, method)]
    root_dir = dl.data_root(root)
    dataset_dir = root_dir / dataset
    info = _dataset_info(dataset_dir)
    missing = [c for c in entry["files"] if c not in info["conditions"]]
    if missing:
        raise DataScriptError(
            f"{dataset_dir} has no condition(s) {missing}; it has {info['conditions']}"
        )
    out_dir = dataset_dir / "descriptors" / method
    if out_dir.exists() and not force:
        raise ArgumentError(f"{out_dir} exists; pass --force to replace it")
    if source is not None:
        source = Path(source).expanduser()
        if not source.is_dir():
            raise ArgumentError(f"--from {source}: not a folder (a checkout of the repository)")

    work = root_dir / ".downloads" / f"{dataset}-{method}"
    arrays: dict[str, np.ndarray] = {}
    files: dict[str, dict] = {}
    source_dtypes = set()
    for condition, spec in entry["files"].items():
        path = _fetch(entry, condition, work, source, progress)
        try:
            matrix = read_matrix(path, entry["variable"], info["places"])
            with np.errstate(over="ignore"):
                arrays[condition] = matrix.astype(np.float32)
            if not np.isfinite(arrays[condition]).all():
                raise DataScriptError(f"{path}: {entry['variable']} holds values beyond float32")
        except DataScriptError:
            if source is None:
                _discard_download(path)
            raise
        url = f"{entry['base_url'].rstrip('/')}/{spec['path']}"
        files[condition] = {
            "url": url,
            "size": path.stat().st_size,
            "sha256": spec.get("sha256") or dl.sha256_file(path),
        }
        source_dtypes.add(str(matrix.dtype))
    dims = {c: a.shape[1] for c, a in arrays.items()}
    expected = entry.get("dimensions")
    if len(set(dims.values())) != 1 or (expected and set(dims.values()) != {expected}):
        want = f"{expected} for each" if expected else "one for all"
        raise DataScriptError(f"{dataset}/{method}: dimensions {dims}; expected {want}")
    meta = {
        "extractor": entry["meta"]["extractor"],
        "dimensions": next(iter(dims.values())),
        "dtype": f"float32 (stored as {' and '.join(sorted(source_dtypes))} in the source)",
        "source": entry["meta"]["source"],
        "license": entry["meta"]["license"],
        "files": files,
        "fetched_by": "data_scripts.get_descriptors",
    }
    _write(out_dir, arrays, meta, force)
    if source is None and not keep_downloads:
        shutil.rmtree(work, ignore_errors=True)
    for condition, spec in entry["files"].items():
        if spec.get("sha256") is None or spec.get("size") is None:
            print(
                f"{dataset}/{method}: {condition} fetched without a pin: size "
                f"{files[condition]['size']} bytes, sha256 {files[condition]['sha256']} (pin "
                f'them as "size" and "sha256" in SOURCES[{(dataset, method)!r}])',
                file=sys.stderr,
            )
    print(
        f"{dataset}/{method}: {meta['dimensions']}-D descriptors of {list(arrays)} written to "
        f"{out_dir}",
        file=sys.stderr,
    )
    return out_dir


def _parser() -> argparse.ArgumentParser:
    p = dl.ArgumentParser(
        prog="python -m data_scripts.get_descriptors",
        description="Download published descriptors of a prepared data set into "
        "<root>/<dataset>/descriptors/<method>/.",
    )
    p.add_argument("dataset", nargs="?", help="a prepared data set, e.g. gardens-point")
    p.add_argument("--method", help="the stored descriptors, e.g. hdc-delf (see --list)")
    p.add_argument(
        "--root",
        help="data root (default: $HOPSLITE_DATA's first entry, else ~/.local/share/hopslite)",
    )
    p.add_argument(
        "--from",
        dest="source",
        metavar="DIR",
        help="a checkout of the source repository at the pinned commit instead of downloading",
    )
    p.add_argument("--force", action="store_true", help="replace existing descriptors")
    p.add_argument(
        "--keep-downloads", action="store_true", help="keep the downloaded files afterwards"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--list", action="store_true", help="list the stored descriptors and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.list or not args.dataset or not args.method:
        for (dataset, method), entry in SOURCES.items():
            print(f"{dataset:16s} --method {method:12s} {entry['title']}")
        return 0 if args.list else 2
    get(
        args.dataset,
        args.method,
        args.root,
        source=args.source,
        force=args.force,
        progress=not args.no_progress,
        keep_downloads=args.keep_downloads,
    )
    return 0


if __name__ == "__main__":
    sys.exit(dl.run_cli(main))
