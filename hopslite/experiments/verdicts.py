"""One verdict from several paired tests: HOPS against another method over many cells.

A multi-reference table (:class:`~hopslite.experiments.tables.MultiReferenceTable`) gives,
for every query condition, HOPS and the rows it is compared with. A claim such as "HOPS
beats pooling" is decided by several such cells at once (the query conditions of one or
more tables), each with its own McNemar test; reading each test at the 5 % level would
find a "significant" difference by chance in one of every twenty cells. This module
makes the claim one verdict:

- :func:`paired_differences` lists, cell by cell, HOPS minus each compared row in
  Recall@n points *as the tables print them* (the difference of the rounded values, so
  that a reader who subtracts the two printed numbers finds the printed difference) and
  the exact McNemar test on the per-query hits;
- :func:`~hopslite.metrics.holm` (from the core) adjusts a family of p-values for the number of tests (Holm 1979: the
  step-down Bonferroni correction, which controls the chance of any false positive);
- :func:`verdict` counts, over the cells of one claim, where HOPS is higher, level and
  lower, and which differences stay significant after Holm's correction, in a
  :class:`Verdict` that words itself;
- :func:`agreement` sets the verdicts of the book's worlds and of real data beside the
  paper's own counts, one row per claim.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .._optional import optional_import
from ..maps import BEST_SINGLE
from ..metrics import holm

__all__ = [
    "paired_differences",
    "Verdict",
    "verdict",
    "verdict_table",
    "CLAIMS",
    "agreement",
    "paper_counts",
    "agreement_phrase",
    "BEST_SINGLE",
    "BEST_OTHER_MULTI",
]

#: The compared sides: :data:`BEST_SINGLE` (``hopslite.maps``, "best single") is the best
#: single reference set of each query; this one "the best of the other multi-reference methods" (per query).
BEST_OTHER_MULTI = "best other multi"


def _displayed(value: float, decimals: int) -> float:
    """The value as a table prints it with ``decimals`` digits."""
    return float(f"{value:.{decimals}f}")


def paired_differences(table, *, against: Sequence[str] | None = None, decimals: int = 1):
    """HOPS minus each compared row, per query condition, with the McNemar test.

    Parameters
    ----------
    table : MultiReferenceTable
        With a HOPS row and per-query hits (made by ``multi_reference_table``).
    against : sequence of str, optional
        The compared sides, in order: :data:`BEST_SINGLE` (the best single reference
        set of each query; a tie in recall picks the first such row),
        :data:`BEST_OTHER_MULTI` (the best other multi-reference method of each query),
        or a row of the table (``"Pooling"``, ``"dMat mean"``, a reference condition).
        Default: the best single set, then every other multi-reference row.
    decimals : int
        Digits the tables print; ``points`` is the difference of the values rounded to
        them, so that it equals the difference of the printed numbers.

    Returns
    -------
    pandas.DataFrame
        Index (query, side). Columns ``row`` (the table row compared), ``HOPS`` and
        ``other`` (Recall@n, %), ``points`` (HOPS minus other, as printed), ``only HOPS``
        and ``only other`` (the discordant query counts) and ``p`` (exact two-sided
        McNemar). A side that has no value for a query (its own condition) is left out.

    Raises
    ------
    ValueError
        No HOPS row, no per-query hits, an unknown side, or ``decimals`` < 0.
    """
    pd = optional_import("pandas")
    from ..metrics import mcnemar

    if "HOPS" not in table.multi_rows:
        raise ValueError(
            f"the table has no HOPS row; its multi-reference rows are {table.multi_rows}"
        )
    if "HOPS" not in table.hits:
        raise ValueError("the table has no per-query hits; make it with multi_reference_table")
    if isinstance(decimals, bool) or not isinstance(decimals, (int, np.integer)) or decimals < 0:
        raise ValueError(f"decimals must be an integer >= 0; got {decimals!r}")
    others = [r for r in table.multi_rows if r != "HOPS"]
    if against is None:
        against = ([BEST_SINGLE] if table.single_rows else []) + others
    if isinstance(against, str):
        against = [against]
    known = [BEST_SINGLE, BEST_OTHER_MULTI, *table.recall.index]
    unknown = [a for a in against if a not in known or a == "HOPS"]
    if unknown:
        raise ValueError(
            f"against names unknown side(s) {unknown}; choose from "
            f"{[k for k in known if k != 'HOPS']}"
        )
    records, index = [], []
    for q in table.recall.columns:
        hops = table.hits["HOPS"].get(q)
        for side in against:
            rows = {BEST_SINGLE: table.single_rows, BEST_OTHER_MULTI: others}.get(side, [side])
            values = table.recall.loc[rows, q].dropna()
            if hops is None or values.empty:
                continue
            row = values.idxmax()
            (only_hops, only_other), p = mcnemar(hops, table.hits[row][q])
            h, o = float(table.recall.loc["HOPS", q]), float(values[row])
            records.append(
                {
                    "row": row,
                    "HOPS": h,
                    "other": o,
                    "points": _displayed(h, decimals) - _displayed(o, decimals),
                    "only HOPS": only_hops,
                    "only other": only_other,
                    "p": p,
                }
            )
            index.append((q, side))
    frame = pd.DataFrame.from_records(
        records, columns=["row", "HOPS", "other", "points", "only HOPS", "only other", "p"]
    )
    frame.index = pd.MultiIndex.from_tuples(index, names=["query", "side"])
    frame["points"] = frame["points"].round(decimals)
    return frame


@dataclass(frozen=True)
class Verdict:
    """HOPS against one compared side over the cells of one claim.

    Made by :func:`verdict`. ``higher``, ``level`` and ``lower`` count the cells by the
    printed difference; ``significant_higher`` and ``significant_lower`` those whose
    McNemar p-value, adjusted by Holm over the ``tests`` of the claim, is below
    ``alpha`` (None when the cells carry no test, as the paper's do).
    """

    side: str
    cells: int
    higher: int
    level: int
    lower: int
    significant_higher: int | None
    significant_lower: int | None
    tests: int
    alpha: float

    @property
    def direction(self) -> str:
        """``"ahead"`` (higher in more than half the cells), ``"behind"`` (lower in more
        than half) or ``"split"``: what a win count says, significance aside."""
        if self.higher * 2 > self.cells:
            return "ahead"
        if self.lower * 2 > self.cells:
            return "behind"
        return "split"

    @property
    def word(self) -> str:
        """The verdict in words, significance first.

        ``"significantly ahead"`` (some significant wins, no significant loss),
        ``"significantly behind"``, ``"mixed"`` (significant both ways), or
        ``"no significant difference"``; for cells without tests, the
        :attr:`direction` with ``" (untested)"``.
        """
        if self.significant_higher is None:
            return f"{self.direction} (untested)"
        up, down = self.significant_higher > 0, self.significant_lower > 0
        if up and down:
            return "mixed"
        if up:
            return "significantly ahead"
        if down:
            return "significantly behind"
        return "no significant difference"

    def summary(self) -> str:
        """One short phrase: ``"higher in 3 of 6, lower in 2, none significant"``.

        The significant count is after Holm's correction over the :attr:`tests`; cells
        without tests give only the first part.
        """
        text = f"higher in {self.higher} of {self.cells}, lower in {self.lower}"
        if self.significant_higher is None:
            return text
        sig = self.significant_higher + self.significant_lower
        return text + f", {'none' if sig == 0 else sig} significant"


def verdict(differences, *, alpha: float = 0.05, side: str | None = None) -> Verdict:
    """The verdict of one claim from the cells that decide it.

    Parameters
    ----------
    differences : pandas.DataFrame
        Rows of :func:`paired_differences` (columns ``points`` and ``p``), one per cell
        of the claim; rows from several tables may be concatenated. Holm's correction
        runs over all of them: they are one family. ``p`` may be NaN throughout (cells
        without per-query hits, such as the paper's): the verdict is then untested.
    alpha : float
        Family-wise significance level, in (0, 1).
    side : str, optional
        Name of the compared side for the verdict (default: the index level ``side``
        when it has one value, else ``"other"``).

    Returns
    -------
    Verdict

    Examples
    --------
    >>> import pandas as pd
    >>> cells = pd.DataFrame({"points": [4.0, 0.0, -1.5], "p": [0.001, 1.0, 0.4]})
    >>> v = verdict(cells, side="pooling")
    >>> (v.higher, v.level, v.lower, v.significant_higher, v.word)
    (1, 1, 1, 1, 'significantly ahead')
    """
    if not (isinstance(alpha, (int, float)) and 0 < alpha < 1):
        raise ValueError(f"alpha must be a number in (0, 1); got {alpha!r}")
    if "points" not in differences or "p" not in differences:
        raise ValueError(
            "differences must have the columns 'points' and 'p' (see paired_differences)"
        )
    if len(differences) == 0:
        raise ValueError("differences is empty: a verdict needs at least one cell")
    if side is None:
        names = (
            differences.index.get_level_values("side").unique()
            if "side" in (differences.index.names or [])
            else []
        )
        side = str(names[0]) if len(names) == 1 else "other"
    points = differences["points"].to_numpy(dtype=float)
    p = differences["p"].to_numpy(dtype=float)
    tested = not np.isnan(p).all()
    sig_up = sig_down = None
    tests = 0
    if tested:
        adjusted = holm(p)
        significant = adjusted < alpha
        tests = int((~np.isnan(p)).sum())
        sig_up = int((significant & (points > 0)).sum())
        sig_down = int((significant & (points < 0)).sum())
    return Verdict(
        side=side,
        cells=len(points),
        higher=int((points > 0).sum()),
        level=int((points == 0).sum()),
        lower=int((points < 0).sum()),
        significant_higher=sig_up,
        significant_lower=sig_down,
        tests=tests,
        alpha=float(alpha),
    )


def verdict_table(differences, *, by: str | None = None, alpha: float = 0.05):
    """Counts and significance of HOPS against each side, one family per side.

    Parameters
    ----------
    differences : pandas.DataFrame
        Rows of :func:`paired_differences` (index level ``side``), possibly from several
        tables concatenated under further index levels (``"world"``, ``"descriptor"``).
    by : str, optional
        An index level to count by (e.g. ``"world"``). Holm's correction still runs over
        every row of a side, the claim's whole family; only the counting is split.
    alpha : float
        Family-wise significance level.

    Returns
    -------
    pandas.DataFrame
        One row per side (or per (``by``, side)); columns ``"cells"``, ``"higher"``,
        ``"higher or level"`` (the paper's convention, ties as wins), ``"lower"``,
        ``"significant higher"``, ``"significant lower"``, and, without ``by``,
        ``"verdict"`` (:attr:`Verdict.word`).
    """
    pd = optional_import("pandas")

    if not (isinstance(alpha, (int, float)) and 0 < alpha < 1):
        raise ValueError(f"alpha must be a number in (0, 1); got {alpha!r}")
    names = list(differences.index.names)
    if "side" not in names:
        raise ValueError("differences must have an index level 'side' (see paired_differences)")
    if by is not None and by not in names:
        raise ValueError(f"by must be an index level of differences {names}; got {by!r}")
    frame = differences.copy()
    sides = frame.index.get_level_values("side")
    frame["adjusted"] = np.nan
    for side in sides.unique():
        mask = np.asarray(sides == side)
        frame.loc[mask, "adjusted"] = holm(frame.loc[mask, "p"].to_numpy(dtype=float))
    keys = ["side"] if by is None else [by, "side"]
    records = {}
    for key, group in frame.groupby(level=keys, sort=False):
        pts, sig = group["points"], group["adjusted"] < alpha
        rec = {
            "cells": len(group),
            "higher": int((pts > 0).sum()),
            "higher or level": int((pts >= 0).sum()),
            "lower": int((pts < 0).sum()),
            "significant higher": int((sig & (pts > 0)).sum()),
            "significant lower": int((sig & (pts < 0)).sum()),
        }
        if by is None:
            rec["verdict"] = verdict(group, alpha=alpha).word
        records[key[0] if by is None and isinstance(key, tuple) else key] = rec
    out = pd.DataFrame.from_dict(records, orient="index")
    if by is not None:
        out.index = pd.MultiIndex.from_tuples(out.index, names=keys)
    else:
        out.index.name = "side"
    return out


#: The two claims of the paper's captions: label -> the compared side.
CLAIMS = {
    "HOPS above the best single reference set": BEST_SINGLE,
    "HOPS above the other multi-reference methods": BEST_OTHER_MULTI,
}


def paper_counts(side: str, descriptors: Sequence[str] | None = None):
    """The paper's cells for one claim, as :func:`verdict` reads them (no tests).

    Every query condition of the paper's Tables 1-3 for each descriptor (default: all
    six), HOPS minus the best single set or the best of dMat mean and pooling, from the
    paper's printed values (``hopslite.experiments.paper``).
    """
    pd = optional_import("pandas")
    from . import paper
    from .wins import paper_table

    if side not in (BEST_SINGLE, BEST_OTHER_MULTI):
        raise ValueError(f"side must be {BEST_SINGLE!r} or {BEST_OTHER_MULTI!r}; got {side!r}")
    points = []
    for dataset, spec in paper.MULTI_REFERENCE.items():
        for descriptor in descriptors or list(spec["recall"]):
            t = paper_table(dataset, descriptor)
            other = (
                t.best_single
                if side == BEST_SINGLE
                else t.recall.loc[[r for r in t.multi_rows if r != "HOPS"]].max(axis=0)
            )
            diff = (t.recall.loc["HOPS"] - other).dropna().round(1)
            points.extend(diff.tolist())
    return pd.DataFrame({"points": points, "p": np.nan})


def agreement(worlds: Sequence, real: Mapping[str, object] | None = None, *, alpha: float = 0.05):
    """The book's verdicts beside the paper's, one row per claim of :data:`CLAIMS`.

    Parameters
    ----------
    worlds : sequence of MultiReferenceTable
        The book's world tables (rows single sets, dMat mean, Pooling, HOPS).
    real : mapping {label: MultiReferenceTable}, optional
        Tables of real data (e.g. Gardens Point per descriptor); empty or None when no
        real data is installed.
    alpha : float
        Family-wise level of the tests (Holm within each column and claim).

    Returns
    -------
    pandas.DataFrame
        Index: the claims. Columns ``"paper"`` (its strict counts over its 90 cells),
        ``"worlds"``, ``"real data"`` (``"not installed"`` without it) and
        ``"agrees with the paper"``. The single-reference claim is decided by the
        worlds and the real data together; the multi-reference claim by the real data
        alone, because the worlds were fitted on single-reference results, which a
        per-set rescaling of the scores leaves unchanged while it moves pooling and
        the other multi-reference methods (``"needs real data"`` without it).
        Agreement: ``"yes"`` when the directions (:attr:`Verdict.direction`) match,
        ``"no"`` when they are opposite, ``"partly"`` when one side is split or the
        deciding columns differ.
    """
    pd = optional_import("pandas")

    real = dict(real or {})
    rows = {}
    for claim, side in CLAIMS.items():
        theirs = verdict(paper_counts(side), alpha=alpha, side=side)
        ours = verdict(
            pd.concat([paired_differences(t, against=[side]) for t in worlds]),
            alpha=alpha,
            side=side,
        )
        measured = None
        if real:
            measured = verdict(
                pd.concat([paired_differences(t, against=[side]) for t in real.values()]),
                alpha=alpha,
                side=side,
            )
        deciding = [
            v for v in ((ours, measured) if side == BEST_SINGLE else (measured,)) if v is not None
        ]
        if not deciding:
            agree = "needs real data"
        else:
            directions = {v.direction for v in deciding}
            if directions == {theirs.direction}:
                agree = "yes"
            elif (
                directions <= {"ahead", "behind"}
                and theirs.direction in ("ahead", "behind")
                and theirs.direction not in directions
            ):
                agree = "no"
            else:
                agree = "partly"
        rows[claim] = {
            "paper": f"{theirs.higher} of {theirs.cells}",
            "worlds": f"{ours.higher} of {ours.cells} ({ours.word})",
            "real data": "not installed"
            if measured is None
            else f"{measured.higher} of {measured.cells} ({measured.word})",
            "agrees with the paper": agree,
        }
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "claim"
    return frame


#: What an entry of the ``"agrees with the paper"`` column of :func:`agreement` says.
_AGREES = {"yes": "agrees with", "no": "disagrees with", "partly": "partly agrees with"}


def agreement_phrase(value: str, where: str = "") -> str:
    """An entry of :func:`agreement`'s last column as words for a sentence.

    Examples
    --------
    >>> agreement_phrase("partly", where="on Gardens Point")
    'on Gardens Point the book partly agrees with the paper'
    >>> agreement_phrase("needs real data")
    'no real dataset with three or more conditions is installed in this build'
    """
    if value == "needs real data":
        return "no real dataset with three or more conditions is installed in this build"
    if value not in _AGREES:
        raise ValueError(f"value must be one of {[*_AGREES, 'needs real data']}; got {value!r}")
    return f"{where} the book {_AGREES[value]} the paper".strip()
