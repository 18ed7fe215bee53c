"""The retrieval chapter's findings follow from the matrices, profiles and rankings they read."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

vpr = hl.chapters.vpr_retrieval


def _window(diagonal, other, n=4, broken=()):
    w = np.full((n, n), other)
    np.fill_diagonal(w, diagonal)
    for i in broken:  # row i peaks off the diagonal
        w[i, (i + 1) % n] = diagonal + 1
    return w


def test_similarity_window_is_the_square_of_the_same_places():
    rng = np.random.default_rng(0)
    q, r = rng.normal(size=(10, 8)), rng.normal(size=(10, 8))
    w = vpr.similarity_window(q, r, start=3, size=4)
    np.testing.assert_allclose(w, hl.cosine_similarity(q[3:7], r[3:7]))
    with pytest.raises(ValueError, match="beyond"):
        vpr.similarity_window(q, r, start=8, size=4)


def test_diagonal_findings_measure_the_diagonal_and_compare_night_with_day():
    f = vpr.diagonal_findings(
        {"overcast": _window(0.9, 0.1), "night": _window(0.5, 0.3, broken=[0, 1])}
    )
    assert f["same_overcast"] == pytest.approx(0.9) and f["other_overcast"] == pytest.approx(0.1)
    assert f["peak_overcast"] == 100 and f["peak_night"] == 50
    assert f["night_diagonal"] == "fainter and more broken"
    assert vpr.diagonal_findings({"overcast": _window(0.9, 0.1), "night": _window(0.5, 0.3)})[
        "night_diagonal"
    ] == ("no fainter")
    with pytest.raises(ValueError, match="night"):
        vpr.diagonal_findings({"overcast": _window(0.9, 0.1)})


def test_offset_profiles_are_zero_on_average_and_one_at_the_same_place():
    rng = np.random.default_rng(1)
    refs = rng.normal(size=(30, 16))
    queries = refs + 0.3 * rng.normal(size=refs.shape)
    desc = {"toy": {"a": refs, "b": queries}}
    offsets = np.arange(-3, 4)
    profiles = vpr.offset_profiles(desc, {"toy": ("a", "b"), "absent": ("a", "b")}, offsets)
    assert list(profiles) == ["toy"]  # the dataset not installed is skipped
    assert profiles["toy"][3] == pytest.approx(1.0)
    assert np.all(profiles["toy"][[0, 1, 2, 4, 5, 6]] < 0.5)
    with pytest.raises(ValueError, match="contain 0"):
        vpr.offset_profiles(desc, {"toy": ("a", "b")}, [1, 2])


def test_profile_findings_find_the_railway_dip_and_rebound():
    offsets = np.arange(-8, 9)
    flat = np.where(offsets == 0, 1.0, 0.1)
    rail = flat.copy()
    rail[offsets == 2] = -0.2  # the dip ahead
    rail[offsets == 6] = 0.3  # and a rebound far ahead
    f = vpr.profile_findings({"urban": flat, "railway": rail}, offsets, worlds=["urban"])
    assert f["neighbours"] == pytest.approx([10.0, 10.0])
    assert (f["dip_at"], f["rebound_at"]) == (2, 6)
    assert f["dip"] == pytest.approx(-0.2) and f["rebound"] == pytest.approx(0.3)
    assert (f["overlap"], f["oscillates"]) == ("little", "it oscillates")
    f = vpr.profile_findings({"urban": flat, "railway": flat}, offsets, worlds=["urban"])
    assert f["oscillates"] == "it stays flat"


def test_real_profile_text_names_only_the_installed_sequences():
    offsets = np.arange(-8, 9)
    profile = 1.0 - np.abs(offsets) / 10
    assert vpr.real_profile_text({"urban": profile}, offsets) == ""
    text = vpr.real_profile_text({"corridor": profile}, offsets)
    assert "0.90 at $+1$" in text and "0.50 at $+5$" in text and "nordland" not in text


def test_brightest_block_text_finds_the_brightest_square():
    w = np.zeros((10, 10))
    w[5:8, 5:8] = 1.0
    text = vpr.brightest_block_text(w, start=100, width=3)
    assert "places 105-107" in text and "mean cosine of 1.00" in text
    with pytest.raises(ValueError, match="width"):
        vpr.brightest_block_text(w, start=0, width=10)


class _Toy:
    def __init__(self, n_places, conditions):
        self.n_places, self.conditions = n_places, conditions


def test_tolerance_curves_grow_with_the_tolerance_and_skip_the_reference():
    rng = np.random.default_rng(2)
    refs = rng.normal(size=(20, 8))
    shifted = np.roll(refs, 1, axis=0)  # query i shows place i - 1: right within 1 frame
    desc = {"toy": {"a": refs, "b": shifted}}
    curves = vpr.tolerance_curves({"toy": _Toy(20, ["a", "b"])}, desc, {"toy": "a"}, [0, 1])
    assert list(curves) == [("toy", "b")]
    assert curves["toy", "b"][0] < 10 and curves["toy", "b"][1] >= 95


def _matrices():
    urban = pd.DataFrame(
        [[np.nan, 60, 20], [50, np.nan, 10], [15, 12, np.nan]],
        index=["sunny", "overcast", "night"],
        columns=["sunny", "overcast", "night"],
    )
    railway = pd.DataFrame(
        [[np.nan, 40, 12], [35, np.nan, 8], [10, 6, np.nan]],
        index=["summer", "fall", "winter"],
        columns=["summer", "fall", "winter"],
    )
    return urban, railway


def test_matrix_findings_phrase_the_worlds_findings():
    urban, railway = _matrices()
    seasons = {(a, b): railway.loc[a, b] for a in railway.index for b in railway if a != b}
    f = {
        "night_urban": [20.0, 10.0],
        "day_urban": [60.0, 50.0],
        "night_forest": [5.0],
        "dusk_urban": [30.0],
        "night_hardest": False,
        "best_seasons": ("summer", "fall"),
        "worst_seasons": ("winter", "fall"),
        "winter": [12.0, 8.0, 10.0, 6.0],
        "weakest_forest": "jan",
        "weakest_forest_cells": [25.0],
        "seasons": seasons,
    }
    m = vpr.matrix_findings(f)
    assert (m["best"], m["best_both"]) == ("summer and fall", "40.0 and 35.0")
    assert (m["worst"], m["worst_r1"]) == ("winter references with fall queries", 6)
    assert m["mostly"] == " (mostly)" and m["winter"] == [12.0, 8.0, 10.0, 6.0]


def test_paper_findings_read_the_agreement():
    urban, _ = _matrices()
    agreement = {
        "night_closer_to": "NetVLAD",
        "day_between": 1,
        "day_cells": 2,
        "winter_weakest": True,
        "winter_above_netvlad": False,
        "fall_below_netvlad": True,
        "forest_position": "below NetVLAD",
    }
    book = pd.Series({("sunny", "night"): 20.0})
    f = vpr.paper_findings(agreement, book, urban, places=1000, forest_places=400)
    assert (f["hardest"], f["hardest_r1"], f["night"]) == ("night", 20.0, 20.0)
    assert (f["between"], f["fall"], f["winter_side"]) == ("1 of 2", "below", "not always above")
    assert f["winter"] == "and in our railway world"


def test_match_examples_and_near_misses():
    rng = np.random.default_rng(3)
    refs = rng.normal(size=(12, 16))
    queries = refs.copy()
    queries[[4, 9]] = refs[[5, 2]]  # query 4 matches its neighbour, query 9 a far place
    idx, matched, ok = vpr.match_examples(
        refs, queries, tolerance=0, n_correct=2, n_wrong=2, seed=0
    )
    assert list(idx[2:]) == [4, 9] and list(matched[2:]) == [5, 2] and not ok[2:].any()
    assert all(matched[:2] == idx[:2]) and ok[:2].all()
    assert vpr.near_misses(idx, matched, ok) == [(4, 5)]


def test_chance_text_compares_the_simulation_and_the_night_queries():
    places, tau = 1000, 2
    formula = {n: 1 - (1 - n / places) ** 5 for n in (1, 10)}
    below = {n: 0.9 * r for n, r in formula.items()}
    text = vpr.chance_text(below, places=places, tolerance=tau, night={"R@1": 0.2, "R@10": 0.4})
    assert text.startswith("The simulation is slightly below") and "far above chance" in text
    above = {n: 1.1 * r for n, r in formula.items()}
    text = vpr.chance_text(above, places=places, tolerance=tau, night={"R@1": 0.01, "R@10": 0.1})
    assert "agree within the sampling noise" in text and text.endswith("not far above chance.")


def test_hub_text_names_the_hubs_only_when_night_concentrates():
    assert "(the hubs)" in vpr.hub_text({"night": (300, 40), "sunny": (700, 8)})
    assert "do not differ" in vpr.hub_text({"night": (700, 8), "sunny": (700, 8)})


def test_the_retrieval_figures_draw():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = hl.report.retrieval.similarity_figure(
        {"a": _window(0.9, 0.1), "b": _window(0.5, 0.3)}, 10
    )
    assert len(fig.axes) == 4  # two panels and their colour bars
    offsets = np.arange(-2, 3)
    fig = hl.report.retrieval.offset_profile_figure(
        {"toy": np.ones(5)}, offsets, pairs={"toy": ("a", "b")}, colors={"toy": "k"}
    )
    assert fig.legends[0].get_texts()[0].get_text() == "toy: a vs b"
    urban, railway = _matrices()
    fig = hl.report.retrieval.real_matrices_figure(
        {"x": urban, "y": railway, "z": urban}, {"x": 2, "y": 0, "z": 1}
    )
    assert len([ax for ax in fig.axes if ax.get_title()]) == 3
    plt.close("all")
