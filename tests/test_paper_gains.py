import numpy as np
import pandas as pd
import pytest

from hopslite.experiments import paper
from hopslite.experiments.paper_gains import gains_by_dimension, hops_gains


def test_gains_are_hops_minus_the_best_single_reference_of_the_published_cells():
    g = hops_gains()
    assert len(g) == sum(len(t["descriptors"]) for t in paper.MULTI_REFERENCE.values())
    row = g[(g.dataset == "nordland") & (g.descriptor == "NetVLAD")].iloc[0]
    refs, queries, single = paper.single_reference_matrix("nordland", "NetVLAD")
    hops = [paper.MULTI_REFERENCE["nordland"]["recall"]["NetVLAD"]["hops"][q] for q in queries]
    assert row.gain == pytest.approx(np.mean(np.array(hops) - np.nanmax(single, axis=0)))
    assert row.K == len(refs) - 1


def _frame(rows):
    return pd.DataFrame(rows, columns=["dataset", "descriptor", "dim", "gain", "best_single"])


def test_counts_the_pairs_where_the_small_descriptor_gains_more():
    g = _frame(
        [
            ("a", "s1", 8, 5.0, 60.0),
            ("a", "s2", 8, 1.0, 70.0),
            ("a", "L1", 64, 3.0, 50.0),
            ("a", "L2", 64, 0.5, 80.0),
        ]
    )
    v = gains_by_dimension(g)
    assert v.smallest_dim == 8
    assert v.wins == {"a": (3, 4)}  # 5 > 3, 5 > 0.5, 1 > 0.5; not 1 > 3
    assert v.largest_gain == {"a": "s1"}
    assert not v.largest_gain_has_most_headroom  # L1 has the lowest best single
    assert v.total == (3, 4)


def test_headroom_holds_when_the_top_gain_has_the_lowest_single_recall():
    g = _frame(
        [
            ("a", "s", 8, 1.0, 70.0),
            ("a", "L", 64, 4.0, 40.0),
            ("b", "s", 8, 6.0, 30.0),
            ("b", "L", 64, 2.0, 90.0),
        ]
    )
    v = gains_by_dimension(g)
    assert v.largest_gain_has_most_headroom
    assert v.wins == {"a": (0, 1), "b": (1, 1)}


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="columns"):
        gains_by_dimension(pd.DataFrame({"dataset": ["a"]}))
    with pytest.raises(ValueError, match="two dimensions"):
        gains_by_dimension(_frame([("a", "s", 8, 1.0, 70.0)]))


def test_the_papers_verdict():
    v = gains_by_dimension(hops_gains())
    assert v.smallest_dim == 512
    assert set(v.wins) == {"robotcar", "nordland", "sfu"}
    assert all(p == 8 for _, p in v.wins.values())  # 2 small x 4 large descriptors


def test_dimension_and_baseline_reading_of_a_hand_made_table():
    from hopslite.experiments.paper_gains import gains_against_dimension_and_baseline

    g = _frame(
        [
            ("a", "s1", 8, 1.0, 60.0),
            ("a", "s2", 8, 2.0, 65.0),
            ("a", "L1", 64, 5.0, 50.0),
            ("a", "L2", 64, 4.0, 70.0),
            ("a", "L3", 64, 0.5, 90.0),
        ]
    )
    t = gains_against_dimension_and_baseline(g)
    row = t.loc["a"]
    assert (row.more_than_both, row.less_than_both, row.larger) == (2, 1, 3)
    assert not row.least and row.baselines_inside
    assert row.counterexample == "L2"  # starts above 65 and gains more than 2
    assert row.rank_correlation == pytest.approx(-0.6)
    assert not row.falls_with_baseline
    with pytest.raises(ValueError, match="two dimensions"):
        gains_against_dimension_and_baseline(_frame([("a", "s", 8, 1.0, 70.0)]))


def test_dimension_and_baseline_reading_matches_the_papers_tables():
    from hopslite.experiments.paper_gains import gains_against_dimension_and_baseline

    t = gains_against_dimension_and_baseline(hops_gains())
    assert list(t.index) == ["robotcar", "nordland", "sfu"]
    assert t.loc["robotcar", "least"] and not t.loc["sfu", "least"]
    assert t.loc["sfu", "falls_with_baseline"]
