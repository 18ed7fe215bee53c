"""hopslite.experiments.verdicts: Holm's correction, printed differences, one verdict per claim."""

import numpy as np
import pandas as pd
import pytest

from hopslite.experiments import paper
from hopslite.experiments.tables import multi_reference_table
from hopslite.experiments.verdicts import (
    BEST_OTHER_MULTI,
    BEST_SINGLE,
    CLAIMS,
    Verdict,
    agreement,
    agreement_phrase,
    paired_differences,
    paper_counts,
    verdict,
    verdict_table,
)
from hopslite.experiments.wins import paper_table
from hopslite.metrics import holm, mcnemar


def _holm_by_definition(p):
    m = len(p)
    order = np.argsort(p, kind="stable")
    out = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


@pytest.mark.parametrize("seed", range(5))
def test_holm_matches_its_definition_and_never_lowers_a_p_value(seed):
    p = np.random.default_rng(seed).uniform(0, 0.2, size=9)
    adjusted = holm(p)
    np.testing.assert_allclose(adjusted, _holm_by_definition(p))
    assert (adjusted >= p).all() and (adjusted <= 1).all()
    # order is kept: a smaller p never gets a larger adjusted value
    order = np.argsort(p)
    assert (np.diff(adjusted[order]) >= 0).all()


def test_holm_of_one_test_is_the_test_and_nan_is_no_test():
    assert holm([0.03]).tolist() == [0.03]
    out = holm([0.01, np.nan, 0.04])
    assert np.isnan(out[1]) and out[0] == pytest.approx(0.02) and out[2] == pytest.approx(0.04)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        holm([0.5, 1.5])


def _table(seed=0, m=120, noise=(0.9, 1.0, 1.6)):
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((m, 16))
    d = {c: places + s * rng.standard_normal((m, 16)) for c, s in zip("abc", noise)}
    return multi_reference_table(d, methods=["single", "dmat mean", "pooling", "hops"])


def test_paired_differences_are_the_printed_differences_and_mcnemar_of_the_hits():
    t = _table()
    diffs = paired_differences(t)
    assert list(diffs.index.get_level_values("side").unique()) == [
        BEST_SINGLE,
        "dMat mean",
        "Pooling",
    ]
    for (q, side), row in diffs.iterrows():
        printed = float(f"{t.recall.loc['HOPS', q]:.1f}") - float(
            f"{t.recall.loc[row['row'], q]:.1f}"
        )
        assert row["points"] == pytest.approx(printed)
        (b, c), p = mcnemar(t.hits["HOPS"][q], t.hits[row["row"]][q])
        assert (row["only HOPS"], row["only other"], row["p"]) == (b, c, p)
    best = diffs.xs(BEST_SINGLE, level="side")
    assert (best["other"] == t.best_single[best.index]).all()
    other = paired_differences(t, against=[BEST_OTHER_MULTI]).droplevel("side")
    assert (other["other"] == t.recall.loc[["dMat mean", "Pooling"]].max()[other.index]).all()


def test_a_printed_difference_can_differ_from_the_unrounded_one():
    # 53.247 - 34.286 = 18.96 prints as 19.0, but the table prints 53.2 and 34.3
    t = _table()
    t.recall.loc["HOPS", "a"], t.recall.loc["Pooling", "a"] = 53.247, 34.286
    row = paired_differences(t, against=["Pooling"]).loc[("a", "Pooling")]
    assert row["points"] == pytest.approx(18.9)


def test_paired_differences_errors():
    t = _table()
    with pytest.raises(ValueError, match="unknown side"):
        paired_differences(t, against=["nope"])
    with pytest.raises(ValueError, match="no HOPS row"):
        paired_differences(t.subset(["pooling"]))
    with pytest.raises(ValueError, match="per-query hits"):
        paired_differences(paper_table("nordland", "SALAD"))
    with pytest.raises(ValueError, match="decimals"):
        paired_differences(t, decimals=-1)


def test_verdict_counts_and_corrects_over_the_whole_family():
    cells = pd.DataFrame({"points": [4.0, 3.0, -1.0, 0.0], "p": [0.01, 0.02, 0.5, 1.0]})
    v = verdict(cells, side="pooling")
    assert (v.higher, v.level, v.lower, v.cells, v.tests) == (2, 1, 1, 4, 4)
    # uncorrected both would be significant; Holm: 0.04 and 0.06
    assert (v.significant_higher, v.significant_lower) == (1, 0)
    assert v.word == "significantly ahead" and v.direction == "split"
    assert v.summary() == "higher in 2 of 4, lower in 1, 1 significant"
    assert (
        verdict(cells.assign(p=1.0)).summary() == "higher in 2 of 4, lower in 1, none significant"
    )
    assert verdict(cells.assign(points=-cells["points"])).word == "significantly behind"
    mixed = pd.DataFrame({"points": [5.0, -5.0], "p": [0.001, 0.001]})
    assert verdict(mixed).word == "mixed"
    assert verdict(cells.assign(p=1.0)).word == "no significant difference"


def test_verdict_without_tests_is_a_direction():
    v = verdict(pd.DataFrame({"points": [1.0, 2.0, -1.0], "p": np.nan}))
    assert v.significant_higher is None and v.word == "ahead (untested)"
    assert v.summary() == "higher in 2 of 3, lower in 1"
    with pytest.raises(ValueError, match="empty"):
        verdict(pd.DataFrame({"points": [], "p": []}))
    with pytest.raises(ValueError, match="alpha"):
        verdict(pd.DataFrame({"points": [1.0], "p": [0.1]}), alpha=1.5)


def test_paper_counts_are_the_papers_strict_wins():
    single, other = paper_counts(BEST_SINGLE), paper_counts(BEST_OTHER_MULTI)
    assert len(single) == len(other) == 90
    strict = [
        sum(
            paper_table(d, x).win_counts("loss")[k][0]
            for d, spec in paper.MULTI_REFERENCE.items()
            for x in spec["recall"]
        )
        for k in ("hops_vs_best_single", "hops_vs_other_multi")
    ]
    assert [int((single["points"] > 0).sum()), int((other["points"] > 0).sum())] == strict
    ties = [int((c["points"] >= 0).sum()) for c in (single, other)]
    totals = [sum(int(w[i].split("/")[0]) for w in paper.WIN_COUNTS.values()) for i in (0, 1)]
    assert ties == totals  # the captions' counts (ties as wins): 87/90 and 69/90


def test_agreement_decides_the_multi_reference_claim_on_real_data_only():
    worlds = [_table(s) for s in range(2)]
    without = agreement(worlds)
    assert list(without.index) == list(CLAIMS)
    assert (
        without.loc["HOPS above the other multi-reference methods", "agrees with the paper"]
        == "needs real data"
    )
    assert (without["real data"] == "not installed").all()
    with_real = agreement(worlds, {"real": _table(7)})
    assert with_real.loc[
        "HOPS above the other multi-reference methods", "agrees with the paper"
    ] in ("yes", "no", "partly")
    v = verdict(paired_differences(_table(7), against=[BEST_OTHER_MULTI]))
    assert (
        with_real.loc["HOPS above the other multi-reference methods", "real data"]
        == f"{v.higher} of {v.cells} ({v.word})"
    )


def test_verdict_is_frozen():
    v = Verdict("x", 1, 1, 0, 0, 0, 0, 1, 0.05)
    with pytest.raises(AttributeError):
        v.higher = 2


def test_verdict_table_corrects_over_each_sides_family_and_counts_by_group():
    tables = {"w1": _table(0), "w2": _table(1)}
    diffs = pd.concat(
        {w: paired_differences(t, against=[BEST_SINGLE, "Pooling"]) for w, t in tables.items()},
        names=["world"],
    )
    whole = verdict_table(diffs)
    assert list(whole.index) == [BEST_SINGLE, "Pooling"]
    for side in whole.index:
        cells = diffs.xs(side, level="side")
        v = verdict(cells)
        assert whole.loc[side, "verdict"] == v.word
        assert (whole.loc[side, "higher"], whole.loc[side, "significant higher"]) == (
            v.higher,
            v.significant_higher,
        )
        assert whole.loc[side, "higher or level"] == v.higher + v.level
    split = verdict_table(diffs, by="world")
    assert list(split.index) == [(w, s) for w in tables for s in (BEST_SINGLE, "Pooling")]
    assert "verdict" not in split
    # counting by world splits the same family: the significant counts add up
    for column in ("cells", "higher", "significant higher", "significant lower"):
        assert split[column].groupby(level="side").sum().to_dict() == whole[column].to_dict()
    with pytest.raises(ValueError, match="index level"):
        verdict_table(diffs, by="nope")


def test_agreement_phrase_words_every_value_of_the_column():
    assert agreement_phrase("yes") == "the book agrees with the paper"
    assert (
        agreement_phrase("no", where="on Gardens Point")
        == "on Gardens Point the book disagrees with the paper"
    )
    assert "not" not in agreement_phrase("partly") and "installed" in agreement_phrase(
        "needs real data"
    )
    with pytest.raises(ValueError, match="one of"):
        agreement_phrase("maybe")
