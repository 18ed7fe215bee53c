"""Words of the regimes chapter (``hops_regimes``) that need the prose helpers.

:func:`rank_findings` compares the diagnostics' rank correlations in the worlds and in
the model; :func:`agreement_findings` says who wins among the model's sweep points that
lie in the worlds' range. Both return flat ``{name: value}`` dicts the chapter glues.
"""

from __future__ import annotations

import numpy as np

from .prose import listed, span

__all__ = ["rank_findings", "agreement_findings"]


def rank_findings(rank, diagnostics) -> dict:
    """The diagnostics' Spearman correlations with HOPS minus pooling, worlds against model.

    ``rank``: indexed by diagnostic, columns ``worlds (query conditions)`` and ``model
    (sweep points)``; ``diagnostics``: the diagnostics compared, in order.

    Returns
    -------
    dict
        ``rank_strongest`` (the diagnostic strongest in the worlds) and its value
        ``rank_strongest_value``, ``rank_same`` (how many have the same sign in both),
        ``rank_same_list`` and ``rank_opposite`` (their names, or ``"none"``).
    """
    w, mo = rank["worlds (query conditions)"], rank["model (sweep points)"]
    same = [c for c in diagnostics if np.sign(w[c]) == np.sign(mo[c])]
    return {
        "rank_strongest": w.abs().idxmax(),
        "rank_strongest_value": float(w[w.abs().idxmax()]),
        "rank_same": len(same),
        "rank_same_list": listed(same) if same else "none",
        "rank_opposite": listed([c for c in diagnostics if c not in same]) or "none",
    }


def agreement_findings(model, world_points, diagnostic: str = "margin correlation") -> dict:
    """Who wins in the model's sweep points within the worlds' range of one diagnostic.

    ``model``: one row per sweep point, ``world_points`` one per query condition, both with
    the ``diagnostic`` and a ``hops - pooling`` column.

    Returns
    -------
    dict
        ``margin_range`` (the worlds' range, as text), ``model_share`` and ``world_share``
        (% of points where HOPS is ahead; NaN for the model when none of its points lies in
        the range) and ``who_wins`` (``"agree"`` when both majorities are on one side).
    """
    lo, hi = world_points[diagnostic].min(), world_points[diagnostic].max()
    near = model[model[diagnostic].between(lo, hi)]
    model_share = (near["hops - pooling"] > 0).mean() if len(near) else float("nan")
    world_share = (world_points["hops - pooling"] > 0).mean()
    return {
        "margin_range": span([lo, hi], "{:.2f}"),
        "model_share": float(100 * model_share),
        "world_share": float(100 * world_share),
        "who_wins": "agree" if (model_share > 0.5) == (world_share > 0.5) else "disagree",
    }
