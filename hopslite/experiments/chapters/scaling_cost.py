"""The verdicts of the cost chapter (capacity, dataset signature, query time and memory).

Each function reads a table the chapter has computed and returns a flat ``{name: value}``
dict of the numbers and verdict words its sentences quote, so that they stay true when
the worlds or the machine change:

- :func:`signature_summary`: the dataset signature of the book worlds (energy along the
  dataset mean, queries identified, measured against modelled cosine);
- :func:`slope_summary`: the fitted log-log slopes of query time against K and M;
- :func:`ratio_summary`: time and memory of the baselines against HOPS at one K.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FLAT_SLOPE", "signature_summary", "slope_summary", "ratio_summary"]

FLAT_SLOPE = 0.2
"""A slope in K within this of 0 counts as flat (timings on a shared machine move)."""

SHARE, IDENTIFIED, MODEL = "energy along the mean (%)", "identified (%)", "own, model"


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
        "unidentified": "none: every world's queries are identified as their own"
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
    about or over ``n_sets``-fold (within half a unit)."""
    if reference not in ratios.index:
        raise ValueError(f"ratios has no row {reference!r}; it has {list(ratios.index)}")
    time = ratios["time / HOPS"].drop(reference).astype(float)
    memory = ratios["memory / HOPS"].drop(reference).astype(float)

    def fold(r):
        return "under" if r < n_sets - 0.5 else "over" if r > n_sets + 0.5 else "about"

    return {
        "time_lo": float(time.min()),
        "time_hi": float(time.max()),
        "memory_lo": float(memory.min()),
        "memory_hi": float(memory.max()),
        "memory_same": bool(np.ptp(memory.to_numpy()) < 0.005),
        "time_fold": " and ".join(sorted({fold(r) for r in time})),
        "slower": str(time.idxmax()),
    }
