"""The cost chapter's experiments and verdicts (capacity, dataset signature, time, memory).

Two functions compute what the chapter draws:

- :func:`capacity_curves`: members of bundles of unrelated random vectors recognised by
  their bundle, simulated and predicted (:func:`capacities` prints K*);
- :func:`timing_runs`: query times of the three maps against K and against M.

The others read a table the chapter has computed and return a flat ``{name: value}``
dict of the numbers and verdict words its sentences quote, so that they stay true when
the worlds or the machine change:

- :func:`signature_summary`: the dataset signature of the book worlds (energy along the
  dataset mean, queries identified, measured against modelled cosine);
- :func:`slope_summary`: the fitted log-log slopes of query time against K and M;
- :func:`ratio_summary`: time and memory of the baselines against HOPS at one K;
- :func:`memory_summary`: what fits one machine at city and planet scale, on paper.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..._optional import optional_import
from ...hdc import bundle, random_hypervectors
from ...maps import SingleReference
from ...metrics import recall_at_n
from .. import scaling, theory

__all__ = [
    "FLAT_SLOPE",
    "capacity_curves",
    "capacities",
    "timing_runs",
    "signature_summary",
    "slope_summary",
    "ratio_summary",
    "memory_summary",
]

FLAT_SLOPE = 0.2
"""A slope in K within this of 0 counts as flat (timings on a shared machine move)."""

SHARE, IDENTIFIED, MODEL = "energy along the mean (%)", "identified (%)", "own, model"


def capacity_curves(
    dims: Sequence[int] = (128, 512),
    n_bundles: int = 100,
    *,
    max_sets: int = 512,
    n_points: int = 10,
    grid_points: int = 200,
):
    """Members of ``n_bundles`` bundles of K unrelated random vectors recognised by their bundle.

    For each dimension and each K of a geometric grid from 1 to ``max_sets``, K x
    ``n_bundles`` random hypervectors (seed K) are bundled K at a time and the first
    member of every bundle is the query, ranked against all bundles by cosine
    (``SingleReference``); it is recognised when its own bundle ranks first.

    Returns
    -------
    points : DataFrame
        The simulation: columns ``dim``, ``n_sets`` (K) and ``recall`` (fraction of the
        queries recognised), one row per dimension and K.
    lines : DataFrame
        The same columns, ``recall`` from :func:`~hopslite.experiments.theory.
        bundle_member_recall` on ``grid_points`` K from 1 to ``max_sets``.
    capacity : dict
        dim -> K*, :func:`~hopslite.experiments.theory.bundle_capacity` (recall 50 %).
    """
    pd = optional_import("pandas")
    ks = np.unique(np.geomspace(1, max_sets, n_points).astype(int))
    grid = np.geomspace(1, max_sets, grid_points)
    points, lines = [], []
    for n in dims:
        for k in ks:
            parts = random_hypervectors(int(k) * n_bundles, n, seed=int(k))
            parts = parts.reshape(k, n_bundles, n)
            ranked = SingleReference(bundle(parts)).rank(parts[0], 1)
            recall = recall_at_n(ranked, np.arange(n_bundles), n=(1,))[1]
            points.append({"dim": n, "n_sets": int(k), "recall": float(recall)})
        recall = theory.bundle_member_recall(grid, n, n_bundles)
        lines += [{"dim": n, "n_sets": g, "recall": r} for g, r in zip(grid, recall)]
    capacity = {n: float(theory.bundle_capacity(n, n_bundles)) for n in dims}
    return pd.DataFrame(points), pd.DataFrame(lines), capacity


def capacities(dims: Sequence[int], n_bundles: int) -> tuple[dict, dict]:
    """K* per dimension, exact (recall 50 %) and the approximation n / (2 ln M), to 0.1.

    Returns
    -------
    (exact, approximate) : two dicts dim -> float rounded to one decimal.
    """
    exact = {n: round(float(theory.bundle_capacity(n, n_bundles)), 1) for n in dims}
    approx = {n: round(float(n / (2 * np.log(n_bundles))), 1) for n in dims}
    return exact, approx


def timing_runs(
    *,
    dim: int = 2560,
    n_queries: int = 500,
    repeats: int = 2,
    n_places: int = 2000,
    n_sets: Sequence[int] = (1, 2, 4, 8),
    more_places: Sequence[int] = (500, 1000, 4000),
    at_sets: int = 4,
):
    """Query times of the maps of :func:`hopslite.experiments.scaling.time_maps`.

    Returns
    -------
    by_k : DataFrame
        ``time_maps`` rows at ``n_places`` places for every K of ``n_sets``.
    by_m : DataFrame
        Rows at ``at_sets`` reference sets for ``more_places`` and ``n_places`` places
        (the latter taken from ``by_k``, not timed twice), sorted by ``n_places``.
    """
    pd = optional_import("pandas")
    if at_sets not in n_sets:
        raise ValueError(f"at_sets={at_sets} must be one of n_sets={list(n_sets)}")
    kw = dict(dim=dim, n_queries=n_queries, repeats=repeats)
    by_k = scaling.time_maps(n_places=[n_places], n_sets=list(n_sets), **kw)
    more = scaling.time_maps(n_places=list(more_places), n_sets=[at_sets], **kw)
    by_m = pd.concat([more, by_k[by_k.n_sets == at_sets]]).sort_values("n_places")
    return by_k, by_m


def _world(row: str) -> str:
    return row.split(" (")[0]


def signature_summary(signature_table) -> dict:
    """``signature_table``: one row per ``"<world> (<condition> queries)"`` with the share
    of energy along the mean, the queries identified (%), ``cos to <world> signature``
    columns and the model's cosine with the own signature."""
    missing = [c for c in (SHARE, IDENTIFIED, MODEL) if c not in signature_table.columns]
    if missing:
        raise ValueError(f"signature_table lacks the columns {missing}")
    cos_cols = [c for c in signature_table.columns if c.startswith("cos to ")]
    own = {
        r: float(signature_table.loc[r, f"cos to {_world(r)} signature"])
        for r in signature_table.index
    }
    gap = [own[r] - float(signature_table.loc[r, MODEL]) for r in own]
    identified = signature_table[IDENTIFIED].astype(float)
    failed = identified.index[identified < 50]
    nearest = [signature_table.loc[r, cos_cols].astype(float).idxmax() for r in failed]
    return {
        "share_lo": float(signature_table[SHARE].min()),
        "share_hi": float(signature_table[SHARE].max()),
        "identified_lo": float(identified.min()),
        "identified_hi": float(identified.max()),
        "identified_best": _world(identified.idxmax()),
        "identified_worst": _world(identified.idxmin()),
        "model_gap_lo": min(gap),
        "model_gap_hi": max(gap),
        "model_below": "below the model's on every world"
        if max(gap) < 0
        else "not below the model's on every world",
        "unidentified": "none, every world's queries are identified as their own"
        if not len(failed)
        else "; ".join(
            f"the {r} are closer on average to the "
            f"{c.removeprefix('cos to ').removesuffix(' signature')} signature than to their own"
            for r, c in zip(failed, nearest)
        ),
    }


def slope_summary(slopes, *, methods=("HOPS", "pooling", "dmat mean")) -> dict:
    """``slopes``: rows HOPS, pooling, dmat mean; columns the slope in K, then in M."""
    missing = [m for m in methods if m not in slopes.index]
    if missing or slopes.shape[1] != 2:
        raise ValueError(
            f"slopes needs rows {list(methods)} and two columns (K, M); got "
            f"{list(slopes.index)} x {list(slopes.columns)}"
        )
    in_k, in_m = (slopes[c].round(2) + 0.0 for c in slopes)  # + 0.0: no "-0.00"
    hops, pool, dmat = methods
    return {
        "k_hops": float(in_k[hops]),
        "k_pooling": float(in_k[pool]),
        "k_dmat": float(in_k[dmat]),
        "m_hops": float(in_m[hops]),
        "m_pooling": float(in_m[pool]),
        "m_dmat": float(in_m[dmat]),
        "k_flat": f"flat within ±{FLAT_SLOPE}"
        if abs(in_k[hops]) < FLAT_SLOPE
        else f"not flat (beyond ±{FLAT_SLOPE})",
        "k_baselines_under_one": "both under 1"
        if max(in_k[pool], in_k[dmat]) < 1
        else "not both under 1",
    }


def ratio_summary(ratios, *, n_sets: int, reference: str = "HOPS") -> dict:
    """``ratios``: one row per method with ``time / HOPS`` and ``memory / HOPS`` at
    ``n_sets`` reference sets; the words say whether each baseline's time is under,
    about or over ``n_sets``-fold (within half a unit). Besides the ranges, each
    baseline has ``time_<name>`` and ``fold_<name>`` (spaces in the name as ``_``), and
    ``memory_phrase`` says the memory ratio in words."""
    if reference not in ratios.index:
        raise ValueError(f"ratios has no row {reference!r}; it has {list(ratios.index)}")
    time = ratios["time / HOPS"].drop(reference).astype(float)
    memory = ratios["memory / HOPS"].drop(reference).astype(float)

    def fold(r):
        return "under" if r < n_sets - 0.5 else "over" if r > n_sets + 0.5 else "about"

    memory_phrase = (
        f"{memory.iloc[0]:.2f} times HOPS's for both baselines"
        if np.ptp(memory.to_numpy()) < 0.005
        else f"{memory.min():.2f} to {memory.max():.2f} times HOPS's"
    )
    per_method = {}
    for name, r in time.items():
        key = str(name).replace(" ", "_")
        per_method[f"time_{key}"] = float(r)
        per_method[f"fold_{key}"] = fold(r)
    return {
        **per_method,
        "memory_phrase": memory_phrase,
        "time_lo": float(time.min()),
        "time_hi": float(time.max()),
        "memory_lo": float(memory.min()),
        "memory_hi": float(memory.max()),
        "memory_same": bool(np.ptp(memory.to_numpy()) < 0.005),
        "time_fold": " and ".join(sorted({fold(r) for r in time})),
        "slower": str(time.idxmax()),
    }


_POWERS = {10**6: "10⁶", 10**7: "10⁷", 10**8: "10⁸", 10**9: "10⁹"}


def _dims(ds) -> str:
    return " and ".join(f"{d:,}" for d in ds) + " D"


def memory_summary(
    ext,
    *,
    ram_gib: float = 64,
    dims: Sequence[int] = (512, 4096, 10752),
    pooled_sets: int = 10,
    hops: str = "HOPS (any K) / single",
    pooled: str = "pooling or dmat",
) -> dict:
    """What fits one machine of ``ram_gib`` GiB, from the extrapolated memories.

    ``ext``: :func:`hopslite.experiments.scaling.extrapolate`'s rows for M = 10^6 to
    10^9, the codes ``float32`` and ``1-bit`` and ``dims``, its ``method`` column renamed
    to ``hops`` (read at K = 1) and ``pooled`` (read at ``pooled_sets``).

    Returns
    -------
    dict with, for a city (10^6 places), ``city_lo``/``city_hi`` (HOPS float32 GiB over
    ``dims``), ``city_fits`` and ``city_pooled`` (where the pooled map fits, in words);
    for 10^7 to 10^8 places, ``mid_exceptions`` (float32 maps that still fit),
    ``bits_per_million`` and ``bits_at_1e8`` (GiB of 1-bit HOPS codes of 4,096 D); for
    10^9 places, ``planet_exceptions``, ``planet_tib`` (float32 4,096-D HOPS, TiB) and
    ``planet_ratio`` (pooled over HOPS).
    """
    gib = ext.set_index(["method", "code", "n_sets", "dim", "n_places"])["memory_gib"]

    def size(method, code, d, m):
        return float(gib[method, code, 1 if method == hops else pooled_sets, d, m])

    def fit(method, code, d, m):
        return size(method, code, d, m) <= ram_gib

    def short(method):
        return method.split(" (")[0]

    city = [size(hops, "float32", d, 10**6) for d in dims]
    pool_in = [d for d in dims if fit(pooled, "float32", d, 10**6)]
    pool_out = [d for d in dims if d not in pool_in]
    city_fits = all(c <= ram_gib for c in city)
    city_pooled = (
        (f"fits at {_dims(pool_in)} and " if pool_in else "")
        + (
            f"does not at {_dims(pool_out)} ({size(pooled, 'float32', pool_out[0], 10**6):.0f} "
            f"to {size(pooled, 'float32', pool_out[-1], 10**6):.0f} GiB)"
            if pool_out
            else "fits at every dimension"
        )
        + (
            ", so HOPS turns a cluster problem into a laptop problem"
            if pool_out and city_fits
            else ""
        )
    )
    mid = [
        f"{d}-D float32 {short(method)} at {_POWERS[m]} places ({size(method, 'float32', d, m):.0f} GiB)"
        for m in (10**7, 10**8)
        for method in (hops, pooled)
        for d in dims
        if fit(method, "float32", d, m)
    ]
    planet = [
        f"{code} {d}-D {short(method)} ({size(method, code, d, 10**9):.0f} GiB)"
        for method in (hops, pooled)
        for code in ("float32", "1-bit")
        for d in dims
        if fit(method, code, d, 10**9)
    ]
    hops_planet = size(hops, "float32", 4096, 10**9)
    return {
        "city_lo": min(city),
        "city_hi": max(city),
        "city_fits": "fits" if city_fits else "does not always fit",
        "city_pooled": city_pooled,
        "mid_exceptions": ("with one exception shown, " if len(mid) == 1 else "except ")
        + ", ".join(mid)
        if mid
        else "without exception among those shown",
        "bits_per_million": size(hops, "1-bit", 4096, 10**6),
        "bits_at_1e8": size(hops, "1-bit", 4096, 10**8),
        "planet_exceptions": "except " + ", ".join(planet) if planet else "without exception",
        "planet_tib": hops_planet / 1024,
        "planet_ratio": size(pooled, "float32", 4096, 10**9) / hops_planet,
    }
