"""Recall@1 of descriptor configurations on nordland-mini (and corridor): the sweep
that chose ``hopslite.data.features.DEFAULT_CONFIG``.

Usage (from the repository root)::

    .venv/bin/python benchmarks/extractor_recall.py            # the full sweep
    .venv/bin/python benchmarks/extractor_recall.py --quick    # default + reference only

Data: ``$HOPSLITE_DATA`` or ``../shared/data`` relative to the repository root, in the
project's dataset layout (``<root>/<dataset>/<condition>/<index>.png``, place i = file
i in every condition). Descriptors go through the hopslite descriptor cache, so a
second run only re-ranks.

Protocol: every image of one condition is a reference, every image of the other a
query; Recall@1 is the fraction of queries whose most cosine-similar reference is the
same place (within the dataset's tolerance: 0 for nordland-mini, 2 for corridor). Both
directions are printed. Descriptors are per image; the "+set-centred" rows additionally
subtract each set's own mean descriptor (references and queries separately) before
ranking, as the data README's reference figure did: it uses the unlabelled statistics
of the whole query set, so it is reported for comparison but not used by the library.

Selection rule for the default: the highest mean of the two nordland-mini directions
among per-image configurations of at most 4096 dimensions, with corridor as a held-out
sanity check (it must not fall below the reference recipe there).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hopslite.data.features import (  # noqa: E402
    DEFAULT_CONFIG,
    EfficientNetLite0Extractor,
    PatchNormExtractor,
    describe,
)

try:  # the library's ranking and metric, when present
    from hopslite.metrics import recall_at_n
    from hopslite.similarity import top_k
except ImportError:  # pragma: no cover
    top_k = recall_at_n = None


def data_root() -> Path:
    return Path(os.environ.get("HOPSLITE_DATA") or REPO.parent / "shared" / "data")


def load_condition(folder: Path) -> np.ndarray:
    import cv2

    files = sorted(folder.glob("*.png")) + sorted(folder.glob("*.jpg"))
    files.sort(key=lambda p: int(p.stem))
    ims = [cv2.cvtColor(cv2.imread(str(f), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB) for f in files]
    return np.stack(ims)


def recall1(references: np.ndarray, queries: np.ndarray, tolerance: int) -> float:
    true = np.arange(len(queries))
    if top_k is not None:
        idx, _ = top_k(queries, references, k=1)
        return 100.0 * recall_at_n(idx, true, n=(1,), tolerance=tolerance)[1]
    r = references / np.linalg.norm(references, axis=1, keepdims=True)
    q = queries / np.linalg.norm(queries, axis=1, keepdims=True)
    return 100.0 * float(np.mean(np.abs((q @ r.T).argmax(1) - true) <= tolerance))


def configurations(quick: bool):
    """(label, extractor) pairs of the sweep, in the order of the table."""
    ref = dict(block=10, pooling="grid", grid=(4, 8), input_size=(224, 112))
    small = dict(pooling="grid", grid=(4, 8), input_size=(128, 64))
    reference = [
        (
            "reference recipe, ImageNet input norm",
            EfficientNetLite0Extractor(**ref, normalization="imagenet", standardize=False),
        ),
        (
            "reference recipe, Lite input norm",
            EfficientNetLite0Extractor(**ref, standardize=False),
        ),
        ("reference recipe + per-image channel std.", EfficientNetLite0Extractor(**ref)),
    ]
    out = [("DEFAULT", EfficientNetLite0Extractor(**DEFAULT_CONFIG))]
    if quick:
        return out + reference[:1]
    out += [
        ("b4 128x64 4x8 std.", EfficientNetLite0Extractor(block=4, **small)),
        ("b5 128x64 4x8 std.", EfficientNetLite0Extractor(block=5, **small)),
        ("b6 128x64 4x8 std.", EfficientNetLite0Extractor(block=6, **small)),
        ("b7 128x64 4x8 std.", EfficientNetLite0Extractor(block=7, **small)),
        ("b8 128x64 4x8 std.", EfficientNetLite0Extractor(block=8, **small)),
        ("b10 128x64 4x8 std.", EfficientNetLite0Extractor(block=10, **small)),
        ("b6 128x64 4x8 no std.", EfficientNetLite0Extractor(block=6, **small, standardize=False)),
        (
            "b6 128x64 2x4 std.",
            EfficientNetLite0Extractor(block=6, pooling="grid", grid=(2, 4), input_size=(128, 64)),
        ),
        (
            "b12 128x64 2x4 std.",
            EfficientNetLite0Extractor(
                block=12, pooling="grid", grid=(2, 4), input_size=(128, 64)
            ),
        ),
        ("patchnorm 32x16 patch 8", PatchNormExtractor(size=(32, 16), patch=8)),
        ("patchnorm 64x32 patch 8", PatchNormExtractor(size=(64, 32), patch=8)),
    ]
    out += reference
    out += [
        (
            "b6 224x112 4x8 std.",
            EfficientNetLite0Extractor(
                block=6, pooling="grid", grid=(4, 8), input_size=(224, 112)
            ),
        ),
        (
            "head GeM 224x112",
            EfficientNetLite0Extractor(block="head", pooling="gem", input_size=(224, 112)),
        ),
    ]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only the reference and the default")
    parser.add_argument("--no-cache", action="store_true", help="recompute every descriptor")
    args = parser.parse_args(argv)

    root = data_root()
    sets = {}
    for name in ("nordland-mini", "corridor"):
        meta_path = root / name / "dataset.json"
        if not meta_path.is_file():
            print(f"skipping {name}: {meta_path} not found", file=sys.stderr)
            continue
        meta = json.loads(meta_path.read_text())
        a, b = meta["conditions"][:2]
        sets[name] = (
            a,
            b,
            load_condition(root / name / a),
            load_condition(root / name / b),
            meta["tolerance"],
        )
    if "nordland-mini" not in sets:
        print(f"nordland-mini not found under {root}; set HOPSLITE_DATA", file=sys.stderr)
        return 1

    cache = not args.no_cache
    header = (
        f"{'configuration':45s} {'D':>5s} {'img/s':>6s} "
        f"{'S->W':>6s} {'W->S':>6s} {'mean':>6s} {'+set-c.':>7s} {'corr.':>6s}"
    )
    print("nordland-mini: S->W = summer references, winter queries (Recall@1, %)")
    print(header)
    for label, ex in configurations(args.quick):
        a, b, ims_a, ims_b, tol = sets["nordland-mini"]
        t = time.perf_counter()
        da = describe(ims_a, ex, cache=cache, progress=False)
        db = describe(ims_b, ex, cache=cache, progress=False)
        rate = (len(da) + len(db)) / (time.perf_counter() - t)
        sw, ws = recall1(da, db, tol), recall1(db, da, tol)
        setc = recall1(da - da.mean(0), db - db.mean(0), tol)
        corr = ""
        if "corridor" in sets:
            _, _, ca, cb, ctol = sets["corridor"]
            corr = f"{recall1(describe(ca, ex, cache=cache), describe(cb, ex, cache=cache), ctol):6.1f}"
        rate_s = f"{rate:6.0f}" if rate < 5000 else "cached"
        print(
            f"{label:45s} {ex.dim:5d} {rate_s:>6s} {sw:6.1f} {ws:6.1f} {(sw + ws) / 2:6.1f} "
            f"{setc:7.1f} {corr:>6s}",
            flush=True,
        )
    print(f"\nDEFAULT = {DEFAULT_CONFIG}")
    print("img/s: extraction throughput of that row (both seasons; 'cached' = read from cache)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
