import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.experiments.chapters import synthetic as copies
from hopslite.experiments.tables import MultiReferenceTable


def _world(m=80, d=16, seed=0):
    """An original traverse, two noisy copies of it, an unrelated real traverse, two query sets."""
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((m, d)).astype(np.float32)
    original = places + 0.9 * rng.standard_normal((m, d)).astype(np.float32)
    refs = {
        "orig": original,
        "copy1": original + 0.5 * rng.standard_normal((m, d)).astype(np.float32),
        "copy2": original + 0.5 * rng.standard_normal((m, d)).astype(np.float32),
    }
    queries = {
        q: places + 0.9 * rng.standard_normal((m, d)).astype(np.float32) for q in ("qa", "qb")
    }
    real = places + 0.9 * rng.standard_normal((m, d)).astype(np.float32)
    return refs, queries, real


def test_fusion_subsets_full_subset_is_the_tables_hops_row():
    refs, queries, _ = _world()
    frame = copies.fusion_subsets(refs, queries, 1, original="orig")
    assert len(frame) == 2 * 4  # every subset of the 2 copies, per query
    table = hl.multi_reference_table(
        {**refs, **queries},
        1,
        queries=list(queries),
        references=list(refs),
        methods=("single", "hops"),
    )
    full = frame[frame.k == 2].set_index("query")
    for q in queries:
        assert full.loc[q, "hops"] == pytest.approx(table.recall.loc["HOPS", q])
        assert full.loc[q, "best single"] == pytest.approx(table.best_single[q])
        alone = frame[(frame["query"] == q) & (frame.k == 0)].iloc[0]
        assert alone["copies"] == "" and alone["hops"] == pytest.approx(
            table.recall.loc["orig", q]
        )
        one = frame[(frame["query"] == q) & (frame["copies"] == "copy1")].iloc[0]
        assert one["best single"] == pytest.approx(table.recall.loc[["orig", "copy1"], q].max())
        assert one["best set"] in ("orig", "copy1")


def test_fusion_of_exact_copies_changes_nothing():
    refs, queries, _ = _world()
    same = {"orig": refs["orig"], "twin": refs["orig"].copy(), "triplet": 2 * refs["orig"]}
    frame = copies.fusion_subsets(same, queries, 0, original="orig")
    assert np.allclose(
        frame["hops"], frame["original"]
    )  # a bundle of one direction is that direction


def test_fusion_subsets_bad_input():
    refs, queries, _ = _world()
    with pytest.raises(ValueError, match="original='nope'"):
        copies.fusion_subsets(refs, queries, original="nope")
    with pytest.raises(ValueError, match="both a query and a reference"):
        copies.fusion_subsets(refs, {"copy1": queries["qa"]}, original="orig")
    with pytest.raises(ValueError, match="shape"):
        copies.fusion_subsets(refs, {"qa": queries["qa"][:10]}, original="orig")
    with pytest.raises(ValueError, match="at least one other set"):
        copies.fusion_subsets({"orig": refs["orig"]}, queries, original="orig")
    with pytest.raises(TypeError, match="non-empty mapping"):
        copies.fusion_subsets(refs, {}, original="orig")


def test_margin_correlations_rank_copies_above_an_unrelated_traverse():
    refs, queries, real = _world(m=200)
    both = {**refs, "real": real, "qb": queries["qb"]}
    corr = copies.margin_correlations(both, queries, 0, original="orig")
    assert list(corr.columns) == ["copy1", "copy2", "real", "qb"]
    assert np.isnan(corr.loc["qb", "qb"])  # a condition is not its own reference
    for q in queries:
        assert corr.loc[q, ["copy1", "copy2"]].min() > corr.loc[q, "real"] + 0.2
    twin = copies.margin_correlations(
        {"orig": refs["orig"], "twin": refs["orig"] * 3}, queries, original="orig"
    )
    assert np.allclose(twin["twin"], 1.0)
    with pytest.raises(ValueError, match="both a query and a reference"):
        copies.margin_correlations(refs, {"orig": queries["qa"]}, original="orig")


def _table(cases):
    """A hand-built table: rows orig, copy, HOPS; cases {query: (orig hits, copy hits, HOPS hits)}."""
    recall = pd.DataFrame(
        {q: [100 * np.mean(h) for h in hits] for q, hits in cases.items()},
        index=["orig", "copy", "HOPS"],
    )
    hits = {
        row: {q: np.asarray(cases[q][i], bool) for q in cases}
        for i, row in enumerate(recall.index)
    }
    return MultiReferenceTable(
        recall,
        single_rows=["orig", "copy"],
        multi_rows=["HOPS"],
        oracle=recall.max(),
        n=1,
        tolerance=0,
        hits=hits,
    )


def _hits(n_true, n=100):
    return np.arange(n) < n_true


def test_disagreement_factors_follow_the_rule_in_order():
    table = _table(
        {
            "small": (_hits(50), _hits(40), _hits(49)),  # HOPS 1 query below orig: not significant
            "copy": (
                _hits(40),
                _hits(70),
                _hits(55),
            ),  # the copy is best, HOPS above orig, below it
            "dilute": (_hits(70), _hits(40), _hits(45)),  # HOPS far below the original
            "agree": (_hits(50), _hits(40), _hits(60)),  # HOPS wins in both
            "small_but_big_paper": (_hits(50), _hits(40), _hits(49)),
        }
    )
    paper = {"small": 0.2, "copy": 2.5, "dilute": 2.2, "agree": 1.0, "small_but_big_paper": 2.0}
    f = copies.disagreement_factors(table, paper, original="orig")
    assert f.loc["small", "factor"] == "resolution" and f.loc["small", "p"] >= 0.05
    assert f.loc["copy", "factor"] == "a copy is the better reference"
    assert f.loc["copy", "best single"] == "copy" and f.loc[
        "copy", "book vs original"
    ] == pytest.approx(15)
    assert f.loc["dilute", "factor"] == "dilution"
    assert f.loc["agree", "factor"] is None and not f.loc["agree", "disagree"]
    # a paper gain of 2 points is not small: the same tie-like difference is then dilution
    assert f.loc["small_but_big_paper", "factor"] == "dilution"
    assert f.loc["dilute", "book gain"] == pytest.approx(-25)
    assert set(f["factor"].dropna()) <= set(copies.DISAGREEMENT_FACTORS)
    # the paper losing while the book wins is a disagreement too
    g = copies.disagreement_factors(table, {**paper, "agree": -0.6}, original="orig")
    assert g.loc["agree", "disagree"] and g.loc["agree", "factor"] is not None


def test_disagreement_factors_bad_input():
    table = _table({"a": (_hits(50), _hits(40), _hits(49))})
    with pytest.raises(ValueError, match="no value for the query condition"):
        copies.disagreement_factors(table, {}, original="orig")
    with pytest.raises(ValueError, match="not a single row"):
        copies.disagreement_factors(table, {"a": 1.0}, original="HOPS")
    with pytest.raises(ValueError, match="alpha"):
        copies.disagreement_factors(table, {"a": 1.0}, original="orig", alpha=1.5)
    with pytest.raises(ValueError, match="resolution"):
        copies.disagreement_factors(table, {"a": 1.0}, original="orig", resolution=0)
    with pytest.raises(TypeError, match="paper_gain"):
        copies.disagreement_factors(table, [1.0], original="orig")


def test_paper_gain_is_table_4():
    gain = copies.paper_gain()
    assert list(gain.index) == ["dusk", "night", "overcast", "overcast2", "rain"]
    assert gain.round(1).to_dict() == {
        "dusk": 2.5,
        "night": 2.2,
        "overcast": -0.6,
        "overcast2": 0.2,
        "rain": 0.4,
    }


class _Table:
    """The part of a MultiReferenceTable the nordland sentence reads."""

    def __init__(self, recall):
        self.recall = recall


def test_nordland_sentence_signs_each_direction_or_says_what_is_missing():
    summer = _Table(pd.DataFrame({"winter": [20.0, 22.5]}, index=["summer", "HOPS"]))
    winter = _Table(pd.DataFrame({"summer": [30.0, 29.0]}, index=["winter", "HOPS"]))
    s = hl.report.synthetic.nordland_sentence({"summer": summer, "winter": winter})
    assert "by +2.5 points (summer references) and -1.0 points (winter references)." in s
    assert hl.report.synthetic.nordland_sentence(None).startswith("With nordland-mini installed")


def test_gardens_point_change_applies_the_committed_test():
    recall = pd.DataFrame(
        {"copies": [40.0, 42.0], "real": [40.0, 50.0]}, index=["day_right", "HOPS"]
    )
    g = copies.gardens_point_change(recall)
    assert (g["alone"], g["with_copies"], g["with_real"]) == (40.0, 2.0, 10.0)
    assert g["verdict"] == "holds"
    assert hl.report.synthetic.gardens_point_sentence(g) == (
        "`day_right` alone finds 40.0 % of the night queries; HOPS changes that by +2.0 points "
        "with the copies and by +10.0 with `day_left`: the prediction holds."
    )
    recall.loc["HOPS", "copies"] = 44.0  # the copies gain more than 3 points
    assert copies.gardens_point_change(recall)["verdict"] == "does not hold"
    bullets = hl.report.synthetic.summary_bullets(2, 5, 4, copies.gardens_point_change(recall))
    assert bullets.startswith("- HOPS of sunny") and "2 of 5 urban" in bullets
    assert bullets.count("\n- ") == 1 and "by +4.0 points, the real `day_left` by +10.0" in bullets
    assert "\n" not in hl.report.synthetic.summary_bullets(2, 5, 4)


def test_dose_sentence_reads_the_trend():
    dose = pd.DataFrame(
        {"night": [10.0, 12.0, 15.0, 8.0], "overcast": [70.0, 71.0, 72.0, 60.0]},
        index=["exposure 0.5", "exposure 0.2", "exposure 0.05", "sunny alone"],
    )
    s = copies.dose_sentence(dose, full_night=9.0)
    assert "finds 8.0 % of the night queries, against 9.0 % on the full route" in s
    assert "darkened) grows" in s and "stays above sunny alone's 60.0 %" in s
    assert "One query is 0.33 points" in s
    dose.loc["exposure 0.2", ["night", "overcast"]] = [9.0, 50.0]
    s = copies.dose_sentence(dose, full_night=9.0)
    assert "does not grow steadily" in s and "lies on both sides of" in s
    dose.loc[["exposure 0.5", "exposure 0.2", "exposure 0.05"], "overcast"] = [59.0, 60.0, 59.5]
    assert "overcast recall does not rise above sunny alone's" in copies.dose_sentence(dose, 9.0)


def test_why_figure_draws_a_line_per_query_and_marks_copies_and_real_sets():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_k = pd.DataFrame([[0.0, 1.0], [0.0, -1.0]], index=["a", "b"], columns=[0, 1])
    corr = pd.DataFrame(
        {"copy": [0.9, 0.8], "a": [np.nan, 0.3], "b": [0.2, np.nan]}, index=["a", "b"]
    )
    fig = hl.report.synthetic.why_figure(by_k, corr, ["copy"], ["a", "b"])
    assert [line.get_label() for line in fig.axes[0].lines][:2] == ["a", "b"]  # then y = 0
    assert len(fig.axes[1].collections) == 4  # per query: the copies, the other real set
    plt.close("all")


def test_augmentations_figure_shows_each_image_under_its_title():
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images = [np.full((4, 6, 3), v, dtype=np.uint8) for v in (0, 128, 255)]
    row = list(zip(["original", "darken", "real night"], images))
    fig = hl.report.synthetic.augmentations_figure(row)
    assert [ax.get_title() for ax in fig.axes] == ["original", "darken", "real night"]
    assert [int(ax.images[0].get_array()[0, 0, 0]) for ax in fig.axes] == [0, 128, 255]
    assert not any(ax.axison for ax in fig.axes)
    plt.close("all")
