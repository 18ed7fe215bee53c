"""Tests of hopslite.experiments.chapters.findings: the book's tables beside the paper's."""

from __future__ import annotations

import numpy as np
import pytest

from hopslite.experiments import paper
from hopslite.experiments.chapters.findings import paper_comparison, win_summary
from hopslite.experiments.tables import multi_reference_table

METHODS = ["single", "dmat mean", "pooling", "hops"]


def _railway_table(seed=0, n=60):
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((n, 32))
    d = {
        c: places + 0.9 * rng.standard_normal((n, 32))
        for c in ("spring", "summer", "fall", "winter")
    }
    return multi_reference_table(d, methods=METHODS)


def test_book_side_is_the_table_and_paper_side_is_the_papers_table():
    table = _railway_table()
    frame = paper_comparison({"railway": table})
    assert list(frame.index.get_level_values("query")) == ["spring", "summer", "fall", "winter"]
    for q in ("spring", "winter"):
        assert frame.loc[("railway", q), ("book", "HOPS")] == table.recall.loc["HOPS", q]
        assert frame.loc[("railway", q), ("book", "best single")] == table.best_single[q]
        theirs = paper.MULTI_REFERENCE["nordland"]["recall"]["NetVLAD"]
        assert frame.loc[("railway", q), ("paper", "Pooling")] == theirs["pooling"][q]
        singles = [theirs[r][q] for r in ("spring", "summer", "fall", "winter") if r != q]
        assert frame.loc[("railway", q), ("paper", "best single")] == max(singles)


def test_only_the_papers_queries_are_kept():
    rng = np.random.default_rng(1)
    places = rng.standard_normal((40, 16))
    conds = ("sunny", "overcast", "overcast2", "dusk", "night", "rain")
    d = {c: places + rng.standard_normal((40, 16)) for c in conds}
    frame = paper_comparison({"urban": multi_reference_table(d, 2, methods=METHODS)})
    assert "sunny" not in frame.index.get_level_values("query")  # RobotCar: no sunny queries
    assert len(frame) == len(paper.MULTI_REFERENCE["robotcar"]["queries"])


def test_win_summary_counts_both_sides_and_both_tie_conventions():
    frame = paper_comparison({"railway": _railway_table()})
    hops, single = frame["book"]["HOPS"], frame["book"]["best single"]
    strict = win_summary(frame)
    assert strict.loc["HOPS > best single", "book"] == f"{int((hops > single).sum())}/4"
    # the paper's NetVLAD on Nordland: HOPS beats the other multi-reference methods on
    # every query but ties none; recount from the paper's own numbers
    theirs = paper.MULTI_REFERENCE["nordland"]["recall"]["NetVLAD"]
    beats = sum(
        theirs["hops"][q] > max(theirs["pooling"][q], theirs["dmat mean"][q])
        for q in ("spring", "summer", "fall", "winter")
    )
    assert strict.loc["HOPS > other multi-reference", "paper"] == f"{beats}/4"
    frame.loc[("railway", "winter"), ("book", "HOPS")] = frame.loc[
        ("railway", "winter"), ("book", "best single")
    ]
    tie_loss, tie_win = win_summary(frame), win_summary(frame, ties="win")
    won = lambda s: int(s.split("/")[0])  # noqa: E731
    assert (
        won(tie_win.loc["HOPS > best single", "book"])
        == won(tie_loss.loc["HOPS > best single", "book"]) + 1
    )


def test_errors_name_the_problem():
    table = _railway_table()
    with pytest.raises(ValueError, match="unknown world 'moon'"):
        paper_comparison({"moon": table})
    with pytest.raises(ValueError, match="no descriptor 'ResNet'"):
        paper_comparison({"railway": table}, descriptor="ResNet")
    with pytest.raises(ValueError, match="lacks the rows"):
        paper_comparison({"railway": table.subset(["hops"])})
    with pytest.raises(ValueError, match="ties must be"):
        win_summary(paper_comparison({"railway": table}), ties="half")


def test_real_rows_have_the_books_columns_per_descriptor_and_query():
    from hopslite.experiments.chapters.findings import COMPARED_METHODS as METHODS
    from hopslite.experiments.chapters.findings import real_rows

    table = _railway_table()
    rows = real_rows({"one": table, "two": table})
    assert list(rows.columns) == list(METHODS)
    assert list(rows.index.get_level_values(0).unique()) == ["one", "two"]
    assert (
        rows.loc[("one", table.recall.columns[0]), "HOPS"]
        == table.recall.loc["HOPS", table.recall.columns[0]]
    )
    assert (rows.xs("two")["best single"] == table.best_single).all()
    with pytest.raises(ValueError, match="lacks"):
        real_rows({"x": table.subset(["hops"])})


def test_calibration_distance_is_zero_between_a_table_and_itself():
    from hopslite.experiments import paper
    from hopslite.experiments.chapters.findings import calibration_distance

    table = _railway_table()
    out = calibration_distance({"railway": table}, {"railway": table})
    row = out.loc["railway"]
    assert (
        row["between the seeds"] == 0 and row["RMSE, calibration seed"] == row["RMSE, book's seed"]
    )
    cells = {
        (r, q): table.recall.loc[r, q]
        for r in table.single_rows
        for q in table.recall.columns
        if r != q
    }
    assert (row["RMSE, book's seed"], row["cells"]) == paper.single_reference_rmse(
        cells, "nordland", "NetVLAD"
    )
    with pytest.raises(ValueError, match="calibration"):
        calibration_distance({"railway": table}, {})
