"""Recall, memory and query time of single, pooled and HOPS maps in faiss indexes.

:func:`compare_indexes` puts each map (one reference set, pooling over K sets, the
HOPS signatures) into each index setting of :data:`INDEX_SETTINGS` (exact flat search,
IVF-Flat, IVF-PQ at several code sizes, 8-bit scalar quantisation, HNSW) through
:class:`hopslite.index.IndexedMap`, and measures in one run Recall@1, the bytes per
place of the serialised index and the query time, with memory and time as ratios to
exact search of one reference set. :func:`cached_comparison` keeps its result on
disk, keyed by the data, every argument and the faiss version; :func:`model_comparison`
runs it on the descriptor model of the scaling chapter. :func:`margins_under_compression` and
:func:`equal_memory_crossover` answer the chapter's two questions from a result.
"""

from __future__ import annotations

import time

import numpy as np

from .._optional import optional_import
from .._validation import check_matrix, check_positive_int, check_reference_sets, check_seed
from ..data.cache import cached_json, content_key
from ..index import IndexedMap
from ..maps import build_map
from ..metrics import recall_at_n
from .scaling import sample_descriptor_model

__all__ = [
    "INDEX_SETTINGS",
    "WORLD_SETTINGS",
    "METHODS",
    "compare_indexes",
    "cached_comparison",
    "model_comparison",
    "world_comparison",
    "margins_under_compression",
    "equal_memory_crossover",
]

#: (label, kind, parameters) of every index compared, exact search first.
INDEX_SETTINGS = (
    ("exact", "flat", {}),
    ("IVF-Flat", "ivf-flat", {}),
    *((f"IVF-PQ {b} B", "ivf-pq", {"code_bytes": b}) for b in (4, 8, 16, 32, 64)),
    ("SQ8", "sq8", {}),
    ("HNSW", "hnsw", {"hnsw_m": 16}),
)

#: The indexes of the worlds' comparison (:func:`world_comparison`): two code sizes.
WORLD_SETTINGS = tuple(
    s
    for s in INDEX_SETTINGS
    if s[0] in ("exact", "IVF-Flat", "IVF-PQ 16 B", "IVF-PQ 64 B", "SQ8", "HNSW")
)

#: The maps compared, keys of :data:`hopslite.maps.METHOD_LABELS`.
METHODS = ("single", "pooling", "hops")

#: Version of the cached records' layout: change it when they change.
_SCHEMA = 1


def _settings(settings) -> list[tuple[str, str, dict]]:
    settings = list(settings)
    if not settings or settings[0][1] != "flat":
        raise ValueError(
            "settings must start with exact search (kind 'flat'): the ratios are to it"
        )
    return settings


def compare_indexes(
    references,
    queries,
    true_places,
    *,
    tolerance: int = 0,
    settings=INDEX_SETTINGS,
    methods=METHODS,
    nprobe: int = 16,
    ef_search: int = 64,
    seed: int = 0,
) -> list[dict]:
    """Recall@1, memory and query time of each map in each index, measured in one run.

    Parameters
    ----------
    references : (K, M, D) array, the K reference sets (``"single"`` uses set 0)
    queries : (Q, D) array
    true_places : (Q,) int array, the true place of every query
    tolerance : int, frames of slack of Recall@1 (:func:`hopslite.recall_at_n`)
    settings : sequence of (label, kind, parameters), the first of kind ``"flat"``
    methods : sequence of ``"single"``, ``"pooling"``, ``"hops"``
    nprobe, ef_search : int, search parameters of the IVF and HNSW indexes
    seed : int, seed of faiss's k-means

    Returns
    -------
    list of dicts, one per (method, index): ``method``, ``index`` (label), ``factory``,
    ``recall`` (Recall@1, a fraction), ``bytes_per_place`` (serialised index / M),
    ``code_bytes_per_place`` (faiss's code size times vectors per place), ``seconds``
    (query time of all queries), ``memory_ratio`` and ``time_ratio`` (to exact search of
    the single reference set in the same run).
    """
    sets = check_reference_sets(references)
    q = check_matrix(queries, "queries", nonzero_rows=True)
    true = np.asarray(true_places)
    if true.shape != (q.shape[0],):
        raise ValueError(
            f"true_places has shape {true.shape}; expected ({q.shape[0]},), one per query"
        )
    settings = _settings(settings)
    seed = check_seed(seed)
    records = []
    for method in methods:
        reference_map = build_map(method, sets)
        for label, kind, params in settings:
            indexed = IndexedMap(
                reference_map, kind, nprobe=nprobe, ef_search=ef_search, seed=seed, **params
            )
            start = time.perf_counter()
            ranked = indexed.rank(q, k=1)
            seconds = time.perf_counter() - start
            records.append(
                {
                    "method": method,
                    "index": label,
                    "factory": indexed.factory,
                    "recall": recall_at_n(ranked, true, n=1, tolerance=tolerance)[1],
                    "bytes_per_place": indexed.bytes_per_place,
                    "code_bytes_per_place": indexed.code_bytes
                    * indexed.n_stored_vectors
                    / indexed.n_places,
                    "seconds": seconds,
                }
            )
    base = next(
        r for r in records if r["index"] == settings[0][0] and r["method"] == records[0]["method"]
    )
    for r in records:
        r["memory_ratio"] = r["bytes_per_place"] / base["bytes_per_place"]
        r["time_ratio"] = r["seconds"] / base["seconds"]
    return records


def cached_comparison(
    references,
    queries,
    true_places,
    *,
    tolerance: int = 0,
    settings=INDEX_SETTINGS,
    methods=METHODS,
    nprobe: int = 16,
    ef_search: int = 64,
    seed: int = 0,
) -> list[dict]:
    """:func:`compare_indexes`, cached on disk.

    The records are stored as JSON under ``<cache>/index``, keyed by the arrays'
    contents, every argument, the faiss version and the layout of the records, and read
    back on the next call (their times are those of the run that computed them).
    """
    faiss = optional_import("faiss")
    sets = check_reference_sets(references)
    q = check_matrix(queries, "queries", nonzero_rows=True)
    true = np.ascontiguousarray(true_places, dtype=np.int64)
    settings = _settings(settings)
    args = dict(
        tolerance=tolerance,
        settings=[list(s) for s in settings],
        methods=list(methods),
        nprobe=nprobe,
        ef_search=ef_search,
        seed=seed,
    )
    key = content_key("index-comparison", _SCHEMA, faiss.__version__, sets, q, true, args)

    def compute() -> dict:
        records = compare_indexes(
            sets,
            q,
            true,
            tolerance=tolerance,
            settings=settings,
            methods=methods,
            nprobe=nprobe,
            ef_search=ef_search,
            seed=seed,
        )
        return {"arguments": args, "records": records}

    return cached_json("index", key, compute, decode=lambda found: found["records"])


def model_comparison(
    n_places: int,
    *,
    n_sets: int = 4,
    dim: int = 128,
    sigma_noise: float = 1.4,
    n_queries: int = 1000,
    seed: int = 0,
    cache: bool = True,
    **kwargs,
) -> list[dict]:
    """:func:`compare_indexes` on the descriptor model (cached by :func:`cached_comparison`).

    The model is :func:`hopslite.experiments.scaling.sample_descriptor_model` with
    ``sigma_place = 1``, no condition shift and independent noise of ``sigma_noise``
    (the case whose HOPS recall :func:`hopslite.experiments.theory.predicted_recall_at_1`
    predicts); the queries are ``n_queries`` places drawn without replacement with
    ``seed``. Other keyword arguments go to :func:`compare_indexes`.
    """
    m = check_positive_int(n_places, "n_places")
    n_q = check_positive_int(n_queries, "n_queries", maximum=m)
    references, queries = sample_descriptor_model(
        m, n_sets, dim, sigma_noise=sigma_noise, seed=seed
    )
    chosen = np.sort(np.random.default_rng(seed).choice(m, n_q, replace=False))
    run = cached_comparison if cache else compare_indexes
    return run(references, queries[chosen], chosen, seed=seed, **kwargs)


def world_comparison(dataset, descriptors, *, settings=WORLD_SETTINGS, **kwargs) -> list[dict]:
    """:func:`cached_comparison` on a dataset: its last condition as queries, the others as
    the reference sets (``"single"`` is the first of them), Recall@1 with its tolerance.

    Parameters
    ----------
    dataset : hopslite.data.datasets.Dataset
    descriptors : dict condition -> (M, D) array (:func:`hopslite.dataset_descriptors`)
    """
    query = dataset.conditions[-1]
    sets = np.stack([descriptors[c] for c in dataset.conditions if c != query])
    q = descriptors[query]
    return cached_comparison(
        sets, q, np.arange(len(q)), tolerance=dataset.tolerance, settings=settings, **kwargs
    )


def _records(records) -> list[dict]:
    """The records of :func:`compare_indexes`, from a list of dicts or a DataFrame of them."""
    return records.to_dict("records") if hasattr(records, "to_dict") else list(records)


def margins_under_compression(
    records, *, better: str = "hops", worse: str = "pooling"
) -> dict[str, float]:
    """Recall@1 of ``better`` minus ``worse`` in each index (a fraction), by index label.

    ``records`` is a result of :func:`compare_indexes` (a list of dicts, or a DataFrame).
    """
    records = _records(records)
    recall = {(r["method"], r["index"]): r["recall"] for r in records}
    labels = dict.fromkeys(r["index"] for r in records)
    return {
        label: recall[better, label] - recall[worse, label]
        for label in labels
        if (better, label) in recall and (worse, label) in recall
    }


def equal_memory_crossover(
    records, *, better: str = "hops", worse: str = "pooling", size: str = "bytes_per_place"
) -> dict:
    """Where ``better`` beats every ``worse`` index of no more memory per place.

    For each index of ``better`` (HOPS), the best Recall@1 of the ``worse`` (pooling)
    indexes whose ``size`` per place is at most as large: HOPS beats K compressed sets
    at that memory when its recall is higher.

    Returns
    -------
    dict with ``points`` (a list of dicts: ``index``, ``bytes``, ``recall``,
    ``best_worse_recall``, ``best_worse_index``, ``beats``) sorted by bytes, and
    ``smallest_beating_bytes`` (the fewest bytes per place at which ``better`` beats,
    or None). ``records`` as for :func:`margins_under_compression`.
    """
    records = _records(records)
    mine = sorted((r for r in records if r["method"] == better), key=lambda r: r[size])
    theirs = [r for r in records if r["method"] == worse]
    points = []
    for r in mine:
        fitting = [t for t in theirs if t[size] <= r[size]]
        best = max(fitting, key=lambda t: t["recall"], default=None)
        points.append(
            {
                "index": r["index"],
                "bytes": r[size],
                "recall": r["recall"],
                "best_worse_recall": None if best is None else best["recall"],
                "best_worse_index": None if best is None else best["index"],
                "beats": best is None or r["recall"] > best["recall"],
            }
        )
    beating = [p["bytes"] for p in points if p["beats"]]
    return {"points": points, "smallest_beating_bytes": min(beating) if beating else None}
