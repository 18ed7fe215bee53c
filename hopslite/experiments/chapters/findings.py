"""The book's multi-reference results beside the paper's, query condition by query condition.

:func:`paper_comparison` lines up, for every query condition the paper reports, the
Recall@1 of the best single reference set, distance-matrix averaging, pooling and HOPS
measured by the book (on a procedural world) with the paper's values for one of its
descriptors (on the real data set the world stands for); :func:`win_summary` counts,
on both sides, where HOPS beats the best single set and the other multi-reference
methods; :func:`real_rows` gives the same columns for tables of real data (Gardens Point),
and :func:`calibration_distance` says how far the worlds' single-reference matrices are
from the paper's, on the seed they were fitted on and on the book's.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..._optional import optional_import
from .. import paper

__all__ = [
    "WORLD_DATASET",
    "COMPARED_METHODS",
    "paper_comparison",
    "win_summary",
    "real_rows",
    "calibration_distance",
]

#: The paper's data set each procedural world stands for.
WORLD_DATASET = {"urban": "robotcar", "railway": "nordland", "forest": "sfu"}

#: Columns compared, as (label in a MultiReferenceTable, key in ``paper.MULTI_REFERENCE``).
COMPARED_METHODS = {
    "best single": None,
    "dMat mean": "dmat mean",
    "Pooling": "pooling",
    "HOPS": "hops",
}


def paper_comparison(tables: Mapping[str, object], descriptor: str = "NetVLAD"):
    """Book and paper Recall@1 side by side, one row per (world, query condition).

    Parameters
    ----------
    tables : mapping {world: MultiReferenceTable}
        Tables of :func:`hopslite.experiments.tables.multi_reference_table` for some of
        ``"urban"``, ``"railway"``, ``"forest"``, with the rows ``"dMat mean"``,
        ``"Pooling"`` and ``"HOPS"`` and at least one single reference set. Only the
        query conditions the paper's table has are kept.
    descriptor : str
        The paper's descriptor to compare with (a key of
        ``paper.MULTI_REFERENCE[dataset]["recall"]``).

    Returns
    -------
    pandas.DataFrame
        Index (world, query); columns a MultiIndex (source, method) with source
        ``"book"`` or ``"paper"`` and method one of :data:`COMPARED_METHODS`; percentages. The
        paper's best single is the maximum of its single-reference rows for that query
        (the reference sets the paper lists; the query's own condition excluded).

    Raises
    ------
    ValueError
        An unknown world, a table without the compared rows, an unknown descriptor,
        or no query condition in common with the paper.
    """
    pd = optional_import("pandas")

    rows, index = [], []
    for world, table in tables.items():
        if world not in WORLD_DATASET:
            raise ValueError(f"unknown world {world!r}; expected one of {sorted(WORLD_DATASET)}")
        spec = paper.MULTI_REFERENCE[WORLD_DATASET[world]]
        if descriptor not in spec["recall"]:
            raise ValueError(
                f"the paper's {spec['table']} has no descriptor {descriptor!r}; "
                f"it has {list(spec['recall'])}"
            )
        theirs = spec["recall"][descriptor]
        missing = [m for m in COMPARED_METHODS if m != "best single" and m not in table.multi_rows]
        if missing or not table.single_rows:
            raise ValueError(
                f"the {world} table lacks the rows {missing or ['(single reference sets)']}"
            )
        singles = [r for r in theirs if r not in COMPARED_METHODS.values()]
        queries = [q for q in table.recall.columns if q in spec["queries"]]
        if not queries:
            raise ValueError(
                f"the {world} table has no query condition of the paper's "
                f"{spec['table']} ({spec['queries']})"
            )
        best = table.best_single
        for q in queries:
            book = [float(best[q])] + [
                float(table.recall.loc[m, q]) for m in COMPARED_METHODS if m != "best single"
            ]
            ref = [
                max(
                    theirs[s][q]
                    for s in singles
                    if s != q and np.isfinite(theirs[s].get(q, np.nan))
                )
            ]
            ref += [float(theirs[key][q]) for key in COMPARED_METHODS.values() if key is not None]
            rows.append(book + ref)
            index.append((world, q))
    columns = pd.MultiIndex.from_product(
        [["book", "paper"], list(COMPARED_METHODS)], names=["source", "method"]
    )
    return pd.DataFrame(
        rows, index=pd.MultiIndex.from_tuples(index, names=["world", "query"]), columns=columns
    )


def win_summary(comparison, *, ties: str = "loss"):
    """Win counts of HOPS on both sides of :func:`paper_comparison`.

    Parameters
    ----------
    comparison : DataFrame of :func:`paper_comparison`
    ties : {"loss", "win"}
        A tie counts as a loss (strictly better, the book's default) or as a win (the
        paper's captions).

    Returns
    -------
    pandas.DataFrame
        Index ``"HOPS > best single"``, ``"HOPS > other multi-reference"``; columns
        ``"book"``, ``"paper"``; values ``"wins/cases"`` strings.
    """
    pd = optional_import("pandas")

    if ties not in ("loss", "win"):
        raise ValueError(f"ties must be 'loss' or 'win'; got {ties!r}")
    out = {}
    for source in ("book", "paper"):
        side = comparison[source]
        hops = side["HOPS"].to_numpy()
        others = side[["dMat mean", "Pooling"]].max(axis=1).to_numpy()
        single = side["best single"].to_numpy()
        beats = (lambda a, b: a >= b) if ties == "win" else (lambda a, b: a > b)
        n = len(side)
        out[source] = [
            f"{int(beats(hops, single).sum())}/{n}",
            f"{int(beats(hops, others).sum())}/{n}",
        ]
    return pd.DataFrame(out, index=["HOPS > best single", "HOPS > other multi-reference"])


def real_rows(tables: Mapping[str, object]):
    """The columns of :func:`paper_comparison`'s ``"book"`` side for tables of real data.

    Parameters
    ----------
    tables : mapping {label: MultiReferenceTable}
        E.g. Gardens Point per descriptor, with the rows dMat mean, Pooling and HOPS and
        at least one single reference set.

    Returns
    -------
    pandas.DataFrame
        Index (label, query); columns :data:`COMPARED_METHODS` (Recall@1, %).
    """
    pd = optional_import("pandas")

    rows, index = [], []
    for label, table in tables.items():
        missing = [m for m in COMPARED_METHODS if m != "best single" and m not in table.multi_rows]
        if missing or not table.single_rows:
            raise ValueError(
                f"the {label} table lacks the rows {missing or ['(single reference sets)']}"
            )
        for q in table.recall.columns:
            rows.append(
                [float(table.best_single[q])]
                + [float(table.recall.loc[m, q]) for m in COMPARED_METHODS if m != "best single"]
            )
            index.append((label, q))
    return pd.DataFrame(
        rows,
        index=pd.MultiIndex.from_tuples(index, names=["descriptor", "query"]),
        columns=list(COMPARED_METHODS),
    )


def _single_cells(table) -> dict:
    return {
        (r, q): float(table.recall.loc[r, q])
        for r in table.single_rows
        for q in table.recall.columns
        if r != q
    }


def calibration_distance(
    tables: Mapping[str, object], calibration: Mapping[str, object], descriptor: str = "NetVLAD"
):
    """How far each world's single-reference Recall@1 is from the paper's, on two seeds.

    Parameters
    ----------
    tables : mapping {world: MultiReferenceTable}
        The book's tables (seed 0), with single reference rows.
    calibration : mapping {world: MultiReferenceTable}
        The same worlds on the seed their settings were fitted on (single rows suffice).
    descriptor : str
        The paper's descriptor the worlds were fitted to.

    Returns
    -------
    pandas.DataFrame
        Index: the worlds. Columns ``"paper's data set"``, ``"cells"`` (the paper's
        single-reference cells compared), ``"RMSE, calibration seed"``, ``"RMSE, book's
        seed"`` (points of Recall@1) and ``"between the seeds"`` (the RMSE between the two
        seeds' matrices on those cells: how much the same settings move with the seed).
    """
    pd = optional_import("pandas")

    records = {}
    for world, table in tables.items():
        if world not in calibration:
            raise ValueError(f"calibration has no table for the world {world!r}")
        dataset = WORLD_DATASET[world]
        book, fitted = _single_cells(table), _single_cells(calibration[world])
        book_rmse, cells = paper.single_reference_rmse(book, dataset, descriptor)
        fit_rmse, _ = paper.single_reference_rmse(fitted, dataset, descriptor)
        refs, queries, theirs = paper.single_reference_matrix(dataset, descriptor)
        shared = [
            k
            for k in fitted
            if k in book
            and k[0] in refs
            and k[1] in queries
            and np.isfinite(theirs[refs.index(k[0]), queries.index(k[1])])
        ]
        spread = float(np.sqrt(np.mean([(fitted[k] - book[k]) ** 2 for k in shared])))
        records[world] = {
            "paper's data set": paper.MULTI_REFERENCE[dataset]["table"] + f" ({dataset})",
            "cells": cells,
            "RMSE, calibration seed": fit_rmse,
            "RMSE, book's seed": book_rmse,
            "between the seeds": spread,
        }
    out = pd.DataFrame.from_dict(records, orient="index")
    out.index.name = "world"
    return out
