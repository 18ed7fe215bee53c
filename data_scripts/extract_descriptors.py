"""Extract global descriptors for a prepared data set, with the paper's VPR networks.

Usage::

    python -m data_scripts.extract_descriptors DATASET --method M [--root R]
        [--device cpu|cuda] [--batch-size B] [--image-size H W]
        [--hub-source github|local] [--hub-repo REPO_OR_DIR] [--hub-entry NAME]
        [--hub-kwargs JSON] [--conditions C ...] [--force]

Writes ``<root>/<DATASET>/descriptors/<method>/<condition>.npy`` (N, D) float32, row i
= image i of the condition in loader order, and ``meta.json`` (method, args, dim,
date). The method folder is assembled in a temporary folder and renamed into place, so
an interrupted run leaves no partial descriptors.

Methods (:data:`METHODS`): ``default`` is the bundled extractor
(``hopslite.data.features.describe``); the others load a network through ``torch.hub``
(which needs ``torchvision`` for most of them, and downloads their weights on first
use). ``--hub-source local --hub-repo DIR`` loads ``DIR/hubconf.py`` instead, with
``torch.hub.load(DIR, entry, source="local")``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from data_scripts import _download as dl
from data_scripts._download import ArgumentError, DataScriptError

__all__ = ["METHODS", "extract", "list_images", "main"]

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

# Each method: torch.hub repository and entry point with its arguments, the input
# size (H, W) fed to it, the per-channel normalisation, a size multiple (DINOv2
# patches are 14 px) and the descriptor dimension the paper reports.
METHODS: dict[str, dict] = {
    "default": {
        "kind": "bundled",
        "dim": None,  # whatever hopslite.data.features.describe returns
        "notes": "hopslite.data.features.describe(images, extractor='default'); no download",
    },
    "cosplace": {
        "kind": "hub",
        "hub_repo": "gmberton/cosplace",
        "entry": "get_trained_model",
        "kwargs": {"backbone": "ResNet50", "fc_output_dim": 512},
        "image_size": (480, 640),
        "dim": 512,
        "confirmed": "gmberton/CosPlace hubconf.py; gmberton/VPR-methods-evaluation vpr_models/__init__.py",
    },
    "eigenplaces": {
        "kind": "hub",
        "hub_repo": "gmberton/eigenplaces",
        "entry": "get_trained_model",
        "kwargs": {"backbone": "ResNet50", "fc_output_dim": 512},
        "image_size": (480, 640),
        "dim": 512,
        "confirmed": "gmberton/EigenPlaces hubconf.py (available dims 128-2048; the paper uses 512)",
    },
    "salad": {
        "kind": "hub",
        "hub_repo": "serizba/salad",
        "entry": "dinov2_salad",
        "kwargs": {},
        "image_size": (322, 322),
        "multiple": 14,
        "dim": 8448,
        "confirmed": "serizba/salad hubconf.py; VPR-methods-evaluation vpr_models/salad.py (sizes rounded to x14)",
    },
    "boq": {
        "kind": "hub",
        "hub_repo": "amaralibey/bag-of-queries",
        "entry": "get_trained_boq",
        "kwargs": {"backbone_name": "dinov2", "output_dim": 12288},
        "image_size": (322, 322),
        "multiple": 14,
        "dim": 12288,
        "confirmed": "amaralibey/Bag-of-Queries hubconf.py (resnet50: 16384, dinov2: 12288); returns (desc, attns)",
    },
    "cricavpr": {
        "kind": "hub",
        "hub_repo": "Lu-Feng/CricaVPR",
        "entry": "trained_model",
        "kwargs": {},
        "image_size": (224, 224),
        "multiple": 14,
        "dim": 10752,
        "confirmed": "Lu-Feng/CricaVPR hubconf.py (DataParallel-wrapped; cross-image encoder: "
        "descriptors depend on the batch)",
    },
    "anyloc": {
        "kind": "hub",
        "hub_repo": "AnyLoc/DINO",
        "entry": "get_vlad_model",
        "kwargs": {"backbone": "DINOv2", "domain": "urban"},
        "image_size": (322, 322),
        "multiple": 14,
        "dim": 49152,
        "device_kwarg": "device",
        "confirmed": "AnyLoc/DINO hubconf.py (ViT-G/14 layer 31 value facet, 32 clusters: 32 x 1536 = 49152; "
        "needs einops and fast_pytorch_kmeans)",
    },
    "mixvpr": {
        "kind": "hub",
        "hub_repo": None,
        "entry": "get_mixvpr",
        "kwargs": {"descriptors_dimension": 4096},
        "image_size": (320, 320),
        "dim": 4096,
        "confirmed": "amaralibey/MixVPR has no hubconf.py; VPR-methods-evaluation vpr_models/mixvpr.py builds it "
        "(ResNet50, 320x320, weights on Google Drive)",
    },
    "netvlad": {
        "kind": "hub",
        "hub_repo": None,
        "entry": "netvlad",
        "kwargs": {"descriptors_dimension": 4096},
        "image_size": (480, 640),
        "dim": 4096,
        "confirmed": "no torch.hub entry upstream; the paper uses Patch-NetVLAD's NetVLAD (VGG16, Pitts30k, "
        "PCA-whitened to 4096); VPR-methods-evaluation vpr_models/netvlad.py has a PyTorch port",
    },
}
for _name, _m in METHODS.items():
    _m.setdefault("mean", IMAGENET_MEAN)
    _m.setdefault("std", IMAGENET_STD)
    _m.setdefault("multiple", 1)


# ------------------------------------------------------------------- dataset


def list_images(dataset_dir: Path) -> dict[str, list[Path]]:
    """Image paths per condition, in loader order.

    Uses ``hopslite.data.datasets.load_dataset`` when it is importable; otherwise reads
    ``dataset.json`` and sorts like the loader documents: by index for sequences,
    by label then name for landmark sets.

    Parameters
    ----------
    dataset_dir : Path
        ``<root>/<dataset>``.

    Returns
    -------
    dict: condition -> list of image paths.
    """
    meta_file = dataset_dir / "dataset.json"
    if not meta_file.is_file():
        raise DataScriptError(
            f"{dataset_dir} is not a prepared data set (no dataset.json); run "
            f"python -m data_scripts.get_dataset {dataset_dir.name} first"
        )
    try:
        from hopslite.data.datasets import load_dataset
    except ImportError:
        load_dataset = None
    if load_dataset is not None:
        try:
            ds = load_dataset(str(dataset_dir))
        except (ValueError, OSError) as exc:
            raise DataScriptError(f"cannot read the data set {dataset_dir}: {exc}") from None
        return {c: [Path(p) for p in ds.image_paths(c)] for c in ds.conditions}
    meta = json.loads(meta_file.read_text())
    exts = {".png", ".jpg", ".jpeg"}
    out = {}
    for condition in meta["conditions"]:
        folder = dataset_dir / condition
        if meta.get("kind") == "landmarks":
            files = [p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in exts]
            out[condition] = sorted(files, key=lambda p: (p.parent.name, p.name))
        else:
            files = [p for p in folder.iterdir() if p.suffix.lower() in exts]
            out[condition] = sorted(files, key=lambda p: int(p.stem))
    return out


# ---------------------------------------------------------------- extractors


def _load_batch(paths, size, multiple, mean, std):
    """Read images as an (B, 3, H, W) float32 array, resized and normalised, no torchvision."""
    from PIL import Image

    h, w = size
    if multiple > 1:
        h, w = (
            max(multiple, round(h / multiple) * multiple),
            max(multiple, round(w / multiple) * multiple),
        )
    batch = np.empty((len(paths), 3, h, w), dtype=np.float32)
    for i, p in enumerate(paths):
        try:
            with Image.open(p) as im:
                im = im.convert("RGB").resize((w, h), Image.BILINEAR)
                arr = np.asarray(im, dtype=np.float32) / 255.0
        except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
            raise DataScriptError(
                f"{p}: cannot decode the image ({type(exc).__name__}: {exc})"
            ) from None
        batch[i] = ((arr - np.asarray(mean, np.float32)) / np.asarray(std, np.float32)).transpose(
            2, 0, 1
        )
    return batch


def _load_hub_model(
    method: dict, hub_source: str, hub_repo: str | None, entry: str, kwargs: dict, device: str
):
    try:
        import torch
    except ImportError:
        raise DataScriptError(
            "torch is not installed; see data_scripts/README.md for the extra install"
        ) from None
    repo = hub_repo or method.get("hub_repo")
    if repo is None:
        raise DataScriptError(
            f"method {method['name']!r} has no torch.hub entry point upstream ({method['confirmed']}); pass "
            f"--hub-source local --hub-repo DIR with a hubconf.py that defines {entry!r}"
        )
    if method.get("device_kwarg") and method["device_kwarg"] not in kwargs:
        kwargs = {**kwargs, method["device_kwarg"]: device}
    try:
        if hub_source == "local":
            if not Path(repo).is_dir() or not (Path(repo) / "hubconf.py").is_file():
                raise DataScriptError(f"--hub-repo {repo}: no hubconf.py in that folder")
            model = torch.hub.load(str(repo), entry, source="local", **kwargs)
        else:
            model = torch.hub.load(repo, entry, source="github", trust_repo=True, **kwargs)
    except DataScriptError:
        raise
    except ModuleNotFoundError as exc:
        raise DataScriptError(
            f"loading {repo}:{entry} needs the module {exc.name!r}; install it (most hub models need torchvision, "
            "see data_scripts/README.md)"
        ) from None
    except (OSError, ConnectionError) as exc:
        raise DataScriptError(f"cannot load {repo}:{entry} through torch.hub: {exc}") from None
    return model.eval().to(device)


def _hub_describe(model, paths, method, size, batch_size, device, progress):
    import torch

    chunks = []
    starts = range(0, len(paths), batch_size)
    if progress:
        from tqdm.auto import tqdm

        starts = tqdm(starts, desc="batches", file=sys.stderr, leave=False)
    with torch.inference_mode():
        for s in starts:
            x = torch.from_numpy(
                _load_batch(
                    paths[s : s + batch_size],
                    size,
                    method["multiple"],
                    method["mean"],
                    method["std"],
                )
            )
            y = model(x.to(device))
            if isinstance(y, (tuple, list)):
                y = y[0]
            chunks.append(y.reshape(y.shape[0], -1).float().cpu().numpy())
    return np.concatenate(chunks, axis=0).astype(np.float32, copy=False)


def _bundled_describe(dataset_dir: Path, condition: str, paths, extractor="default"):
    """``hopslite.data.features.describe`` on the condition's images (as the loader decodes them)."""
    from hopslite.data.features import describe

    try:
        from hopslite.data.datasets import load_dataset
    except ImportError:
        load_dataset = None
    if load_dataset is not None:
        images = load_dataset(str(dataset_dir)).images(condition)
    else:
        from PIL import Image

        images = []
        for p in paths:
            with Image.open(p) as im:
                images.append(np.asarray(im.convert("RGB")))
    return np.asarray(describe(images, extractor=extractor), dtype=np.float32)


# --------------------------------------------------------------------- driver


def extract(
    dataset: str,
    method: str,
    root: str | os.PathLike | None = None,
    *,
    device: str = "cpu",
    batch_size: int = 16,
    image_size: tuple[int, int] | None = None,
    hub_source: str = "github",
    hub_repo: str | None = None,
    hub_entry: str | None = None,
    hub_kwargs: dict | None = None,
    conditions: list[str] | None = None,
    force: bool = False,
    progress: bool = True,
) -> Path:
    """Extract descriptors of every condition of ``dataset`` with ``method``.

    Parameters
    ----------
    dataset : str
        Data set name (folder under ``root``) or a path to a data set folder.
    method : str
        A key of :data:`METHODS`; with ``hub_repo`` any name is accepted (a custom
        hub model).
    root : path-like, optional
        Data root (default: ``$HOPSLITE_DATA``'s first entry, else
        ``~/.local/share/hopslite``).
    device : {"cpu", "cuda"}
        Torch device for hub models.
    batch_size : int
        Images per forward pass.
    image_size : (H, W), optional
        Input size; default the method's (rounded to its size multiple).
    hub_source : {"github", "local"}
        ``torch.hub.load`` source; ``local`` takes ``hub_repo`` as a folder.
    hub_repo, hub_entry : str, optional
        Override the method's hub repository and entry point.
    hub_kwargs : dict, optional
        Extra keyword arguments for the entry point (override the method's).
    conditions : list of str, optional
        Only these conditions (default: all).
    force : bool
        Replace existing descriptors of this method.
    progress : bool
        Show progress bars.

    Returns
    -------
    Path of ``<dataset>/descriptors/<method>/``, holding one (N, D) float32 ``.npy``
    per condition and ``meta.json``.
    """
    from hopslite.data.cache import atomic_path, save_npy_atomic

    dl.plain_name(method, "--method")  # it names a folder under descriptors/: nothing outside it
    if method not in METHODS and not hub_repo:
        raise ArgumentError(
            f"unknown method {method!r}; choose one of {sorted(METHODS)} or pass --hub-repo"
        )
    spec = dict(
        METHODS.get(
            method,
            {
                "kind": "hub",
                "dim": None,
                "mean": IMAGENET_MEAN,
                "std": IMAGENET_STD,
                "multiple": 1,
                "image_size": (224, 224),
                "kwargs": {},
                "entry": None,
                "confirmed": "custom",
            },
        )
    )
    spec["name"] = method
    if isinstance(batch_size, bool) or not isinstance(batch_size, int) or batch_size < 1:
        raise ArgumentError(f"--batch-size must be a positive integer; got {batch_size!r}")
    if image_size is not None and (
        len(image_size) != 2
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 1 for v in image_size)
    ):
        raise ArgumentError(f"--image-size must be two positive integers H W; got {image_size!r}")
    if device not in ("cpu", "cuda") and not str(device).startswith("cuda:"):
        raise ArgumentError(f"--device must be cpu or cuda; got {device!r}")
    if str(device).startswith("cuda"):
        import torch

        if not torch.cuda.is_available():
            raise DataScriptError("--device cuda was asked for, but torch sees no CUDA GPU here")
    if hub_repo and spec["kind"] == "bundled":
        spec["kind"] = "hub"

    path = Path(dataset).expanduser()
    dataset_dir = path if (path / "dataset.json").is_file() else dl.data_root(root) / dataset
    images = list_images(dataset_dir)
    if conditions:
        missing = [c for c in conditions if c not in images]
        if missing:
            raise ArgumentError(
                f"{dataset_dir.name} has no condition(s) {missing}; it has {list(images)}"
            )
        images = {c: images[c] for c in conditions}

    out_dir = dataset_dir / "descriptors" / method
    if out_dir.exists() and not force:
        raise DataScriptError(f"{out_dir} exists; pass --force to extract again")

    size = tuple(image_size or spec.get("image_size") or (224, 224))
    args: dict = {"batch_size": batch_size, "device": device}
    if spec["kind"] == "bundled":
        args["extractor"] = "default"
        model = None
    else:
        entry = hub_entry or spec.get("entry")
        if not entry:
            raise DataScriptError("--hub-entry is needed for a custom hub model")
        kwargs = {**spec.get("kwargs", {}), **(hub_kwargs or {})}
        args.update(
            {
                "hub_source": hub_source,
                "hub_repo": str(hub_repo or spec.get("hub_repo")),
                "hub_entry": entry,
                "hub_kwargs": kwargs,
                "image_size": list(size),
                "size_multiple": spec["multiple"],
                "mean": list(spec["mean"]),
                "std": list(spec["std"]),
            }
        )
        model = _load_hub_model(spec, hub_source, hub_repo, entry, kwargs, device)

    shapes: dict[str, list[int]] = {}
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=out_dir.parent, prefix=f".{method}."))
    try:
        for condition, paths in images.items():
            if progress:
                print(
                    f"{dataset_dir.name}/{condition}: {len(paths)} images with {method}",
                    file=sys.stderr,
                )
            if model is None:
                desc = _bundled_describe(dataset_dir, condition, paths)
            else:
                desc = _hub_describe(model, paths, spec, size, batch_size, device, progress)
            if desc.ndim != 2 or desc.shape[0] != len(paths):
                raise DataScriptError(
                    f"{method} returned shape {desc.shape} for {len(paths)} images of {condition}"
                )
            if not np.isfinite(desc).all():
                raise DataScriptError(f"{method} returned non-finite values for {condition}")
            save_npy_atomic(staging / f"{condition}.npy", desc)
            shapes[condition] = list(desc.shape)
        dims = {s[1] for s in shapes.values()}
        if len(dims) != 1:
            raise DataScriptError(f"{method} gave different dimensions per condition: {shapes}")
        meta = {
            "method": method,
            "dataset": dataset_dir.name,
            "args": args,
            "dim": int(dims.pop()),
            "paper_dim": spec.get("dim"),
            "shapes": shapes,
            "dtype": "float32",
            "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
            "source": spec.get("confirmed") or spec.get("notes", ""),
        }
        with atomic_path(staging / "meta.json") as tmp:
            tmp.write_text(json.dumps(meta, indent=2) + "\n")
        # Swap the finished folder into place; an older one is removed only afterwards.
        old = None
        if out_dir.exists():
            old = out_dir.with_name(f".{method}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(out_dir, old)
        os.replace(staging, out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    if progress:
        print(
            f"{method}: {meta['dim']}-D descriptors for {list(shapes)} written to {out_dir}",
            file=sys.stderr,
        )
    return out_dir


def _parser() -> argparse.ArgumentParser:
    p = dl.ArgumentParser(
        prog="python -m data_scripts.extract_descriptors",
        description="Extract global descriptors of a prepared data set into <root>/<dataset>/descriptors/<method>/.",
    )
    p.add_argument("dataset", nargs="?", help="data set name under the root, or a data set folder")
    p.add_argument("--method", help=f"one of: {', '.join(METHODS)}")
    p.add_argument(
        "--root",
        help="data root (default: $HOPSLITE_DATA's first entry, else ~/.local/share/hopslite)",
    )
    p.add_argument("--device", default="cpu", help="cpu or cuda (default cpu)")
    p.add_argument("--batch-size", type=int, default=16)
    p.add_argument(
        "--image-size",
        type=int,
        nargs=2,
        metavar=("H", "W"),
        help="input size (default: the method's)",
    )
    p.add_argument("--hub-source", choices=["github", "local"], default="github")
    p.add_argument(
        "--hub-repo",
        help="torch.hub repository (owner/name) or, with --hub-source local, a folder",
    )
    p.add_argument("--hub-entry", help="entry point in hubconf.py (default: the method's)")
    p.add_argument(
        "--hub-kwargs",
        default="{}",
        help='JSON keyword arguments for the entry point, e.g. \'{"domain": "indoor"}\'',
    )
    p.add_argument("--conditions", nargs="+", help="only these conditions")
    p.add_argument("--force", action="store_true", help="replace existing descriptors")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--list", action="store_true", help="list the methods and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.list or not args.dataset or not args.method:
        for name, m in METHODS.items():
            repo = m.get("hub_repo") or (
                "bundled" if m["kind"] == "bundled" else "(no hub entry: --hub-repo)"
            )
            print(f"{name:12s} dim={str(m['dim']):6s} {repo}:{m.get('entry') or ''}")
        return 0 if args.list else 2
    try:
        hub_kwargs = json.loads(args.hub_kwargs)
    except ValueError as exc:
        raise ArgumentError(f"--hub-kwargs is not valid JSON: {exc}") from None
    if not isinstance(hub_kwargs, dict):
        raise ArgumentError(f"--hub-kwargs must be a JSON object; got {args.hub_kwargs!r}")
    extract(
        args.dataset,
        args.method,
        args.root,
        device=args.device,
        batch_size=args.batch_size,
        image_size=tuple(args.image_size) if args.image_size else None,
        hub_source=args.hub_source,
        hub_repo=args.hub_repo,
        hub_entry=args.hub_entry,
        hub_kwargs=hub_kwargs,
        conditions=args.conditions,
        force=args.force,
        progress=not args.no_progress,
    )
    return 0


if __name__ == "__main__":
    sys.exit(dl.run_cli(main))
