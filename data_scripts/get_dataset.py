"""Download the paper's data sets and lay them out for ``hopslite.data.datasets``.

Usage::

    python -m data_scripts.get_dataset --list
    python -m data_scripts.get_dataset NAME [--root R] [--from PATH] [--force]

The result is ``<root>/<name>/dataset.json`` plus one folder per condition, see
``data_scripts/README.md``. Downloads are kept in ``<root>/.downloads/<name>/`` (resumed
when interrupted, verified by SHA-256) until the data set is prepared; pass
``--keep-downloads`` to keep them afterwards.

Every data set is described by one entry of :data:`DATASETS`: where it comes from
(with the source that confirmed the address), its conditions, tolerance and licence,
and the function that turns the extracted archive into the layout.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import sys
from pathlib import Path

import numpy as np

from data_scripts import _download as dl
from data_scripts._download import ArgumentError, DataScriptError

__all__ = [
    "DATASETS",
    "DOWNLOADED",
    "get",
    "prepare",
    "record_downloads",
    "write_sequence",
    "write_landmarks",
    "main",
]

IMAGE_EXTS = (".jpg", ".jpeg", ".png", ".ppm", ".bmp", ".tif", ".tiff")


# ----------------------------------------------------------------- small helpers


def _natural_key(path: Path):
    parts = re.split(r"([0-9]+)", str(path))  # ASCII digits only: int() of "²" fails
    return [int(p) if p.isascii() and p.isdigit() else p.lower() for p in parts]


def _images_in(folder: Path, recursive: bool = False) -> list[Path]:
    it = folder.rglob("*") if recursive else folder.iterdir()
    return sorted(
        (p for p in it if p.is_file() and p.suffix.lower() in IMAGE_EXTS), key=_natural_key
    )


def _find_dir(root: Path, name: str) -> Path:
    """The shallowest folder called ``name`` (case-insensitive) below ``root``."""
    if root.name.lower() == name.lower():
        return root
    hits = sorted(
        (p for p in root.rglob("*") if p.is_dir() and p.name.lower() == name.lower()),
        key=lambda p: (len(p.parts), str(p)),
    )
    if not hits:
        raise DataScriptError(f"no folder named {name!r} under {root}; is this the right archive?")
    return hits[0]


def _check_decodes(src: Path) -> None:
    """DataScriptError naming ``src`` unless the whole image decodes (a truncated or
    corrupt file anywhere in a data set is found before it is reported prepared)."""
    from PIL import Image

    try:
        with Image.open(src) as im:
            im.load()
    except (OSError, ValueError, SyntaxError, Image.DecompressionBombError) as exc:
        raise DataScriptError(
            f"{src}: cannot decode the image ({type(exc).__name__}: {exc})"
        ) from None


def _claim(written: dict[Path, str], dst: Path, source: str) -> None:
    """Record that ``source`` becomes ``dst``; DataScriptError naming both when another
    input already became it (names that collapse to the same safe name)."""
    if dst in written:
        raise DataScriptError(
            f"{written[dst]} and {source} would both be written to {dst.name}; rename one of them"
        )
    written[dst] = source


def _destination(src: Path, dst_stem: Path) -> Path:
    """Where :func:`_copy_image` writes ``src``: ``dst_stem`` plus .jpg (for .jpg and
    .jpeg) or .png (everything else, converted). The suffix is appended, so a stem
    with a dot in it ("img.v2") keeps it."""
    return dst_stem.with_name(
        dst_stem.name + (".jpg" if src.suffix.lower() in (".jpg", ".jpeg") else ".png")
    )


def _copy_image(src: Path, dst_stem: Path) -> Path:
    """Copy a .jpg/.png as is; convert anything else to .png. The image must decode."""
    _check_decodes(src)
    dst = _destination(src, dst_stem)
    if src.suffix.lower() in (".jpg", ".jpeg", ".png"):
        shutil.copyfile(src, dst)
    else:
        from PIL import Image

        with Image.open(src) as im:
            im.convert("RGB").save(dst, format="PNG")
    return dst


def _image_size(path: Path) -> list[int]:
    from PIL import Image

    with Image.open(path) as im:
        return [int(im.width), int(im.height)]


def write_sequence(out: Path, conditions: dict[str, list[Path]], meta: dict) -> dict:
    """Write a ``kind: "sequence"`` data set: ``out/<condition>/<index>.<ext>``.

    Parameters
    ----------
    out : Path
        The data set folder (usually a temporary one that is renamed afterwards).
    conditions : dict of str -> list of Path
        Source images per condition, in place order; all lists must be equally long
        (image i shows place i in every condition).
    meta : dict
        ``name``, ``tolerance``, ``source``, ``license`` and any extra fields for
        ``dataset.json``.

    Returns
    -------
    dict: the ``dataset.json`` written.
    """
    counts = {c: len(paths) for c, paths in conditions.items()}
    if not counts or min(counts.values()) == 0:
        raise DataScriptError(f"no images found for some conditions: {counts}")
    if len(set(counts.values())) != 1:
        raise DataScriptError(
            f"conditions must hold the same number of images (1:1 places); got {counts}"
        )
    n = next(iter(counts.values()))
    width = max(5, len(str(n - 1)))
    for condition, paths in conditions.items():
        folder = out / condition
        folder.mkdir(parents=True, exist_ok=True)
        for i, src in enumerate(paths):
            _copy_image(Path(src), folder / f"{i:0{width}d}")
    info = {
        "name": meta["name"],
        "kind": "sequence",
        "conditions": list(conditions),
        "tolerance": int(meta.get("tolerance", 0)),
        "image_size": _image_size(Path(next(iter(conditions.values()))[0])),
        "places": n,
        "source": meta.get("source", ""),
        "license": meta.get("license", ""),
    }
    return _write_dataset_json(out, info, meta)


def _write_dataset_json(out: Path, info: dict, meta: dict) -> dict:
    """Write ``out/dataset.json``: ``info`` plus the keys of ``meta`` it does not set."""
    info.update({k: v for k, v in meta.items() if k not in info})
    (out / "dataset.json").write_text(json.dumps(info, indent=2) + "\n")
    return info


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", str(text)).strip("._") or "x"


def write_landmarks(out: Path, conditions: dict[str, list[tuple[str, Path]]], meta: dict) -> dict:
    """Write a ``kind: "landmarks"`` data set: ``out/<condition>/<label>/<name>.<ext>``.

    Parameters
    ----------
    out : Path
        The data set folder.
    conditions : dict of str -> list of (label, Path)
        Images per condition (``references`` and ``queries``) with their landmark label.
    meta : dict
        ``name``, ``source``, ``license`` and extra fields for ``dataset.json``.

    Returns
    -------
    dict: the ``dataset.json`` written.
    """
    counts = {}
    first = None
    folders: dict[Path, str] = {}  # safe label folder -> the label written there
    written: dict[Path, str] = {}  # output file -> the source written there
    for condition, items in conditions.items():
        if not items:
            raise DataScriptError(f"no images found for condition {condition!r}")
        for label, src in items:
            folder = out / condition / _safe_name(label)
            if folders.setdefault(folder, str(label)) != str(label):
                raise DataScriptError(
                    f"the labels {folders[folder]!r} and {str(label)!r} would share the folder "
                    f"{condition}/{folder.name}; rename one of them"
                )
            folder.mkdir(parents=True, exist_ok=True)
            stem = folder / _safe_name(Path(src).stem)
            _claim(written, _destination(Path(src), stem), str(src))
            dst = _copy_image(Path(src), stem)
            first = first or dst
        counts[condition] = len(items)
    labels = {c: len({lab for lab, _ in items}) for c, items in conditions.items()}
    info = {
        "name": meta["name"],
        "kind": "landmarks",
        "conditions": list(conditions),
        "tolerance": 0,
        "image_size": _image_size(first),
        "places": labels.get("queries", max(labels.values())),
        "images": counts,
        "source": meta.get("source", ""),
        "license": meta.get("license", ""),
    }
    return _write_dataset_json(out, info, meta)


def _sequence_from_folders(
    src: Path, aliases: dict[str, tuple[str, ...]], recursive: bool = True
) -> dict[str, list[Path]]:
    """Map each condition to the images of the first folder matching one of its aliases."""
    folders = [p for p in [src, *src.rglob("*")] if p.is_dir()]
    out: dict[str, list[Path]] = {}
    for condition, names in aliases.items():
        lowered = {n.lower() for n in names}
        hits = sorted((p for p in folders if p.name.lower() in lowered), key=_natural_key)
        # keep the outermost matches; several (e.g. part-A/dusk, part-B/dusk) are concatenated
        hits = [h for h in hits if not any(o != h and o in h.parents for o in hits)]
        if not hits:
            raise DataScriptError(
                f"{src}: no folder for condition {condition!r} (looked for {sorted(lowered)})"
            )
        out[condition] = [img for h in hits for img in _images_in(h, recursive=recursive)]
    return out


# ------------------------------------------------------------------- preparers
# Each takes (source folder, output folder, options dict, registry entry) and writes
# the layout into the output folder.


def _prepare_gardens_point(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    conditions = {c: _images_in(_find_dir(src, c)) for c in entry["conditions"]}
    return write_sequence(out, conditions, _meta(entry))


def _prepare_st_lucia(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    ref_dir, qry_dir = (_find_dir(src, c) for c in ("100909_0845", "180809_1545"))
    refs, qrys = _images_in(ref_dir), _images_in(qry_dir)
    gt_files = sorted(src.rglob("GT.npz"))
    if not gt_files:
        raise DataScriptError(f"{src}: GT.npz (the ground-truth matrix) not found")
    gt = np.load(gt_files[0])["GThard"].astype(bool)
    if gt.shape == (len(qrys), len(refs)):
        gt = gt.T
    if gt.shape != (len(refs), len(qrys)):
        raise DataScriptError(
            f"GT.npz GThard has shape {gt.shape}; expected ({len(refs)}, {len(qrys)})"
        )
    # 1:1 places: each reference with a ground-truth match is paired with the middle
    # one of its matching queries, keeping the pairs whose query index increases.
    pairs, last_q = [], -1
    for i in range(len(refs)):
        matches = np.flatnonzero(gt[i])
        if matches.size == 0:
            continue
        j = int(matches[len(matches) // 2])
        if j > last_q:
            pairs.append((i, j))
            last_q = j
    conditions = {
        entry["conditions"][0]: [refs[i] for i, _ in pairs],
        entry["conditions"][1]: [qrys[j] for _, j in pairs],
    }
    return write_sequence(
        out, conditions, _meta(entry, pairing="reference i paired with the median GThard query")
    )


def _prepare_nordland_partitioned(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    split = opts.get("split") or "all"
    places = opts.get("places")
    places = entry.get("places", 3975) if places is None else places
    if isinstance(places, bool) or not isinstance(places, int) or places < 1:
        raise ArgumentError(f"--places must be a positive integer; got {places!r}")
    splits = ["train", "test"] if split == "all" else [split]
    per_season: dict[str, list[Path]] = {}
    for season in entry["conditions"]:
        paths: list[Path] = []
        for part in splits:
            folder = _find_dir(src, f"{season}_images_{part}")
            paths.extend(_images_in(folder, recursive=True))
        per_season[season] = paths
    counts = {s: len(p) for s, p in per_season.items()}
    if len(set(counts.values())) != 1:
        raise DataScriptError(f"the seasons hold different numbers of images: {counts}")
    n = next(iter(counts.values()))
    keep = np.unique(np.linspace(0, n - 1, num=min(places, n)).round().astype(int))
    conditions = {s: [p[k] for k in keep] for s, p in per_season.items()}
    info = write_sequence(out, conditions, _meta(entry, split=split, subsampled_from=n))
    first = per_season[entry["conditions"][0]]
    lines = ["index,source_frame"] + [
        f"{i},{first[k].relative_to(src).as_posix()}" for i, k in enumerate(keep)
    ]
    (out / "frames.csv").write_text("\n".join(lines) + "\n")
    return info


def _prepare_nordland_summer_winter(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    names_file = sorted(src.rglob("cleanImageNames.txt"))
    if not names_file:
        raise DataScriptError(f"{src}: cleanImageNames.txt not found")
    keep = {line.strip() for line in names_file[0].read_text().splitlines() if line.strip()}
    conditions = {}
    for season in entry["conditions"]:
        images = _images_in(_find_dir(src, season), recursive=True)
        conditions[season] = [p for p in images if p.name in keep]
    return write_sequence(out, conditions, _meta(entry))


SFU_ALIASES = {
    "dry": ("dry",),
    "dusk": ("dusk",),
    "january": ("january", "jan"),
    "night": ("night",),
    "november": ("november", "nov"),
    "september": ("september", "sept", "sep"),
    "wet": ("wet",),
}


def _prepare_sfu(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    # Part-A and Part-B sub-folders (if any) are concatenated in natural order (A then B).
    conditions = _sequence_from_folders(src, SFU_ALIASES, recursive=True)
    return write_sequence(out, conditions, _meta(entry))


def _prepare_folders(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    """Any folder of condition sub-folders, each with equally many images in order."""
    subdirs = sorted(p for p in src.iterdir() if p.is_dir() and _images_in(p, recursive=True))
    if len(subdirs) < 2:
        raise DataScriptError(
            f"{src}: expected one sub-folder of images per traverse; found {len(subdirs)}"
        )
    conditions: dict[str, list[Path]] = {}
    folder_of: dict[str, Path] = {}
    for p in subdirs:
        name = _safe_name(p.name)
        if name in folder_of:
            raise DataScriptError(
                f"the condition folders {folder_of[name]} and {p} would both become {name!r}; rename one of them"
            )
        folder_of[name] = p
        conditions[name] = _images_in(p, recursive=True)
    counts = {c: len(v) for c, v in conditions.items()}
    if len(set(counts.values())) != 1:
        raise DataScriptError(
            f"{src}: the traverses must be aligned 1:1 (same number of images, image i = place i); got {counts}"
        )
    meta = _meta(entry)
    return write_sequence(out, conditions, meta)


_QUERY_WORDS = ("query", "queries", "val", "valid", "validation", "test")
_REF_WORDS = ("train", "index", "reference", "references", "db", "database", "gallery")


def _split_of(name: str) -> str | None:
    low = name.lower()
    if any(w in low for w in _QUERY_WORDS):
        return "queries"
    if any(w in low for w in _REF_WORDS):
        return "references"
    return None


def _prepare_landmarks(src: Path, out: Path, opts: dict, entry: dict) -> dict:
    """Google Landmarks v2 micro (layout not verified offline; two layouts accepted).

    1. CSV files named like train/index (references) and val/test (queries) with an
       image column (``id``, ``filename``, ``image``, ``path``) and a ``landmark_id``
       column; images are found anywhere below ``src`` by file name or stem.
    2. Folders named like train/index and val/test holding ``<label>/<image>`` files.
    """
    import csv

    images = {}
    for p in src.rglob("*"):
        if p.is_file() and p.suffix.lower() in IMAGE_EXTS:
            images.setdefault(p.name, p)
            images.setdefault(p.stem, p)
    conditions: dict[str, list[tuple[str, Path]]] = {"references": [], "queries": []}
    for table in sorted(src.rglob("*.csv")):
        split = _split_of(table.stem)
        if split is None:
            continue
        with open(table, newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows:
            continue
        cols = {c.lower().strip(): c for c in rows[0]}
        label_col = next(
            (cols[c] for c in ("landmark_id", "landmark", "label", "class") if c in cols), None
        )
        image_col = next(
            (
                cols[c]
                for c in ("filename", "file", "image", "path", "id", "image_id")
                if c in cols
            ),
            None,
        )
        if label_col is None or image_col is None:
            continue
        for row in rows:
            key = str(row[image_col]).strip()
            path = images.get(Path(key).name) or images.get(Path(key).stem)
            if path is not None:
                conditions[split].append((str(row[label_col]).strip(), path))
    if not (conditions["references"] and conditions["queries"]):
        conditions = {"references": [], "queries": []}
        for folder in sorted(p for p in src.rglob("*") if p.is_dir()):
            split = _split_of(folder.name)
            if split is None:
                continue
            for label_dir in sorted(p for p in folder.iterdir() if p.is_dir()):
                conditions[split].extend(
                    (label_dir.name, p) for p in _images_in(label_dir, recursive=True)
                )
    if not (conditions["references"] and conditions["queries"]):
        raise DataScriptError(
            f"{src}: could not tell reference from query images (expected train/val CSVs with a "
            "landmark_id column, or train/ and val/ folders of <label>/<image>); please report the layout"
        )
    for split in conditions:
        conditions[split].sort(key=lambda item: (item[0], item[1].name))
    return write_landmarks(out, conditions, _meta(entry))


def _meta(entry: dict, **extra) -> dict:
    meta = {
        "name": entry["name"],
        "tolerance": entry.get("tolerance", 0),
        "source": entry["source"],
        "license": entry["license"],
        "prepared_by": "data_scripts.get_dataset",
    }
    meta.update({k: v for k, v in extra.items() if v is not None})
    return meta


# -------------------------------------------------------------------- registry
# "files": what to download. "sha256": None where no checksum is published: the first
# download's digest is recorded in a .sha256 sidecar and checked on every later use.
# "confirmed": where the address was found (the search that confirmed it).

DATASETS: dict[str, dict] = {
    "gardens-point": {
        "title": "Gardens Point Walking (QUT campus, day left/right, night right)",
        "access": "download",
        "files": [
            {
                "url": "https://www.tu-chemnitz.de/etit/proaut/datasets/GardensPoint_Walking.zip",
                "filename": "GardensPoint_Walking.zip",
                "sha256": None,
                "size": None,
            }
        ],
        "confirmed": "stschubert/VPR_Tutorial datasets/load_dataset.py (GardensPointDataset.download)",
        "page": "https://doi.org/10.5281/zenodo.4590133",
        "conditions": ["day_left", "day_right", "night_right"],
        "tolerance": 2,
        "prepare": _prepare_gardens_point,
        "source": "Gardens Point Walking (Glover et al.; Suenderhauf et al. 2015), 200 places x 3 "
        "traverses, as packaged by the VPR tutorial (Schubert et al. 2023, TU Chemnitz mirror). "
        "Tolerance 2 frames is this project's choice (the tutorial's hard ground truth is the same index)",
        "license": "See the dataset's Zenodo record (doi 10.5281/zenodo.4590133); cite Glover/Suenderhauf.",
    },
    "st-lucia": {
        "title": "St Lucia (small version: two drives, 100909_0845 and 180809_1545)",
        "access": "download",
        "files": [
            {
                "url": "https://www.tu-chemnitz.de/etit/proaut/datasets/StLucia_small.zip",
                "filename": "StLucia_small.zip",
                "sha256": None,
                "size": None,
            }
        ],
        "confirmed": "stschubert/VPR_Tutorial datasets/load_dataset.py (StLuciaDataset.download)",
        "page": "https://github.com/arrenglover/openfabmap/wiki/Datasets",
        "conditions": ["morning", "afternoon"],
        "tolerance": 1,
        "prepare": _prepare_st_lucia,
        "source": "St Lucia multiple times of day (Glover et al. 2010), small version from the VPR "
        "tutorial (Schubert et al. 2023): drive 100909_0845 renamed 'morning', 180809_1545 "
        "renamed 'afternoon'; aligned 1:1 by pairing each reference with the median query of its "
        "GThard row (monotonic pairs only)",
        "license": "St Lucia dataset (Glover et al., ICRA 2010): research use; cite the original paper.",
    },
    "nordland": {
        "title": "Nordland, four seasons (partitioned Nordland of Olid et al. 2018), ~3975 places",
        "access": "manual",
        "files": [],
        "confirmed": "page cited by QVPR/VPRTempo README and the partitioned-nordland-filelist-generator "
        "README (layout Dataset_images/<train|test>/<season>_images_<split>/section*/N.png)",
        "page": "https://webdiis.unizar.es/~jmfacil/pr-nordland/#download-dataset",
        "instructions": [
            "Open https://webdiis.unizar.es/~jmfacil/pr-nordland/#download-dataset",
            "Download the partitioned data set (full or low-resolution images; the page links a Google Drive folder)",
            "Unpack it anywhere, e.g. ~/Downloads/Partitioned_Nordland_Dataset",
            "Run: python -m data_scripts.get_dataset nordland --from ~/Downloads/Partitioned_Nordland_Dataset "
            "[--split all|train|test] [--places 3975]",
        ],
        "conditions": ["spring", "summer", "fall", "winter"],
        "tolerance": 0,
        "places": 3975,
        "prepare": _prepare_nordland_partitioned,
        "source": "Nordland railway (NRK), partitioned by Olid et al. 2018 (1 frame per second; tunnels "
        "and stationary periods already removed by them). This project's recipe for the paper's "
        "'~3975 images per season': concatenate the train and test partitions of each season "
        "(same order in every season) and keep 3975 evenly spaced frames",
        "license": "Nordland footage: NRK, Creative Commons (CC BY); cite Olid et al. 2018 for the partition.",
    },
    "nordland-summer-winter": {
        "title": "Nordland summer and winter, Patch-NetVLAD test split (nordland-clean)",
        "access": "download",
        "files": [
            {
                "url": "https://adelaideuniversity.app.box.com/index.php?rm=box_download_shared_file&shared_name=zkfk1akpbo5318fzqmtvlpp7030ex4up&file_id=f_1424421870101",
                "filename": "summer.tar.gz",
                "sha256": None,
                "size": None,
            },
            {
                "url": "https://adelaideuniversity.app.box.com/index.php?rm=box_download_shared_file&shared_name=zkfk1akpbo5318fzqmtvlpp7030ex4up&file_id=f_1521702837314",
                "filename": "winter.tar.gz",
                "sha256": None,
                "size": None,
                "extract_to": "winter",
            },
            {
                "url": "https://adelaideuniversity.app.box.com/index.php?rm=box_download_shared_file&shared_name=zkfk1akpbo5318fzqmtvlpp7030ex4up&file_id=f_1424408901067",
                "filename": "cleanImageNames.txt",
                "sha256": None,
                "size": None,
            },
        ],
        "confirmed": "gmberton/VPR-datasets-downloader download_nordland.py",
        "page": "https://universityofadelaide.box.com/s/zkfk1akpbo5318fzqmtvlpp7030ex4up",
        "conditions": ["summer", "winter"],
        "tolerance": 0,
        "prepare": _prepare_nordland_summer_winter,
        "source": "Nordland (NRK) summer and winter, the Patch-NetVLAD test split (Hausler et al. 2021): "
        "frames listed in cleanImageNames.txt (tunnels and stops removed)",
        "license": "Nordland footage: NRK, Creative Commons (CC BY).",
    },
    "sfu-mountain": {
        "title": "SFU Mountain (Bruce et al. 2015): dry, dusk, january, night, november, september, wet",
        "access": "manual",
        "files": [],
        "confirmed": "not confirmed offline: no public direct link was found by the search tool",
        "page": "the 'SFU Mountain Dataset' page of the SFU Autonomy Lab (Bruce, Wawerla, Vaughan, ICRA 2015 workshop)",
        "instructions": [
            "Find the 'SFU Mountain Dataset' page (Autonomy Lab, Simon Fraser University) and download the "
            "place-recognition image sets dry, dusk, jan, night, nov, sept and wet (Part-A and Part-B)",
            "Unpack them into one folder with one sub-folder per condition (Part-A and Part-B inside each "
            "are concatenated A then B, giving 385 images per condition in the paper)",
            "Run: python -m data_scripts.get_dataset sfu-mountain --from DIR",
        ],
        "conditions": list(SFU_ALIASES),
        "tolerance": 1,
        "prepare": _prepare_sfu,
        "source": "SFU Mountain (Bruce, Wawerla and Vaughan 2015), Part-A and Part-B concatenated per condition",
        "license": "SFU Mountain dataset: see its page; cite Bruce et al. 2015.",
    },
    "robotcar": {
        "title": "Oxford RobotCar, six traverses (sunny, dusk, night, rainy, two overcast), ~3876 places",
        "access": "registration",
        "files": [],
        "confirmed": "registration required; https://robotcar-dataset.robots.ox.ac.uk/ (cited in VPR repositories)",
        "page": "https://robotcar-dataset.robots.ox.ac.uk/",
        "instructions": [
            "Register at https://robotcar-dataset.robots.ox.ac.uk/ (free for non-commercial research) and log in",
            "Download the front stereo (centre/left) images of the six traverses used by the paper: sunny, dusk, "
            "night, rainy and two overcast runs (the same runs as Molloy et al. 2020 / Hussaini et al. 2022); "
            "the RobotCarDataset-Scraper tool can automate this with your account",
            "Demosaic/undistort with the dataset's SDK and sample every traverse at ~1 m using its GPS/INS so "
            "that image i shows the same place in every traverse (3876 images each in the paper)",
            "Put the aligned traverses into one folder, one sub-folder per condition (e.g. sunny/, dusk/, night/, "
            "rainy/, overcast-1/, overcast-2/), images named so that they sort in place order",
            "Run: python -m data_scripts.get_dataset robotcar --from DIR",
        ],
        "conditions": None,  # taken from the sub-folders of --from
        "tolerance": 2,
        "prepare": _prepare_folders,
        "source": "Oxford RobotCar (Maddern et al. 2017), traverses aligned at ~1 m by the user",
        "license": "Oxford RobotCar: CC BY-NC-SA 4.0 (non-commercial); registration required.",
    },
    "gldv2-micro": {
        "title": "Google Landmarks v2 micro (Kaggle confirm/google-landmark-dataset-v2-micro)",
        "access": "kaggle",
        "files": [
            {
                "url": "https://www.kaggle.com/api/v1/datasets/download/confirm/google-landmark-dataset-v2-micro",
                "filename": "google-landmark-dataset-v2-micro.zip",
                "sha256": None,
                "size": None,
            }
        ],
        "confirmed": "the paper's own link (kaggle.com/datasets/confirm/google-landmark-dataset-v2-micro); "
        "the download address is the Kaggle public API's datasets/download endpoint",
        "page": "https://www.kaggle.com/datasets/confirm/google-landmark-dataset-v2-micro",
        "conditions": ["references", "queries"],
        "tolerance": 0,
        "prepare": _prepare_landmarks,
        "source": "Google Landmarks v2 (Weyand et al. 2020), 'micro' subset on Kaggle (user confirm); the paper "
        "reports 23,294 reference and 3,103 query images",
        "license": "GLDv2 images carry their own licences (CC-BY / public domain, see the GLDv2 attribution files).",
    },
}
for _name, _entry in DATASETS.items():
    _entry["name"] = _name


# ----------------------------------------------------------------------- driver


#: Where :func:`get` records the size and SHA-256 of each file it downloaded without a
#: pin: ``<root>/<name>/downloaded.json``, beside the prepared layout.
DOWNLOADED = "downloaded.json"


def _download_all(entry: dict, work: Path, progress: bool) -> list[dict]:
    """Download every file of ``entry``; return what was fetched without a pin.

    Each such file is described by its url, filename, size (bytes) and SHA-256, the
    values to copy into the entry's ``"size"`` and ``"sha256"`` fields.
    """
    headers = {}
    if entry["access"] == "kaggle":
        headers = dl.basic_auth_header(*dl.kaggle_credentials())
    unpinned = []
    for spec in entry["files"]:
        path = dl.download(
            spec["url"],
            work / spec["filename"],
            sha256=spec.get("sha256"),
            size=spec.get("size"),
            headers=headers,
            progress=progress,
        )
        if spec.get("sha256") is None or spec.get("size") is None:
            unpinned.append(
                {
                    "url": spec["url"],
                    "filename": spec["filename"],
                    "size": Path(path).stat().st_size,
                    "sha256": dl.sha256_file(path),
                }
            )
    return unpinned


def record_downloads(name: str, target: Path, unpinned: list[dict], file=None) -> None:
    """Print the size and SHA-256 of each unpinned download and write them beside the data.

    The line on stderr says what to pin in :data:`DATASETS` (``"size"``, ``"sha256"``);
    ``<target>/downloaded.json`` keeps the same values for a later look.
    """
    if not unpinned:
        return
    file = file or sys.stderr
    for item in unpinned:
        print(
            f"{name}: downloaded {item['filename']} without a pin: size {item['size']} bytes, "
            f'sha256 {item["sha256"]} (pin them as "size" and "sha256" of DATASETS[{name!r}])',
            file=file,
        )
    (Path(target) / DOWNLOADED).write_text(json.dumps(unpinned, indent=2) + "\n", encoding="utf-8")


def _unpack(entry: dict, work: Path, source: Path | None) -> Path:
    """Return a folder holding everything the preparer needs, extracting archives."""
    if source is not None:
        source = Path(source).expanduser()
        if source.is_dir():
            return source
        if not source.is_file():
            raise ArgumentError(f"--from {source}: no such file or folder")
        return dl.extract(source, work / "extracted" / _safe_name(source.name))
    extracted = work / "extracted"
    extracted.mkdir(parents=True, exist_ok=True)
    for spec in entry["files"]:
        path = work / spec["filename"]
        try:
            kind = dl._archive_kind(path)
        except DataScriptError:
            kind = None
        if kind is None:  # a plain file (e.g. a file list): copy it beside the archives
            shutil.copyfile(path, extracted / spec["filename"])
        else:
            dl.extract(
                path,
                extracted
                / spec.get("extract_to", _safe_name(Path(spec["filename"]).name.split(".")[0])),
            )
    return extracted


def print_instructions(entry: dict, file=None) -> None:
    """Print how to get a data set that cannot be downloaded automatically (to stderr)."""
    file = file or sys.stderr
    print(f"{entry['name']}: {entry['title']}", file=file)
    print(
        f"This data set cannot be downloaded automatically ({entry['access']}). Steps:", file=file
    )
    for i, step in enumerate(entry.get("instructions", []), 1):
        print(f"  {i}. {step}", file=file)


def get(
    name: str,
    root: str | os.PathLike | None = None,
    *,
    source: str | os.PathLike | None = None,
    force: bool = False,
    progress: bool = True,
    keep_downloads: bool = False,
    options: dict | None = None,
) -> Path:
    """Download (or take from ``source``) and prepare data set ``name`` under ``root``.

    Parameters
    ----------
    name : str
        A key of :data:`DATASETS`.
    root : path-like, optional
        Data root (default: :func:`data_scripts._download.data_root`).
    source : path-like, optional
        A local copy: an archive or an unpacked folder (required for data sets that
        need registration or a manual download).
    force : bool
        Prepare again even when ``<root>/<name>/dataset.json`` exists.
    progress : bool
        Show download progress bars.
    keep_downloads : bool
        Keep ``<root>/.downloads/<name>/`` after a successful preparation.
    options : dict, optional
        Preparer options (``split`` and ``places`` for Nordland).

    Returns
    -------
    Path of the prepared data set folder.
    """
    if name not in DATASETS:
        raise ArgumentError(f"unknown data set {name!r}; choose one of {sorted(DATASETS)}")
    entry = DATASETS[name]
    root = dl.writable_folder(dl.data_root(root), "--root" if root else "the data root")
    target = root / name
    if (target / "dataset.json").is_file() and not force:
        print(
            f"{name} is already prepared in {target} (use --force to prepare it again)",
            file=sys.stderr,
        )
        return target
    if source is None and entry["access"] in ("manual", "registration"):
        print_instructions(entry)
        raise DataScriptError(
            f"{name} needs a local copy: pass it with --from DIR (see the steps above)"
        )
    work = root / ".downloads" / name
    work.mkdir(parents=True, exist_ok=True)
    unpinned = _download_all(entry, work, progress) if source is None else []
    src = _unpack(entry, work, source)
    prepared = prepare(
        name,
        src,
        target,
        options=options,
        force=force,
        _cleanup=None if keep_downloads or source is not None else work,
    )
    record_downloads(name, prepared, unpinned)
    return prepared


def prepare(
    name: str,
    src: str | os.PathLike,
    target: str | os.PathLike,
    *,
    options: dict | None = None,
    force: bool = False,
    _cleanup: Path | None = None,
) -> Path:
    """Turn an extracted data set folder ``src`` into the layout at ``target``, atomically.

    The layout is written into a temporary folder beside ``target`` and renamed into
    place at the end, so a failed preparation leaves no half-written data set.

    Parameters
    ----------
    name : str
        A key of :data:`DATASETS` (selects the preparer and the metadata).
    src : path-like
        Folder holding the extracted download or the user's local copy.
    target : path-like
        The data set folder to create (``<root>/<name>``).
    options : dict, optional
        Preparer options.
    force : bool
        Replace an existing ``target``.

    Returns
    -------
    Path to ``target``.
    """
    from hopslite.data.cache import atomic_dir

    entry = DATASETS[name]
    src, target = Path(src), Path(target)
    old = None
    if target.exists():
        if not force and (target / "dataset.json").is_file():
            return target
        old = target.with_name(f".{target.name}.old")
        if old.exists():
            shutil.rmtree(old)
        os.replace(target, old)
    try:
        with atomic_dir(target) as tmp:
            info = entry["prepare"](src, tmp, dict(options or {}), entry)
    except BaseException:
        if old is not None and not target.exists():
            os.replace(old, target)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    if _cleanup is not None:
        shutil.rmtree(_cleanup, ignore_errors=True)
    print(
        f"{name}: {info['places']} places x {len(info['conditions'])} conditions "
        f"({', '.join(info['conditions'])}) written to {target}",
        file=sys.stderr,
    )
    return target


def _positive_int(text: str) -> int:
    if not (text.isascii() and text.strip().isdigit()) or int(text) < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer; got {text!r}")
    return int(text)


def _parser() -> argparse.ArgumentParser:
    p = dl.ArgumentParser(
        prog="python -m data_scripts.get_dataset",
        description="Download and prepare a data set of the HOPS paper into the hopslite layout.",
    )
    p.add_argument("name", nargs="?", help=f"one of: {', '.join(DATASETS)}")
    p.add_argument(
        "--root",
        help="data root (default: $HOPSLITE_DATA's first entry, else ~/.local/share/hopslite)",
    )
    p.add_argument(
        "--from",
        dest="source",
        metavar="PATH",
        help="a local copy (archive or folder) instead of downloading",
    )
    p.add_argument(
        "--force", action="store_true", help="prepare again even if the data set exists"
    )
    p.add_argument(
        "--keep-downloads", action="store_true", help="keep the downloaded archives afterwards"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument(
        "--split",
        choices=["all", "train", "test"],
        help="Nordland partition(s) to use (default all)",
    )
    p.add_argument(
        "--places",
        type=_positive_int,
        help="Nordland: number of evenly spaced places to keep (default 3975)",
    )
    p.add_argument("--list", action="store_true", help="list the data sets and exit")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit code."""
    args = _parser().parse_args(argv)
    if args.list or not args.name:
        for name, entry in DATASETS.items():
            print(f"{name:24s} {entry['access']:12s} {entry['title']}")
        return 0 if args.list else 2
    options = {k: v for k, v in (("split", args.split), ("places", args.places)) if v is not None}
    get(
        args.name,
        args.root,
        source=args.source,
        force=args.force,
        progress=not args.no_progress,
        keep_downloads=args.keep_downloads,
        options=options,
    )
    return 0


if __name__ == "__main__":
    sys.exit(dl.run_cli(main))
