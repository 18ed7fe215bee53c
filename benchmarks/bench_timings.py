"""Timings the tests do not assert (no test asserts a wall-clock time), as ratios from one run.

Each figure is a ratio against a baseline measured in the same process on the same
data, so a loaded machine slows both sides alike:

- descriptor cache: a hit of ``describe(..., cache=True)`` on N images against the
  miss that filled it (PatchNorm, the cheapest extractor);
- multi-reference table: ``multi_reference_table`` with every method against the
  bare similarity matrices it needs (one ``cosine_similarity`` per ordered pair of
  conditions);
- image loading (real data only, ``$HOPSLITE_DATA`` with ``nordland-mini``):
  ``Dataset.images`` for both conditions against reading the same files' bytes.

Usage: python benchmarks/bench_timings.py [--images 6700] [--places 800] [--conditions 7] [--json [PATH]]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import hopslite as hl

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _results  # noqa: E402

#: Every method of the multi-reference table.
METHODS = ["single", "dmat mean", "dmat min", "dmat max", "dmat median", "pooling", "hops"]


def _seconds(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def bench_cache(n_images: int) -> dict[str, float]:
    images = np.random.default_rng(5).integers(0, 256, size=(n_images, 32, 64, 3), dtype=np.uint8)
    extractor = hl.PatchNormExtractor()
    with tempfile.TemporaryDirectory() as folder:
        miss = _seconds(lambda: hl.describe(images, extractor, cache=folder))
        hit = _seconds(lambda: hl.describe(images, extractor, cache=folder))
    return {"cache miss": miss, "cache hit": hit}


def bench_table(n_places: int, n_conditions: int) -> dict[str, float]:
    rng = np.random.default_rng(0)
    base = rng.standard_normal((n_places, 128), dtype=np.float32)
    descs = {
        f"c{k}": base + rng.standard_normal((n_places, 128), dtype=np.float32)
        for k in range(n_conditions)
    }

    def bare():
        for a in descs.values():
            for b in descs.values():
                if a is not b:
                    hl.cosine_similarity(a, b)

    return {
        "bare similarity matrices": _seconds(bare),
        "multi_reference_table": _seconds(
            lambda: hl.multi_reference_table(descs, methods=METHODS)
        ),
    }


def bench_images() -> dict[str, float] | None:
    root = os.environ.get("HOPSLITE_DATA")
    if not root or not (Path(root) / "nordland-mini").is_dir():
        return None
    ds = hl.load_dataset("nordland-mini", root=root)
    paths = [p for c in ds.conditions for p in ds.image_paths(c)]
    read = _seconds(lambda: [p.read_bytes() for p in paths])
    load = _seconds(lambda: [ds.images(c) for c in ds.conditions])
    return {"read bytes": read, "Dataset.images": load}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=6700)
    parser.add_argument("--places", type=int, default=800)
    parser.add_argument("--conditions", type=int, default=7)
    _results.add_json_argument(parser)
    args = parser.parse_args(argv)
    times = {}
    times.update(bench_cache(args.images))
    times.update(bench_table(args.places, args.conditions))
    images = bench_images()
    times.update(images or {})
    for name, seconds in times.items():
        print(f"{name:>26}: {seconds:8.3f} s")
    ratios = {
        "cache hit / cache miss": times["cache hit"] / times["cache miss"],
        "multi_reference_table / bare similarity matrices": (
            times["multi_reference_table"] / times["bare similarity matrices"]
        ),
    }
    if images:
        ratios["Dataset.images / read bytes"] = times["Dataset.images"] / times["read bytes"]
    else:
        print("image loading: skipped (no nordland-mini under $HOPSLITE_DATA)")
    for name, ratio in ratios.items():
        print(f"{name}: {ratio:.3f}")
    _results.write(
        args.json,
        benchmark="bench_timings",
        title="Timings the tests do not assert, as ratios",
        script="bench_timings.py",
        argv=argv,
        description="Each ratio is against a baseline measured in the same process on the same "
        "data: a descriptor-cache hit against the miss that filled it (PatchNorm), the "
        "multi-reference table against the bare similarity matrices it needs, and "
        "reading nordland-mini through the loader against reading its bytes.",
        settings={
            "images (cache)": args.images,
            "places (table)": args.places,
            "conditions (table)": args.conditions,
            "image loading": "nordland-mini" if images else "skipped (no nordland-mini)",
        },
        tables=[
            {
                "caption": "Seconds",
                "columns": ["measurement", "s"],
                "rows": [[name, round(s, 4)] for name, s in times.items()],
            },
            {
                "caption": "Ratios",
                "columns": ["ratio", "value"],
                "rows": [[name, round(r, 4)] for name, r in ratios.items()],
            },
        ],
    )
    return {"times": times, "ratios": ratios}


if __name__ == "__main__":
    main()
