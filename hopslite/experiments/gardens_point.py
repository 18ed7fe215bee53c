"""Gardens Point Walking in the paper's format, and the outcomes of its predictions.

Gardens Point Walking (Sunderhauf et al. 2015) is the one real dataset the book has with
three conditions of the same 200 places (``day_left``, ``day_right``, ``night_right``),
so each condition can be the query with the other two as references (K = 2), as in the
paper's Tables 1-3. :func:`tables` makes that table for each descriptor installed: the
book's default extractor, computed from the images, and HDC-DELF (Neubert and Schubert
2021), read from ``descriptors/hdc-delf/``. The predictions of these tables were
written before any of them was computed (``docs/preregistration/gardens_point.md``,
items 1-6); :func:`prediction_outcomes` measures each of them on the tables.
"""

from __future__ import annotations

from collections.abc import Mapping

from .._optional import optional_import
from .preregistration import GARDENS_POINT
from .tables import multi_reference_table
from .verdicts import BEST_SINGLE, paired_differences, verdict

__all__ = [
    "NAME",
    "DESCRIPTORS",
    "ALL_METHODS",
    "PREREGISTRATION",
    "PREDICTIONS",
    "tables",
    "prediction_outcomes",
]

#: The dataset's folder name in the data roots.
NAME = "gardens-point"

#: The descriptors of the tables, in order: name for ``dataset_descriptors`` -> label.
DESCRIPTORS = {"default": "default extractor", "hdc-delf": "HDC-DELF"}

#: Where the predictions were committed, before any multi-reference result on the dataset.
PREREGISTRATION = "docs/preregistration/gardens_point.md"

#: Items 1-6 of :data:`PREREGISTRATION`, word for word (one copy, in
#: :mod:`hopslite.experiments.preregistration`; the tests compare it with the file).
PREDICTIONS = {k: GARDENS_POINT[k] for k in range(1, 7)}

#: Every row of the paper's tables and of its supplementary aggregation table.
ALL_METHODS = ("single", "dmat mean", "dmat min", "dmat max", "dmat median", "pooling", "hops")


def tables(dataset, *, descriptors=tuple(DESCRIPTORS), methods=ALL_METHODS) -> dict:
    """The multi-reference table of ``dataset`` for each descriptor available.

    Parameters
    ----------
    dataset : hopslite.data.datasets.Dataset
        Gardens Point (or any sequence dataset with at least two conditions).
    descriptors : sequence of str
        Names as for :func:`hopslite.data.corpus.dataset_descriptors`. Stored
        descriptors (``descriptors/<name>/``) are read; ``"default"``, when not stored,
        is computed from the images (cached); any other name that is not stored is
        skipped.
    methods : sequence of str
        Rows, as for :func:`~hopslite.experiments.tables.multi_reference_table`.

    Returns
    -------
    dict {descriptor: MultiReferenceTable}, in the order of ``descriptors``.
    """
    from ..data.corpus import dataset_descriptors

    stored = set(dataset.descriptor_methods())
    out = {}
    for name in descriptors:
        if name != "default" and name not in stored:
            continue
        out[name] = multi_reference_table(
            dataset_descriptors(dataset, name), dataset.tolerance, methods=list(methods)
        )
    return out


def _cells(tabs, side):
    pd = optional_import("pandas")
    return pd.concat(
        {d: paired_differences(t, against=[side]) for d, t in tabs.items()}, names=["descriptor"]
    )


def prediction_outcomes(tabs: Mapping[str, object], *, alpha: float = 0.05):
    """What came of predictions 1-6 of ``docs/preregistration/gardens_point.md``.

    Parameters
    ----------
    tabs : mapping {descriptor: MultiReferenceTable}
        The tables of :func:`tables` for both ``"default"`` and ``"hdc-delf"``, each with
        the rows dMat mean, Pooling and HOPS and the three query conditions (six cells).
    alpha : float
        Family-wise level of prediction 5 (Holm over its six McNemar tests).

    Returns
    -------
    pandas.DataFrame
        Index 1-6 (the prediction's number); columns ``"prediction"`` (its subject),
        ``"what came"`` (the measured outcome, from the printed values of the tables)
        and ``"as predicted"`` (``"yes"`` or ``"no"``).

    Raises
    ------
    ValueError
        Not exactly the two descriptors, or not six cells with the rows needed.
    """
    pd = optional_import("pandas")

    if set(tabs) != set(DESCRIPTORS):
        raise ValueError(
            f"the predictions cover the descriptors {list(DESCRIPTORS)}; got {list(tabs)}"
        )
    for name, t in tabs.items():
        missing = [r for r in ("dMat mean", "Pooling", "HOPS") if r not in t.multi_rows]
        if missing or len(t.recall.columns) != 3:
            raise ValueError(
                f"the {name} table needs the rows dMat mean, Pooling and HOPS and three "
                f"query conditions; it lacks {missing or 'query conditions'}"
            )
    single = _cells(tabs, BEST_SINGLE)
    pooling = _cells(tabs, "Pooling")
    mean = _cells(tabs, "dMat mean")
    n = len(single)

    def yes(ok):
        return "yes" if ok else "no"

    rows = {}
    geq, gt = int((single["points"] >= 0).sum()), int((single["points"] > 0).sum())
    gains = single["points"].droplevel("side")
    largest = {d: gains.loc[d].idxmax() for d in tabs}
    rows[1] = (
        "HOPS against the best single reference",
        f"HOPS >= best single in {geq} of {n} cells, strictly higher in {gt}; largest gain on "
        + ", ".join(f"{q} ({DESCRIPTORS[d]})" for d, q in largest.items()),
        yes(geq == n and gt >= 4 and all(q == "day_left" for q in largest.values())),
    )
    hp = int((pooling["points"] >= 0).sum())
    rows[2] = ("HOPS against pooling", f"HOPS >= pooling in {hp} of {n} cells", yes(hp >= 4))
    gap = mean["points"].abs()
    within = int((gap <= 3).sum())
    rows[3] = (
        "HOPS against dMat mean",
        f"within 3 points in {within} of {n} cells (largest gap {gap.max():.1f})",
        yes(within == n),
    )
    weakest = 0
    for d, t in tabs.items():
        r = t.recall.round(1)
        weakest += int(
            ((r.loc["Pooling"] < r.loc["HOPS"]) & (r.loc["Pooling"] < r.loc["dMat mean"])).sum()
        )
    rows[4] = (
        "Pooling the weakest multi-reference method",
        f"below HOPS and dMat mean in {weakest} of {n} cells",
        yes(weakest >= 4),
    )
    v = verdict(pooling, alpha=alpha, side="Pooling")
    rows[5] = (
        "Significance, HOPS against pooling",
        f"{v.significant_higher} significant in favour of HOPS, {v.significant_lower} in favour "
        f"of pooling (Holm over {v.tests} tests)",
        yes(v.significant_higher >= 1 and v.significant_lower == 0),
    )
    above = 0
    for t in tabs.values():
        above += int((t.oracle.round(1) > t.recall.loc["HOPS"].round(1)).sum())
    rows[6] = (
        "Oracle against HOPS",
        f"oracle above HOPS in {above} of {n} cells",
        yes(above >= 4),
    )
    frame = pd.DataFrame.from_dict(
        rows, orient="index", columns=["prediction", "what came", "as predicted"]
    )
    frame.index.name = "item"
    return frame
