"""Benchmark hopslite.top_k against the alternatives, as ratios from one run.

Measured in one process on the same data (float32, unit-free random descriptors):

- bare products: the matrix products top_k needs (Q x D times D x M, in the same
  blocks), with nothing else: the BLAS sgemm limit;
- top_k: hopslite.top_k (validation, norms, products, selection);
- full-matrix argsort: the paper authors' evaluation, 1 - R_n @ Q_n.T then argsort
  over references;
- faiss IndexFlatIP exact search on normalised vectors (when faiss-cpu is installed).

Extra peak memory is measured with tracemalloc (NumPy reports its allocations to it),
as the peak above what was allocated before the call.

Usage: python benchmarks/bench_top_k.py [--queries 20000] [--refs 20000] [--dim 4096] [--k 1]
       python benchmarks/bench_top_k.py --quick      # Q = M = 4,000: a minute, not a quarter hour
       add --json [PATH] to write benchmarks/results/bench_top_k.json
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import hopslite as hl
from hopslite.similarity import DEFAULT_BLOCK_BYTES, block_rows

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _results  # noqa: E402

#: --quick: a size that runs in about a minute on two cores (the ratios, not the seconds,
#: are what carries over to the full size).
QUICK = {"queries": 4_000, "refs": 4_000}


def timed(fn, repeats: int):
    """Best wall time of ``repeats`` calls, the last result, and its extra peak bytes."""
    best, result, peak = np.inf, None, 0
    for _ in range(repeats):
        result = None
        gc.collect()
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        t0 = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - t0)
        peak = max(peak, tracemalloc.get_traced_memory()[1] - base)
        tracemalloc.stop()
    return best, result, peak


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--queries", type=int, default=20_000)
    p.add_argument("--refs", type=int, default=20_000)
    p.add_argument("--dim", type=int, default=4096)
    p.add_argument("--k", type=int, default=1)
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--skip-baseline", action="store_true", help="skip the full-matrix argsort")
    p.add_argument("--skip-faiss", action="store_true", help="skip faiss even when installed")
    p.add_argument(
        "--quick",
        action="store_true",
        help=f"Q = {QUICK['queries']:,}, M = {QUICK['refs']:,} (overrides --queries and --refs)",
    )
    _results.add_json_argument(p)
    args = p.parse_args(argv)
    if args.quick:
        args.queries, args.refs = QUICK["queries"], QUICK["refs"]

    rng = np.random.default_rng(args.seed)
    refs = rng.standard_normal((args.refs, args.dim), dtype=np.float32)
    queries = refs[rng.integers(0, args.refs, args.queries)] + rng.standard_normal(
        (args.queries, args.dim), dtype=np.float32
    )
    print(f"Q = {args.queries:,}, M = {args.refs:,}, D = {args.dim:,}, k = {args.k}, float32")

    rows = block_rows(args.refs, 4, DEFAULT_BLOCK_BYTES)
    refs_t = refs.T

    def bare():
        for start in range(0, args.queries, rows):
            queries[start : start + rows] @ refs_t
        return None

    times, peaks = {}, {}
    times["bare products"], _, peaks["bare products"] = timed(bare, args.repeats)
    times["top_k"], (idx, _), peaks["top_k"] = timed(
        lambda: hl.top_k(queries, refs, args.k), args.repeats
    )

    if not args.skip_baseline:

        def full_argsort():
            qn = queries / np.linalg.norm(queries, axis=1, keepdims=True)
            rn = refs / np.linalg.norm(refs, axis=1, keepdims=True)
            dist = 1 - rn @ qn.T  # (M, Q), as in the authors' evaluation
            return np.argsort(dist, axis=0)[: args.k].T

        times["full-matrix argsort"], base_idx, peaks["full-matrix argsort"] = timed(
            full_argsort, args.repeats
        )
        agree = float((base_idx[:, 0] == idx[:, 0]).mean())
        print(f"top-1 agreement between top_k and the full argsort: {agree:.4%}")

    try:
        if args.skip_faiss:
            raise ImportError
        import faiss
    except ImportError:
        faiss = None
        print("faiss-cpu not installed: pip install faiss-cpu to compare with IndexFlatIP")
    if faiss is not None:

        def faiss_search():
            qn = queries / np.linalg.norm(queries, axis=1, keepdims=True)
            rn = refs / np.linalg.norm(refs, axis=1, keepdims=True)
            index = faiss.IndexFlatIP(args.dim)
            index.add(rn)
            return index.search(qn, args.k)[1]

        times["faiss IndexFlatIP"], _, peaks["faiss IndexFlatIP"] = timed(
            faiss_search, args.repeats
        )

    print(f"\n{'method':<24}{'time (s)':>10}{'extra peak (MiB)':>18}")
    for name, t in times.items():
        note = "" if name != "faiss IndexFlatIP" else "  (faiss's own buffers are not traced)"
        print(f"{name:<24}{t:>10.2f}{peaks[name] / 2**20:>18.0f}{note}")
    ratios = {"top_k / bare products": times["top_k"] / times["bare products"]}
    if "full-matrix argsort" in times:
        ratios["full-matrix argsort / top_k"] = times["full-matrix argsort"] / times["top_k"]
    if "faiss IndexFlatIP" in times:
        ratios["top_k / faiss IndexFlatIP"] = times["top_k"] / times["faiss IndexFlatIP"]
    goals = {
        "top_k / bare products": "<= 1.1",
        "full-matrix argsort / top_k": ">= 4",
        "top_k / faiss IndexFlatIP": "<= 1.1",
    }
    print()
    for name, value in ratios.items():
        print(f"{name:<32}{value:>8.2f}   goal {goals[name]}")
    print(f"{'top_k extra peak memory (MiB)':<32}{peaks['top_k'] / 2**20:>8.0f}   goal < 1024")
    _results.write(
        args.json,
        benchmark="bench_top_k",
        title="hopslite.top_k against the alternatives",
        script="bench_top_k.py",
        argv=argv,
        description="Exact top-k search on random float32 descriptors, in one process on the "
        "same data: the bare matrix products top_k needs (the BLAS limit), top_k "
        "itself, the full distance matrix and argsort of the paper authors' "
        "evaluation, and faiss IndexFlatIP when faiss-cpu is installed. Extra peak "
        "memory is traced with tracemalloc (faiss's own buffers are not traced).",
        settings={
            "queries Q": args.queries,
            "references M": args.refs,
            "dimensions D": args.dim,
            "k": args.k,
            "best of": args.repeats,
            "size": "quick" if args.quick else "as given",
        },
        tables=[
            {
                "caption": "Seconds and extra peak memory",
                "columns": ["method", "s", "extra peak (MiB)"],
                "rows": [
                    [name, round(t, 3), round(peaks[name] / 2**20, 1)] for name, t in times.items()
                ],
            },
            {
                "caption": "Ratios",
                "columns": ["ratio", "value", "goal"],
                "rows": [[name, round(value, 3), goals[name]] for name, value in ratios.items()],
            },
        ],
    )
    return {"times": times, "peaks": peaks, "ratios": ratios}


if __name__ == "__main__":
    main()
