"""Benchmark single, pooled and HOPS maps in faiss indexes, as ratios from one run.

On the descriptor model of the scaling chapter (K reference sets of M places,
independent noise; ``hopslite.experiments.index_recall.model_comparison`` without its
cache), every map goes into exact flat search, IVF-Flat, IVF-PQ at
several code sizes, 8-bit scalar quantisation and HNSW; for each it reports Recall@1,
the bytes per place of the serialised index and the query time, with memory and time
as ratios to exact search of one reference set in the same run. Nothing is asserted
on the times. The results go to a JSON file with the date, the machine and the
command, which the chapter "HOPS in a vector index" reads.

Usage: python benchmarks/bench_index.py [--places 1000000] [--queries 1000] [--threads 1]
           [--out benchmarks/results/index_1000000.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _results  # noqa: E402

from hopslite.experiments.index_recall import INDEX_SETTINGS, METHODS, model_comparison

COLUMNS = ["method", "index", "R@1 (%)", "bytes/place", "memory/exact", "time/exact"]


def result_fields(records, *, model, threads, wall_seconds, faiss_version) -> dict:
    """The arguments of ``_results.write`` for one run: the performance page's settings and
    table, and the per-map records the chapter "HOPS in a vector index" reads beside them."""
    n = model["n_places"]
    rows = [
        [
            r["method"],
            r["index"],
            100 * r["recall"],
            r["bytes_per_place"],
            r["memory_ratio"],
            r["time_ratio"],
        ]
        for r in records
    ]
    return {
        "benchmark": f"index_{n}",
        "title": f"Single, pooled and HOPS maps in faiss indexes, {n:,} places",
        "description": "The descriptor model of the scaling chapter (K reference sets, "
        "independent noise) in exact, IVF-Flat, IVF-PQ, 8-bit scalar and HNSW indexes; "
        "memory and query time as ratios to exact search of one reference set in the same run.",
        "settings": {
            "places": n,
            "reference sets": model["n_sets"],
            "dimensions": model["dim"],
            "noise sigma": model["sigma_noise"],
            "queries": model["n_queries"],
            "seed": model["seed"],
            "threads": threads,
            "faiss": faiss_version,
            "wall seconds": round(wall_seconds),
        },
        "tables": [{"caption": f"M = {n:,} places", "columns": COLUMNS, "rows": rows}],
        "extra": {
            "model": model,
            "index_settings": [list(s) for s in INDEX_SETTINGS],
            "methods": list(METHODS),
            "records": records,
        },
    }


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--places", type=int, default=1_000_000)
    p.add_argument("--sets", type=int, default=4)
    p.add_argument("--dim", type=int, default=128)
    p.add_argument("--sigma-noise", type=float, default=1.4)
    p.add_argument("--queries", type=int, default=1000)
    p.add_argument("--threads", type=int, default=1, help="faiss (OpenMP) threads")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="JSON to write (default benchmarks/results/index_<places>.json)",
    )
    args = p.parse_args(argv)

    import faiss

    faiss.omp_set_num_threads(args.threads)
    start = time.perf_counter()
    records = model_comparison(
        args.places,
        n_sets=args.sets,
        dim=args.dim,
        sigma_noise=args.sigma_noise,
        n_queries=args.queries,
        seed=args.seed,
        cache=False,
    )
    wall = time.perf_counter() - start
    fields = result_fields(
        records,
        model={
            "n_places": args.places,
            "n_sets": args.sets,
            "dim": args.dim,
            "sigma_noise": args.sigma_noise,
            "n_queries": args.queries,
            "seed": args.seed,
        },
        threads=args.threads,
        wall_seconds=wall,
        faiss_version=faiss.__version__,
    )
    out = _results.write(
        str(args.out) if args.out else "", script="bench_index.py", argv=argv, **fields
    )
    width = max(len(r["index"]) for r in records)
    print(
        f"M = {args.places:,} places, K = {args.sets}, D = {args.dim}, {args.queries} queries, "
        f"{args.threads} thread(s); {wall:.0f} s in all"
    )
    print(
        f"{'method':8s} {'index':{width}s} {'R@1 %':>6s} {'B/place':>8s} {'memory/exact':>12s} "
        f"{'time/exact':>10s}"
    )
    for r in records:
        print(
            f"{r['method']:8s} {r['index']:{width}s} {100 * r['recall']:6.1f} {r['bytes_per_place']:8.0f} "
            f"{r['memory_ratio']:12.3f} {r['time_ratio']:10.2f}"
        )
    return json.loads(out.read_text())


if __name__ == "__main__":
    main()
