"""Augmented copies of one traverse as references: why they help less than real ones.

The synthetic chapter fuses one real reference traverse (the *original*) with
augmented copies of it (paper Sec. 4.6, Table 4). This module measures, one factor
at a time, what decides whether such a fusion beats the best single reference set:

- :func:`fusion_subsets`: HOPS of the original and every subset of its copies (the
  number of copies, and which ones), with the single recalls of the sets fused, all
  from one cosine matrix per (query condition, reference set);
- :func:`margin_correlations`: how strongly each reference set's per-query margins
  (:func:`hopslite.experiments.diagnostics.margins`) correlate with the original's: copies
  of one image share its failures, real traverses less so;
- :func:`disagreement_factors`: per query condition, whether the book's verdict (HOPS
  above the best single set) differs from the paper's and, where it does, the factor a
  fixed rule names from the measured numbers.

:func:`gardens_point_change` applies the committed Gardens Point prediction's test, and
:func:`dose_sentence` answers the darkening-dose exercise; the chapter's other sentences
and its figure of the factors are written and drawn by :mod:`hopslite.report.synthetic`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping

import numpy as np

from ..._optional import optional_import
from ..._validation import check_condition_sets, check_matrix, check_real, check_tolerance
from ...maps import HOPS
from ...metrics import recall_at_n
from ...similarity import cosine_similarity
from ..diagnostics import margins

__all__ = [
    "DISAGREEMENT_FACTORS",
    "paper_gain",
    "fusion_subsets",
    "margin_correlations",
    "disagreement_factors",
    "gardens_point_change",
    "dose_sentence",
]

#: The factors :func:`disagreement_factors` can name, with their rule (checked in order).
DISAGREEMENT_FACTORS = {
    "resolution": "McNemar p >= alpha for HOPS against the best single set, and the paper's gain is "
    "below `resolution` points: a difference the data cannot resolve",
    "a copy is the better reference": "the best single set is a copy, and HOPS beats the original",
    "dilution": "otherwise: HOPS is not above the original, the copies dilute its signature",
}


def paper_gain():
    """The paper's Table 4: HOPS minus its best single reference set, per query condition.

    Returns
    -------
    pandas.Series (query conditions,), Recall@1 points, from
    :data:`hopslite.experiments.paper.SYNTHETIC` (SALAD on RobotCar; the single sets are
    sunny and its three augmented copies).
    """
    pd = optional_import("pandas")
    from ..paper import SYNTHETIC

    published = pd.DataFrame(SYNTHETIC).T
    singles = published.loc[["sunny", "synthetic dark", "poisson noise", "downsample-upsample"]]
    return (published.loc["hops"] - singles.max()).rename("paper gain")


def _split(references, queries, original, *, shared: bool):
    """Checked ``(references, queries)``; ``shared``: a query may also be a reference set."""
    if not isinstance(references, Mapping) or len(references) < 2:
        raise ValueError(
            "references must be a mapping holding the original and at least one other set; "
            f"got {references if not isinstance(references, Mapping) else list(references)!r}"
        )
    refs = check_condition_sets(references, "references")
    if not isinstance(original, str) or original not in refs:
        raise ValueError(f"original={original!r} is not a key of references {list(refs)}")
    if not isinstance(queries, Mapping) or not queries:
        raise TypeError("queries must be a non-empty mapping {query condition: (M, D) array}")
    shape = refs[original].shape
    qs = {}
    for q, x in queries.items():
        qs[q] = check_matrix(x, f"queries[{q!r}]", nonzero_rows=True)
        if qs[q].shape != shape:
            raise ValueError(
                f"queries[{q!r}] has shape {qs[q].shape}; expected {shape} like the "
                f"reference set {original!r} (row i must be place i)"
            )
    clash = sorted(set(qs) & set(refs))
    if original in qs or (clash and not shared):
        raise ValueError(f"condition name(s) {clash} are both a query and a reference set")
    return refs, qs


def _recall(scores: np.ndarray, tolerance: int) -> float:
    """Recall@1 (%) of (Q, M) scores, query i = place i; ties to the lower index, as the maps."""
    ranked = np.argmax(scores, axis=1)[:, None]
    return 100.0 * recall_at_n(ranked, np.arange(scores.shape[0]), n=1, tolerance=tolerance)[1]


def fusion_subsets(
    references: Mapping[str, np.ndarray],
    queries: Mapping[str, np.ndarray],
    tolerance: int = 0,
    *,
    original: str,
):
    """Recall@1 of HOPS of the original and every subset of its copies, per query condition.

    Parameters
    ----------
    references : mapping {name: array (M, D)}
        The original traverse and its copies (row i = place i in every set).
    queries : mapping {query condition: array (M, D)}
        The real query conditions, row i = place i; no name shared with ``references``.
    tolerance : int
        Frames of slack.
    original : str
        The key of the original traverse in ``references``; every fused subset holds it.

    Returns
    -------
    pandas.DataFrame, one row per (query, subset of copies), the empty subset first:
    ``query``, ``copies`` (the copies fused, joined by ``" + "``; ``""`` for none),
    ``k`` (their number), ``hops`` (Recall@1 %, HOPS of the original and those copies;
    for k = 0 the original alone), ``original`` (the original alone), ``best single``
    (the best of the fused sets alone) and ``best set`` (its name, the first on a tie).
    HOPS is scored as :func:`hopslite.multi_reference_table` scores it
    (:meth:`hopslite.HOPS.scores_from_similarities`), so the full subset gives that
    table's HOPS row.
    """
    pd = optional_import("pandas")
    refs, qs = _split(references, queries, original, shared=False)
    tol = check_tolerance(tolerance)
    copies = [r for r in refs if r != original]
    norms = {r: np.linalg.norm(x, axis=1).astype(np.float32) for r, x in refs.items()}
    rows = []
    for q, x in qs.items():
        sims = {r: cosine_similarity(x, y) for r, y in refs.items()}
        single = {r: _recall(s, tol) for r, s in sims.items()}
        for k in range(len(copies) + 1):
            for subset in itertools.combinations(copies, k):
                fused = [original, *subset]
                total = np.zeros_like(refs[original])
                for r in fused:
                    total += refs[r]
                scores = HOPS.scores_from_similarities(
                    np.stack([sims[r] for r in fused]),
                    np.stack([norms[r] for r in fused]),
                    np.linalg.norm(total, axis=1),
                )
                best = max(fused, key=lambda r: single[r])  # the first of the maxima
                rows.append(
                    {
                        "query": q,
                        "copies": " + ".join(subset),
                        "k": k,
                        "hops": _recall(scores, tol) if k else single[original],
                        "original": single[original],
                        "best single": single[best],
                        "best set": best,
                    }
                )
    return pd.DataFrame(rows)


def margin_correlations(
    references: Mapping[str, np.ndarray],
    queries: Mapping[str, np.ndarray],
    tolerance: int = 0,
    *,
    original: str,
):
    """Correlation of each reference set's per-query margins with the original's.

    Parameters
    ----------
    references : mapping {name: array (M, D)}
        The original and the sets to compare with it (copies, real traverses).
    queries : mapping {query condition: array (M, D)}
        Query conditions; a reference set with the same name as a query is skipped
        for that query (a condition is not its own reference).
    tolerance : int
        Frames of slack (the margins' true window).
    original : str
        Key of the original in ``references``.

    Returns
    -------
    pandas.DataFrame (query conditions, the other reference sets): the Pearson
    correlation, over the M queries, of :func:`~hopslite.experiments.diagnostics.margins`
    against the set with the margins against the original. 1 when the set fails on
    exactly the queries the original fails on, by the same amounts; NaN where the set
    is the query itself.
    """
    pd = optional_import("pandas")
    refs, qs = _split(references, queries, original, shared=True)
    tol = check_tolerance(tolerance)
    others = [r for r in refs if r != original]
    out = pd.DataFrame(np.nan, index=pd.Index(list(qs), name="query"), columns=others)
    for q, x in qs.items():
        base = margins(cosine_similarity(x, refs[original]), tol)
        if np.std(base) == 0:
            raise ValueError(f"the margins of query {q!r} against {original!r} are constant")
        for r in others:
            if r == q:
                continue
            m = margins(cosine_similarity(x, refs[r]), tol)
            out.loc[q, r] = float(np.corrcoef(base, m)[0, 1]) if np.std(m) > 0 else np.nan
    return out


def disagreement_factors(
    table,
    paper_gain: Mapping[str, float],
    *,
    original: str,
    alpha: float = 0.05,
    resolution: float = 1.0,
):
    """Where the book's verdict differs from the paper's, and the factor a fixed rule names.

    Parameters
    ----------
    table : MultiReferenceTable
        The book's table (:func:`hopslite.multi_reference_table`) with single rows (the
        original and its copies), a HOPS row and per-query hits.
    paper_gain : mapping {query condition: points}
        The paper's HOPS minus its best single set, for the table's query conditions.
    original : str
        The single row that is the real traverse; the others are copies.
    alpha : float in (0, 1)
        Significance level of McNemar's test (:meth:`MultiReferenceTable.paired_tests`).
    resolution : float > 0
        A paper gain below this many points (in absolute value) counts as small.

    Returns
    -------
    pandas.DataFrame (query conditions): ``paper gain``, ``book gain`` (HOPS minus the
    best single set), ``book vs original`` (HOPS minus the original), ``best single``
    (its row), ``p`` (McNemar, HOPS against that row), ``paper wins`` / ``book wins``
    (gain > 0, strictly), ``disagree`` and ``factor``: a key of :data:`DISAGREEMENT_FACTORS`, the
    first whose rule holds, where the verdicts differ; None where they agree.
    """
    pd = optional_import("pandas")
    alpha = check_real(alpha, "alpha", low=0, high=1, low_open=True, high_open=True)
    resolution = check_real(resolution, "resolution", low=0, low_open=True)
    if original not in table.single_rows:
        raise ValueError(
            f"original={original!r} is not a single row of the table {table.single_rows}"
        )
    if not isinstance(paper_gain, Mapping):
        raise TypeError(
            f"paper_gain must be a mapping {{query condition: points}}; got {type(paper_gain).__name__}"
        )
    queries = list(table.recall.columns)
    missing = [q for q in queries if q not in paper_gain]
    if missing:
        raise ValueError(f"paper_gain has no value for the query condition(s) {missing}")
    tests = table.paired_tests()
    rows = {}
    for q in queries:
        book = float(tests.loc[q, "best single: points"])
        paper = float(paper_gain[q])
        vs_original = float(table.recall.loc["HOPS", q] - table.recall.loc[original, q])
        best, p = tests.loc[q, "best single"], float(tests.loc[q, "best single: p"])
        disagree = (paper > 0) != (book > 0)
        factor = None
        if disagree:
            if p >= alpha and abs(paper) < resolution:
                factor = "resolution"
            elif best != original and vs_original > 0:
                factor = "a copy is the better reference"
            else:
                factor = "dilution"
        rows[q] = {
            "paper gain": paper,
            "book gain": book,
            "book vs original": vs_original,
            "best single": best,
            "p": p,
            "paper wins": paper > 0,
            "book wins": book > 0,
            "disagree": disagree,
            "factor": factor,
        }
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame["factor"] = pd.Series(
        [rows[q]["factor"] for q in queries], index=frame.index, dtype=object
    )
    frame.index.name = "query"
    return frame


def gardens_point_change(recall, *, original: str = "day_right") -> dict:
    """Gardens Point's night queries: the copies against a real second traverse.

    ``recall``: frame of Recall@1 (%) with rows ``original`` and ``HOPS`` and two columns,
    HOPS of the original with its copies and HOPS of the original with the real second
    traverse, in that order.

    Returns
    -------
    dict
        ``original``, ``alone`` (its Recall@1), ``with_copies`` and ``with_real`` (HOPS
        minus it, points) and ``verdict``: ``"holds"`` when the copies gain at most 3 points
        and less than the real traverse (the committed prediction's test), else
        ``"does not hold"``.
    """
    alone = float(recall.loc[original].iloc[0])
    with_copies, with_real = (float(v) for v in (recall.loc["HOPS"] - alone).to_numpy())
    verdict = "holds" if with_copies <= 3 and with_copies < with_real else "does not hold"
    return {
        "original": original,
        "alone": alone,
        "with_copies": with_copies,
        "with_real": with_real,
        "verdict": verdict,
    }


def dose_sentence(dose, full_night: float, exposures=(0.5, 0.2, 0.05), places: int = 300):
    """The answer of the darkening-dose exercise.

    ``dose``: frame with rows ``exposure <e>`` (HOPS of sunny and its copy darkened with
    exposure e) and ``sunny alone``, columns ``night`` and ``overcast``; ``full_night``:
    sunny alone's night Recall@1 on the full route; ``places``: the places used.

    Returns
    -------
    str
        Three sentences: sunny alone here and on the full route; whether the night recall
        grows as the darkening gets stronger and where the overcast recall lies against
        sunny alone's (above, below, not above, not below, or on both sides); what one
        query is worth.
    """
    rows = [f"exposure {e}" for e in exposures]
    night, overcast = dose.loc[rows, "night"], dose.loc[rows, "overcast"]
    alone = dose.loc["sunny alone"]
    grows = bool(np.all(np.diff(night.to_numpy()) > 0))
    level = alone["overcast"]
    side = (
        "stays above"
        if (overcast > level).all()
        else "stays below"
        if (overcast < level).all()
        else "does not rise above"
        if (overcast <= level).all()
        else "does not fall below"
        if (overcast >= level).all()
        else "lies on both sides of"
    )
    return (
        f"On the first {places} places, sunny alone finds "
        f"{alone['night']:.1f} % of the night queries, against {full_night:.1f} % on the full "
        f"route. As the exposure falls from {exposures[0]} to {exposures[-1]}, the night recall "
        f"of HOPS(sunny + darkened) {'grows' if grows else 'does not grow steadily'}, and its "
        f"overcast recall {side} sunny alone's {alone['overcast']:.1f} %. One query is "
        f"{100 / places:.2f} points here, so read the trend, not the decimals."
    )
