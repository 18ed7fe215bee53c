"""Words of the fusion chapter (``hops_fusion``) that need the prose helpers.

:func:`decision_findings` turns :func:`hopslite.experiments.identifiability.decisions`
into the ranges and answers the chapter glues into its prose and its table of claims.
"""

from __future__ import annotations

from collections.abc import Mapping

from .prose import listed, span

__all__ = ["DECISIONS", "decision_findings"]

#: The comparisons of :func:`decision_findings`: method of the study -> short glue name.
DECISIONS = {"pooling": "pool", "dmat mean": "dmat", "best single": "single"}


def decision_findings(decided: Mapping, size) -> dict:
    """Whether equally good world variants decide each comparison of HOPS.

    ``decided``: ``identifiability.decisions(...)``: per method of :data:`DECISIONS` a dict
    with ``low`` / ``high`` (fewest and most query conditions HOPS wins over the variants),
    ``book`` (its wins on the worlds as rendered) and ``flips`` (the worlds whose majority
    changes between variants), and ``cases``; ``size``: the chosen perturbation size.

    Returns
    -------
    dict
        Per comparison ``var_<key>`` (the range, as text), ``var_<key>_book`` and
        ``decide_<key>`` (the answer, ``"yes: ..."`` or ``"no: ..."`` naming the worlds
        that flip), then ``var_cases`` and ``var_size``.
    """
    out = {}
    for m, key in DECISIONS.items():
        d = decided[m]
        out[f"var_{key}"] = span([d["low"], d["high"]])
        out[f"var_{key}_book"] = d["book"]
        where = listed(d["flips"]) if d["flips"] else ""
        out[f"decide_{key}"] = (
            f"no: equally good fits give a majority either way on {where}"
            if where
            else "yes: every fit gives the same majority on every world"
        )
    out["var_cases"] = decided["cases"]
    out["var_size"] = size
    return out
