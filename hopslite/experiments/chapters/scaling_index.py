"""The vector-index chapter (``scaling_index``): what its tables of index runs say.

Each function reads the tables the chapter builds from
:func:`hopslite.experiments.index_recall.model_comparison`, ``world_comparison`` and
``equal_memory_crossover`` and returns a small table or a flat ``{name: value}`` dict
of the numbers and words its sentences quote:

- :func:`exact_against_theory`: exact search against the Gaussian prediction;
- :func:`timing_trust`: whether the run's time ratios can be read as measurements;
- :func:`margin_summary`: HOPS's margin over pooling under compression;
- :func:`crossover_table`: from which bytes per place HOPS beats pooling of equal memory;
- :func:`world_margins`: the margins on the book's worlds;
- :func:`planet_summary`: places per machine and shards for a planet of places.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..._optional import optional_import
from .. import theory

__all__ = [
    "exact_against_theory",
    "theory_gaps",
    "timing_trust",
    "margin_summary",
    "crossover_table",
    "world_margins",
    "planet_summary",
]

SINGLE, POOLING, HOPS = "single", "pooling", "HOPS"


def exact_against_theory(
    recall, sizes: Sequence[int], *, n_sets: int = 4, dim: int = 128, sigma_noise: float = 1.4
):
    """Exact-search Recall@1 beside :func:`~hopslite.experiments.theory.predicted_recall_at_1`.

    ``recall``: Recall@1 (%) with one row per index (``"exact"`` among them) and
    columns ``"<method>, M = <M:,>"`` for the methods single, pooling and HOPS.

    Returns
    -------
    DataFrame
        Index the sizes M (as ``"10,000"``); columns the measured Recall@1 (%) of the three methods, the
        prediction for one reference set (K = 1) and for HOPS (K = ``n_sets``), and
        each measurement minus its prediction (points).
    """
    pd = optional_import("pandas")
    rows = {}
    for m in sizes:
        exact = {
            name: float(recall.loc["exact", f"{name}, M = {m:,}"])
            for name in (SINGLE, POOLING, HOPS)
        }
        single, hops = (
            100 * float(theory.predicted_recall_at_1(k, dim, m, 1.0, sigma_noise))
            for k in (1, n_sets)
        )
        rows[f"{m:,}"] = {
            "single, exact": exact[SINGLE],
            "single, predicted": single,
            "single, exact - predicted": exact[SINGLE] - single,
            "pooling, exact": exact[POOLING],
            "HOPS, exact": exact[HOPS],
            "HOPS, predicted": hops,
            "HOPS, exact - predicted": exact[HOPS] - hops,
        }
    return pd.DataFrame(rows).T.rename_axis("M")


def theory_gaps(table) -> dict:
    """The range of measurement minus prediction over :func:`exact_against_theory`'s rows.

    Returns
    -------
    dict with ``gap_lo`` and ``gap_hi`` (points) over both methods and every M.
    """
    gaps = table[[c for c in table.columns if c.endswith("exact - predicted")]].to_numpy()
    return {"gap_lo": float(gaps.min()), "gap_hi": float(gaps.max())}


def timing_trust(cost, *, column: str = "time / exact, HOPS", factor: float = 1.25) -> dict:
    """Exact HOPS against exact single search: the same work, so a time ratio near 1.

    Returns
    -------
    dict with ``ratio`` (the exact row of ``column``) and ``verdict``: whether it lies
    within ``factor`` of 1 (the time ratios are measurements) or not (a busy machine).
    """
    ratio = float(cost.loc["exact", column])
    if abs(np.log(ratio)) < np.log(factor):
        verdict = "close to 1, the ratios of the table are measurements"
    else:
        verdict = (
            "far from 1, the machine was busy with other work during the run and the time "
            "ratios are noise beyond a factor of about that size; the memory columns are exact"
        )
    return {"ratio": ratio, "verdict": verdict}


def margin_summary(margin, *, within: float = 5.0) -> dict:
    """HOPS minus pooling (points) under compression against the exact margin.

    ``margin``: one row per index (``"exact"`` among them), one column per M.

    Returns
    -------
    dict with ``exact`` (the exact margin over M, as text), ``lo``/``hi`` (the range
    under compression), ``kept`` (compressed cases within ``within`` points of the exact
    margin or above it), ``ahead`` (cases where HOPS stays ahead) and ``cases``.
    """
    exact = margin.loc["exact"]
    compressed = margin.drop(index="exact")
    kept = compressed.ge(exact - within, axis=1)
    lo, hi = float(exact.min()), float(exact.max())
    return {
        "exact": f"{lo:+.1f}" if np.isclose(lo, hi) else f"{lo:+.1f} to {hi:+.1f}",
        "lo": float(compressed.min().min()),
        "hi": float(compressed.max().max()),
        "kept": int(kept.values.sum()),
        "ahead": int((compressed > 0).values.sum()),
        "cases": int(compressed.size),
    }


def crossover_table(equal: Mapping[int, Mapping]):
    """Per M, from which bytes per place HOPS beats every pooling index of no more memory.

    ``equal``: M -> :func:`~hopslite.experiments.index_recall.equal_memory_crossover`.

    Returns
    -------
    DataFrame
        Index M (as ``"10,000"``); columns ``HOPS beats pooling of no more memory from
        (bytes per place)`` (``"never"`` when no HOPS index does) and ``HOPS indexes that
        do not`` (names and bytes, or ``"none"``).
    """
    pd = optional_import("pandas")
    rows = {}
    for m, e in equal.items():
        smallest = e["smallest_beating_bytes"]
        lost = [f"{p['index']} ({p['bytes']:,.0f} B)" for p in e["points"] if not p["beats"]]
        rows[f"{m:,}"] = {
            "HOPS beats pooling of no more memory from (bytes per place)": "never"
            if smallest is None
            else f"{smallest:,.0f}",
            "HOPS indexes that do not": ", ".join(lost) or "none",
        }
    return pd.DataFrame(rows).T.rename_axis("M")


def world_margins(world_rows: Mapping[str, object]):
    """HOPS minus pooling (points) per book world: exact, and its range under compression.

    ``world_rows``: world label (``"<world> (...)"``) -> the index records of
    :func:`~hopslite.experiments.index_recall.world_comparison` as a DataFrame.

    Returns
    -------
    DataFrame
        Index the world's name; columns ``exact``, ``compressed, lowest`` and
        ``compressed, highest``.
    """
    pd = optional_import("pandas")
    from ..index_recall import margins_under_compression

    rows = {}
    for w, r in world_rows.items():
        margin = 100 * pd.Series(margins_under_compression(r))
        rest = margin.drop("exact")
        rows[w.split(" (")[0]] = {
            "exact": float(margin["exact"]),
            "compressed, lowest": float(rest.min()),
            "compressed, highest": float(rest.max()),
        }
    return pd.DataFrame(rows).T.rename_axis("world")


def planet_summary(
    sized, recall, *, memory_bytes: float, n_places: int = 10**9, pq: str = "IVF-PQ 16 B"
) -> dict:
    """Places per machine and shards for ``n_places`` from the measured bytes per place.

    ``sized``: bytes per place, one row per index, columns ``HOPS`` and ``pooling``;
    ``recall``: HOPS's Recall@1 (fraction) in the ``pq`` index.

    Returns
    -------
    dict with, for exact float32 HOPS, ``exact_bytes``, ``exact_millions`` (places per
    machine of ``memory_bytes``, millions), ``exact_shards`` and ``exact_pool_shards``
    (pooling); for the ``pq`` index, ``pq_bytes``, ``pq_billions``, ``pq_machines`` and
    ``pq_recall`` (%).
    """
    exact, pq_bytes = float(sized.loc["exact", HOPS]), float(sized.loc[pq, HOPS])
    return {
        "exact_bytes": exact,
        "exact_millions": memory_bytes / exact / 1e6,
        "exact_shards": float(np.ceil(n_places * exact / memory_bytes)),
        "exact_pool_shards": float(np.ceil(n_places * sized.loc["exact", POOLING] / memory_bytes)),
        "pq_bytes": pq_bytes,
        "pq_billions": memory_bytes / pq_bytes / 1e9,
        "pq_machines": float(np.ceil(n_places * pq_bytes / memory_bytes)),
        "pq_recall": 100 * float(recall),
    }
