"""The findings of the fusion chapter follow from the tables they read."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

chapter = hl.chapters.hops_fusion


def test_error_findings_picture_shares_and_cosines():
    summary = pd.DataFrame(
        {"near (%)": [4.0, 1.0, 7.0, 2.0]},
        index=pd.MultiIndex.from_tuples(
            [
                ("dusk", "best single (rain)"),
                ("dusk", "HOPS"),
                ("night", "best single (a)"),
                ("night", "HOPS"),
            ]
        ),
    )
    moves = pd.DataFrame({"far -> exact": [5.0, 3.0], "near -> exact": [1.0, 2.0]})
    x = np.eye(4)[[0, 0, 1, 1]]  # two equal neighbours, then two others
    f = chapter.error_findings(summary, moves, [x], offset=2)
    assert f["errors_picture"].startswith("fixes large errors")
    assert (f["far_fixed_max"], f["near_fixed_max"], f["near_share_max"]) == (5.0, 2.0, 7.0)
    assert f["neighbour_cos"] == pytest.approx(2 / 3) and f["far_cos"] == 0.0
    moves["near -> exact"] = [9.0, 0.0]
    assert chapter.error_findings(summary, moves, [x])["errors_picture"].startswith("tightens")


def test_decision_findings_names_the_worlds_that_flip():
    decided = {
        "pooling": {"low": 3, "high": 9, "book": 5, "flips": ["urban", "forest"]},
        "dmat mean": {"low": 4, "high": 4, "book": 4, "flips": []},
        "best single": {"low": 10, "high": 12, "book": 12, "flips": []},
        "cases": 14,
    }
    f = hl.report.hops_fusion.decision_findings(decided, 0.2)
    assert f["var_pool"] == "3 to 9" and f["var_dmat"] == "4" and f["var_pool_book"] == 5
    assert (
        f["decide_pool"] == "no: equally good fits give a majority either way on urban and forest"
    )
    assert f["decide_single"].startswith("yes")
    assert (f["var_cases"], f["var_size"]) == (14, 0.2)
    assert list(f)[:3] == ["var_pool", "var_pool_book", "decide_pool"]


class _Table:
    def __init__(self, recall=None, wins=None):
        self.recall, self._wins = recall, wins

    def win_counts(self, ties):
        return self._wins[ties]


def test_gardens_point_sentence_counts_cells_over_both_descriptors():
    rows = ["HOPS", "Pooling", "dMat mean"]
    a = _Table(pd.DataFrame({"q1": [50.0, 40.0, 50.0], "q2": [30.0, 35.0, 20.0]}, index=rows))
    b = _Table(pd.DataFrame({"q1": [60.0, 50.0, 70.0], "q2": [30.0, 20.0, 10.0]}, index=rows))
    s = chapter.gardens_point_sentence({"default": a, "hdc-delf": b})
    assert "above pooling in 3 of 4 cells and above distance-matrix averaging in 2." in s


def test_win_totals_and_majorities():
    def table(single, other):
        return _Table(wins={"win": {"hops_vs_best_single": single, "hops_vs_other_multi": other}})

    paper = {"a": [table((5, 6), (4, 6)), table((6, 6), (5, 6))]}
    book = [table((2, 6), (4, 6))]
    assert chapter.win_total(paper["a"], "hops_vs_best_single", "win") == (11, 12)
    f = chapter.paper_count_findings(paper, book)
    assert (f["paper_single"], f["book_single"]) == ("11/12", "2/6")
    assert f["direction_single"] == "the majorities disagree"
    assert f["direction_other"] == "the majorities agree"


def test_near_duplicate_findings():
    d = pd.DataFrame(
        {
            "all: HOPS - best other": [-1.0, 2.0, -0.5, -3.0],
            "without: HOPS - best other": [1.0, 2.0, 0.5, -3.0],
            "without: p (Holm)": [0.01, 0.2, 0.5, 0.01],
        }
    )
    f = chapter.near_duplicate_findings(d, alpha=0.05)
    assert (f["dup_before"], f["dup_after"], f["dup_significant"]) == ("1/4", "3/4", 1)
    assert f["dup_verdict"] == "supports the near-duplicate explanation"
    d["without: p (Holm)"] = 0.5
    assert chapter.near_duplicate_findings(d)["dup_verdict"].startswith("does not establish")
