import numpy as np
import pytest

import hopslite as hl
from hopslite.experiments.retrieval import (
    offset_profile,
    pick_examples,
    recall_curve,
    recall_vs_tolerance,
)

RANKED = np.array([[0, 5, 9], [3, 1, 2], [7, 8, 2], [4, 4, 4]])
TRUE = np.array([0, 2, 2, 9])


def test_recall_curve_hand_computed():
    np.testing.assert_allclose(recall_curve(RANKED, TRUE, [1, 2, 3]), [0.25, 0.25, 0.75])
    np.testing.assert_allclose(recall_curve(RANKED, TRUE, 3), [0.75])
    np.testing.assert_allclose(
        recall_curve(RANKED, TRUE, np.array([3, 1]), tolerance=1), [0.75, 0.5]
    )


def test_recall_curve_matches_recall_at_n(rng):
    ranked = rng.integers(0, 40, size=(60, 8))
    true = rng.integers(0, 40, size=60)
    expected = hl.recall_at_n(ranked, true, n=range(1, 9), tolerance=2)
    np.testing.assert_allclose(recall_curve(ranked, true, range(1, 9), 2), list(expected.values()))


def test_recall_vs_tolerance_hand_computed():
    # top-1 errors: 0, +1, +5, -5
    np.testing.assert_allclose(
        recall_vs_tolerance(RANKED, TRUE, [0, 1, 4, 5]), [0.25, 0.5, 0.5, 1.0]
    )
    np.testing.assert_allclose(recall_vs_tolerance(RANKED, TRUE, [0, 1], n=3), [0.75, 0.75])


def test_recall_vs_tolerance_is_monotone(rng):
    ranked = rng.integers(0, 100, size=(200, 3))
    true = rng.integers(0, 100, size=200)
    r = recall_vs_tolerance(ranked, true, range(0, 30), n=2)
    assert np.all(np.diff(r) >= 0)


def test_curve_errors():
    with pytest.raises(ValueError, match="ns is empty"):
        recall_curve(RANKED, TRUE, [])
    with pytest.raises(ValueError, match="ns must hold values >= 1; got 0"):
        recall_curve(RANKED, TRUE, [0, 1])
    with pytest.raises(ValueError, match="n must be <= 3"):
        recall_curve(RANKED, TRUE, [4])
    with pytest.raises(TypeError, match="ns must hold integers"):
        recall_curve(RANKED, TRUE, [1.5])
    with pytest.raises(TypeError, match="ns must be an integer or a sequence"):
        recall_curve(RANKED, TRUE, "1")
    with pytest.raises(ValueError, match="tolerances must hold values >= 0; got -1"):
        recall_vs_tolerance(RANKED, TRUE, [-1])
    with pytest.raises(ValueError, match="n must be >= 1"):
        recall_vs_tolerance(RANKED, TRUE, [0], n=0)


def test_offset_profile_hand_computed():
    s = np.arange(12, dtype=float).reshape(3, 4)  # rows 0..3, 4..7, 8..11
    # o=0: s00, s11, s22 = 0, 5, 10; o=1: 1, 6, 11; o=-1: s10, s21 = 4, 9; o=3: s03 = 3
    np.testing.assert_allclose(offset_profile(s, [0, 1, -1, 3, -2]), [5.0, 6.0, 6.5, 3.0, 8.0])


def test_offset_profile_peaks_on_the_diagonal(rng):
    places = rng.standard_normal((80, 64))
    smooth = (
        places + np.roll(places, 1, axis=0) + np.roll(places, -1, axis=0)
    ) / 3  # neighbours overlap
    queries = smooth + 0.3 * rng.standard_normal(smooth.shape)
    profile = offset_profile(hl.cosine_similarity(queries, smooth), range(-4, 5))
    assert np.argmax(profile) == 4  # offset 0
    assert profile[4] > profile[3] > profile[1]  # the band: neighbours are similar, far frames not
    assert abs(profile[0]) < 0.15


def test_offset_profile_errors():
    with pytest.raises(ValueError, match="offsets must be < 4"):
        offset_profile(np.ones((3, 4)), [4])
    with pytest.raises(ValueError, match="offsets must hold values >= -2"):
        offset_profile(np.ones((3, 4)), [-3])
    with pytest.raises(ValueError, match="similarity must be 2-D"):
        offset_profile(np.ones(3), [0])


def test_pick_examples_hand_computed():
    # top-1 errors 0, +1, +5, -5: with tolerance 1 queries 0, 1 are correct, 2, 3 wrong
    idx, ok = pick_examples(RANKED, TRUE, 1, n_correct=2, n_wrong=2, seed=0)
    np.testing.assert_array_equal(idx, [0, 1, 2, 3])
    np.testing.assert_array_equal(ok, [True, True, False, False])
    idx, ok = pick_examples(RANKED, TRUE, 5, n_correct=4, n_wrong=0, seed=3)
    np.testing.assert_array_equal(idx, [0, 1, 2, 3])
    assert ok.all() and idx.dtype == np.int64 and ok.dtype == bool


def test_pick_examples_is_seeded_and_consistent(rng):
    ranked = rng.integers(0, 50, size=(300, 2))
    true = rng.integers(0, 50, size=300)
    a = pick_examples(ranked, true, 3, 4, 5, seed=7)
    b = pick_examples(ranked, true, 3, 4, 5, seed=7)
    c = pick_examples(ranked, true, 3, 4, 5, seed=8)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], c[0])
    idx, ok = a
    assert len(set(idx.tolist())) == 9
    np.testing.assert_array_equal(ok, np.abs(ranked[idx, 0] - true[idx]) <= 3)
    np.testing.assert_array_equal(ok, [True] * 4 + [False] * 5)
    assert np.all(np.diff(idx[:4]) > 0) and np.all(np.diff(idx[4:]) > 0)


def test_pick_examples_errors():
    with pytest.raises(
        ValueError, match="asked for 3 correct queries but only 2 of 4 are correct"
    ):
        pick_examples(RANKED, TRUE, 1, 3, 0, seed=0)
    with pytest.raises(ValueError, match="both 0"):
        pick_examples(RANKED, TRUE, 1, 0, 0, seed=0)
    with pytest.raises(ValueError, match="n_wrong must be >= 0"):
        pick_examples(RANKED, TRUE, 1, 1, -1, seed=0)
    with pytest.raises(TypeError, match="n_correct must be an integer"):
        pick_examples(RANKED, TRUE, 1, 1.0, 1, seed=0)
    with pytest.raises(ValueError, match="tolerance must be >= 0"):
        pick_examples(RANKED, TRUE, -1, 1, 1, seed=0)
    with pytest.raises(ValueError, match="true_places has 3 entries; expected 4"):
        pick_examples(RANKED, TRUE[:3], 1, 1, 1, seed=0)


def _matrix(values, names):
    import pandas as pd

    return pd.DataFrame(values, index=names, columns=names, dtype=float)


def test_matrix_cells_skip_the_diagonal_and_refuse_unknown_conditions():
    from hopslite.experiments.retrieval import matrix_cells

    m = _matrix([[np.nan, 1, 2], [3, np.nan, 4], [5, 6, np.nan]], ["a", "b", "c"])
    assert matrix_cells(m, ["a"], ["a", "b", "c"]) == [1.0, 2.0]
    assert matrix_cells(m, ["a", "b"], ["c"]) == [2.0, 4.0]
    with pytest.raises(ValueError, match="not in the matrix"):
        matrix_cells(m, ["z"], ["a"])


def test_world_matrix_findings_reads_night_seasons_and_the_weakest_forest_condition():
    from hopslite.experiments.retrieval import world_matrix_findings

    names = ["sunny", "overcast", "overcast2", "rain", "dusk", "night"]
    urban = _matrix(np.full((6, 6), 70.0), names)
    urban.loc["night", :] = 10.0
    urban.loc[:, "night"] = 12.0
    urban.loc["dusk", ["sunny", "rain"]] = 25.0
    for c in names:
        urban.loc[c, c] = np.nan
    railway = _matrix(
        [[np.nan, 50, 20], [48, np.nan, 14], [22, 30, np.nan]], ["summer", "fall", "winter"]
    )
    forest = _matrix(
        [[np.nan, 40, 60, 5], [20, np.nan, 25, 6], [55, 30, np.nan, 7], [4, 7, 8, np.nan]],
        ["dry", "jan", "wet", "night"],
    )
    f = world_matrix_findings(urban, railway, forest)
    assert f["night_hardest"]
    assert sorted(set(f["night_urban"])) == [10.0, 12.0]
    assert min(f["dusk_urban"]) == 25.0
    assert f["best_seasons"] in {("summer", "fall"), ("fall", "summer")}
    assert f["worst_seasons"] == ("fall", "winter")
    assert sorted(f["winter"]) == [14.0, 20.0, 22.0, 30.0]
    assert f["weakest_forest"] == "jan"  # its row and column among the daytime: 20, 25, 40, 30
    assert sorted(f["weakest_forest_cells"]) == [20.0, 25.0, 30.0, 40.0]
    urban.loc["night", "sunny"] = 90.0
    assert not world_matrix_findings(urban, railway, forest)["night_hardest"]
    with pytest.raises(ValueError, match="lacks the conditions"):
        world_matrix_findings(urban.drop(index="dusk"), railway, forest)


def test_paper_agreement_positions_the_book_between_or_beside_the_networks():
    import pandas as pd

    from hopslite.experiments.retrieval import paper_agreement

    cells = [
        ("sunny", "overcast2"),
        ("sunny", "dusk"),
        ("sunny", "night"),
        ("spring", "summer"),
        ("summer", "fall"),
        ("summer", "winter"),
        ("winter", "summer"),
        ("dry", "dusk"),
        ("dry", "jan"),
    ]
    net = [70, 20, 10, 30, 60, 15, 10, 40, 20]
    sal = [90, 70, 70, 80, 80, 70, 70, 99, 90]
    book = [80, 10, 60, 40, 50, 20, 30, 50, 30]
    t = pd.DataFrame(
        {"paper NetVLAD": net, "paper SALAD": sal, "this book": book},
        index=pd.MultiIndex.from_tuples(cells),
    )
    a = paper_agreement(t)
    assert a["night_closer_to"] == "SALAD"
    assert (a["day_between"], a["day_cells"]) == (1, 2)
    assert a["winter_weakest"] and a["winter_above_netvlad"] and a["fall_below_netvlad"]
    assert a["forest_position"] == "between NetVLAD and SALAD"
    t.loc[("dry", "jan"), "this book"] = 5
    assert paper_agreement(t)["forest_position"] == "not consistently between the two networks"
    with pytest.raises(ValueError, match="lacks the columns"):
        paper_agreement(t.drop(columns="paper SALAD"))
