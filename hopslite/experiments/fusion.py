"""Summaries behind the fusion and regimes chapters: fusion curves, Holm-corrected win
counts, the Gardens Point predictions set against their outcomes, and which factors of the
regime model move HOPS against pooling.

- :func:`curve_summary`: how many fusion curves (``tables.fusion_progression``) peak with
  every set fused, never fall, end above the best single set, and the largest drop;
- :func:`holm_counts`: the significant wins and losses of HOPS over the query conditions
  of one table, McNemar p-values corrected together with Holm's method (the conditions
  of one table make one verdict);
- :func:`gardens_point_outcomes`: the measured side of each multi-reference prediction of
  ``docs/preregistration/gardens_point.md``, from the two descriptors' tables;
- :func:`factor_effects`: per factor of a regime-model sweep, how far the gap moves, whether
  that exceeds what the seeds alone move, and whether its sign turns.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..metrics import holm
from .gardens_point import PREDICTIONS, PREREGISTRATION, prediction_outcomes
from .preregistration import GARDENS_POINT_URL as PREREGISTRATION_URL

__all__ = [
    "curve_summary",
    "holm_counts",
    "gardens_point_outcomes",
    "PREDICTIONS",
    "PREREGISTRATION",
    "PREREGISTRATION_URL",
    "factor_effects",
]


def curve_summary(curves: Mapping[str, object]) -> dict:
    """Counts over the fusion curves of one world, ``{query: fusion_progression frame}``.

    Returns
    -------
    dict with ``curves`` (how many), ``at_end`` (maximum reached with every set fused),
    ``never_fall``, ``above`` (last point above the best single set among those fused),
    and the largest single-step drop: ``drop`` (points, 0 if none), ``drop_query``,
    ``drop_added`` (the set whose fusion caused it).
    """
    out = {
        "curves": len(curves),
        "at_end": 0,
        "never_fall": 0,
        "above": 0,
        "drop": 0.0,
        "drop_query": None,
        "drop_added": None,
    }
    for q, p in curves.items():
        hops = p["hops"].to_numpy()
        out["at_end"] += int(hops[-1] == hops.max())
        out["never_fall"] += int(bool(np.all(np.diff(hops) >= 0)))
        out["above"] += int(hops[-1] > p["best_single"].iloc[-1])
        steps = hops[:-1] - hops[1:]
        if len(steps) and steps.max() > out["drop"]:
            i = int(steps.argmax())
            out.update(drop=float(steps[i]), drop_query=q, drop_added=p["added"].iloc[i + 1])
    return out


def holm_counts(table, key: str = "hops_vs_best_single", alpha: float = 0.05) -> dict[str, int]:
    """Significant wins and losses of HOPS in one table, Holm-corrected over its query conditions.

    Parameters
    ----------
    table : MultiReferenceTable with per-query hits
    key : ``"hops_vs_best_single"`` or ``"hops_vs_other_multi"`` (the row that decides, as in
        ``table.paired_tests()``)
    alpha : family-wise significance level

    Returns
    -------
    ``{"wins": w, "losses": l, "cases": c}``
    """
    side = table.COMPARISONS[key]
    tests = table.paired_tests()
    ok = tests[f"{side}: p"].notna()
    diff = tests.loc[ok, f"{side}: points"].to_numpy(dtype=float)
    adjusted = holm(tests.loc[ok, f"{side}: p"].to_numpy(dtype=float))
    return {
        "wins": int(((diff > 0) & (adjusted < alpha)).sum()),
        "losses": int(((diff < 0) & (adjusted < alpha)).sum()),
        "cases": int(ok.sum()),
    }


#: Where the predictions are published, and the file's path in the repository.
def gardens_point_outcomes(tables: Mapping[str, object], alpha: float = 0.05) -> dict[int, str]:
    """The measured outcome of each prediction of :data:`PREDICTIONS`, as a short phrase.

    The phrases of :func:`hopslite.experiments.gardens_point.prediction_outcomes` (its
    ``"what came"`` column), which measures them once for every chapter that shows them.

    Parameters
    ----------
    tables : {descriptor: MultiReferenceTable} for ``"default"`` and ``"hdc-delf"``, with
        rows HOPS, Pooling and dMat mean and per-query hits (Gardens Point, every condition
        a query, the others the references)
    alpha : float
        Family-wise level of the significance prediction (Holm).
    """
    return prediction_outcomes(tables, alpha=alpha)["what came"].to_dict()


def factor_effects(model, spread, values: Mapping[str, list], gap: str = "hops - pooling"):
    """Per factor of a regime sweep: the change of ``gap`` over the sweep and what it means.

    Parameters
    ----------
    model, spread : DataFrames indexed by (factor, value): the seed mean and standard
        deviation of each quantity (``hops_regimes``'s pivots of ``regimes.sweep_factor``)
    values : {factor: swept values}, in the order of the sweep (first and last are its ends,
        whatever the order of the rows of ``model``)

    Returns
    -------
    pandas.DataFrame (factor): ``change`` (last minus first value of the gap), ``margin``
    (twice the largest seed standard deviation, at least 1 point), ``moves``
    (``abs(change) > margin``), ``flips`` (the gap's sign differs somewhere from its first
    value's) and ``pooling wins`` (the gap is negative somewhere).
    """
    from .._optional import optional_import

    pd = optional_import("pandas")
    rows = {}
    for factor in values:
        order = list(values[factor])  # the sweep's order, not the pivot's
        g, sd = model.loc[factor, gap].reindex(order), spread.loc[factor, gap].reindex(order)
        change, margin = float(g.iloc[-1] - g.iloc[0]), 2 * max(float(sd.max()), 0.5)
        rows[factor] = {
            "change": change,
            "margin": margin,
            "moves": abs(change) > margin,
            "flips": bool((np.sign(g) != np.sign(g.iloc[0])).any()),
            "pooling wins": bool((g < 0).any()),
        }
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("factor")
