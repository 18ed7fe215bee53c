"""The findings of the fusion chapter, as numbers and words for its sentences.

Each function reads tables the chapter has computed and returns a flat
``{name: value}`` dict whose entries the chapter glues into its prose (or, for
:func:`gardens_point_sentence`, one sentence): counts, ranges and the verdict words that
follow from them, so that every sentence stays true when the worlds change. The
computations themselves live in :mod:`hopslite.experiments.fusion`,
:mod:`hopslite.experiments.frame_errors` and :mod:`hopslite.experiments.identifiability`.

- :func:`error_findings`: where the top-match errors go from the best single set to HOPS,
  and how similar neighbouring frames of a traverse are;
- :func:`gardens_point_sentence`: HOPS against pooling and averaging on Gardens Point;
- :func:`win_total` and :func:`paper_count_findings`: the paper's win counts beside the
  book's, ties counted as wins;
- :func:`near_duplicate_findings`: the urban win counts with and without the two most
  alike traverses.

Whether the world variants decide each comparison is put into words by
:func:`hopslite.report.hops_fusion.decision_findings`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..._optional import optional_import
from ...similarity import paired_cosine

__all__ = [
    "error_findings",
    "gardens_point_sentence",
    "win_total",
    "paper_count_findings",
    "near_duplicate_findings",
]


def error_findings(summary, moves, traverses: Sequence[np.ndarray], offset: int = 500) -> dict:
    """Where HOPS moves the top-match errors, and how alike neighbouring frames are.

    Parameters
    ----------
    summary : pandas.DataFrame
        ``frame_errors.error_summary`` per (query, map), with a ``near (%)`` column; the
        maps whose name starts with ``HOPS`` are HOPS, the others the best single set.
    moves : pandas.DataFrame
        Shares of all queries (%) per query (rows) and class move (columns ``far -> exact``
        and ``near -> exact`` at least).
    traverses : sequence of arrays (M, D)
        The descriptors of every traverse of the world, row i = place i.
    offset : int
        Places between the two frames of the "far" cosine.

    Returns
    -------
    dict
        ``errors_picture`` (which of the paper's pictures HOPS follows: more far-to-exact
        than near-to-exact moves is the NetVLAD one), ``far_fixed_max``,
        ``near_fixed_max`` (largest share of a condition's queries so moved, %),
        ``near_share_max`` (largest near share of the best single set, %),
        ``neighbour_cos`` and ``far_cos`` (mean cosine of a frame with the next one and
        with the one ``offset`` places on, over the traverses).
    """
    singles = summary[~summary.index.get_level_values(1).str.startswith("HOPS")]
    far_fixed, near_fixed = moves["far -> exact"], moves["near -> exact"]
    return {
        "errors_picture": "fixes large errors (the NetVLAD picture)"
        if far_fixed.sum() > near_fixed.sum()
        else "tightens near misses (the SALAD picture)",
        "far_fixed_max": float(far_fixed.max()),
        "near_fixed_max": float(near_fixed.max()),
        "near_share_max": float(singles["near (%)"].max()),
        "neighbour_cos": float(np.mean([paired_cosine(x[:-1], x[1:]).mean() for x in traverses])),
        "far_cos": float(
            np.mean([paired_cosine(x, np.roll(x, offset, 0)).mean() for x in traverses])
        ),
    }


def gardens_point_sentence(gardens: Mapping) -> str:
    """How often HOPS is above pooling and averaging on Gardens Point, both descriptors.

    ``gardens``: descriptor -> :class:`MultiReferenceTable` with rows ``HOPS``,
    ``Pooling`` and ``dMat mean``.

    Returns
    -------
    str
        The number of (descriptor, query) cells in which HOPS is strictly above each.
    """
    pd = optional_import("pandas")
    r = pd.concat({d: t.recall for d, t in gardens.items()}, axis=1)
    above = {m: int((r.loc["HOPS"] > r.loc[m]).sum()) for m in ("Pooling", "dMat mean")}
    return (
        f"On Gardens Point's real images, over both descriptors, HOPS is above "
        f"pooling in {above['Pooling']} of {r.shape[1]} cells and above "
        f"distance-matrix averaging in {above['dMat mean']}."
    )


def win_total(tables: Sequence, key: str, ties: str) -> tuple[int, int]:
    """Wins and cases of comparison ``key`` summed over ``tables``, ``ties`` counted as
    ``"win"`` or ``"loss"`` (:meth:`MultiReferenceTable.win_counts`)."""
    w = [t.win_counts(ties)[key] for t in tables]
    return sum(a for a, _ in w), sum(c for _, c in w)


def paper_count_findings(paper_tables: Mapping[str, Sequence], book_tables: Sequence) -> dict:
    """The paper's and the book's win counts of HOPS, ties as wins, and whether their
    majorities agree.

    ``paper_tables``: dataset -> the paper's tables (one per descriptor);
    ``book_tables``: the book's tables under the paper's conditions.

    Returns
    -------
    dict
        For ``single`` (HOPS against the best single set) and ``other`` (against the other
        multi-reference methods): ``paper_<x>`` and ``book_<x>`` (``"wins/cases"``) and
        ``direction_<x>`` (``"the majorities agree"`` or ``"... disagree"``).
    """
    out = {}
    papers = [t for ts in paper_tables.values() for t in ts]
    for key, short in (("hops_vs_best_single", "single"), ("hops_vs_other_multi", "other")):
        pw, pc = win_total(papers, key, "win")
        bw, bc = win_total(list(book_tables), key, "win")
        out[f"paper_{short}"] = f"{pw}/{pc}"
        out[f"book_{short}"] = f"{bw}/{bc}"
        out[f"direction_{short}"] = (
            "the majorities agree"
            if (pw / pc > 0.5) == (bw / bc > 0.5)
            else "the majorities disagree"
        )
    return out


def near_duplicate_findings(duplicates, alpha: float = 0.05) -> dict:
    """The urban wins of HOPS over the best other method with and without the two most
    alike traverses.

    ``duplicates``: one row per remaining query condition, columns ``all: HOPS - best
    other``, ``without: HOPS - best other`` (points) and ``without: p (Holm)``.

    Returns
    -------
    dict
        ``dup_before`` / ``dup_after`` (``"wins/conditions"``), ``dup_significant`` (wins
        without them with a Holm p below ``alpha``) and ``dup_verdict``: supported when a
        win is significant and the wins rise from at most half to a majority.
    """
    n = len(duplicates)
    gain_after = duplicates["without: HOPS - best other"]
    won_before = int((duplicates["all: HOPS - best other"] > 0).sum())
    won_after = int((gain_after > 0).sum())
    significant = int(((gain_after > 0) & (duplicates["without: p (Holm)"] < alpha)).sum())
    return {
        "dup_before": f"{won_before}/{n}",
        "dup_after": f"{won_after}/{n}",
        "dup_significant": significant,
        "dup_verdict": "supports the near-duplicate explanation"
        if significant > 0 and won_after > n / 2 >= won_before
        else "does not establish the near-duplicate explanation "
        "(no difference is significant, or the count does not rise): the urban disagreement "
        "stays unexplained",
    }
