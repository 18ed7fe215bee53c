"""The verdicts of the cost chapter follow from the tables they read."""

import pandas as pd
import pytest

import hopslite as hl

cost = hl.chapters.scaling_cost


def _signature_table():
    return pd.DataFrame(
        {
            "energy along the mean (%)": [12.6, 22.8, 14.5],
            "identified (%)": [100.0, 67.2, 13.5],
            "cos to urban signature": [0.34, 0.26, 0.25],
            "cos to railway signature": [0.17, 0.31, 0.21],
            "cos to forest signature": [0.24, 0.30, 0.23],
            "own, model": [0.35, 0.48, 0.38],
        },
        index=["urban (rain queries)", "railway (winter queries)", "forest (night queries)"],
    )


def test_signature_summary_reads_ranges_gaps_and_failures():
    s = cost.signature_summary(_signature_table())
    assert (s["share_lo"], s["share_hi"], s["identified_best"], s["identified_worst"]) == (
        12.6,
        22.8,
        "urban",
        "forest",
    )
    assert s["model_gap_lo"] == pytest.approx(-0.17) and s["model_gap_hi"] == pytest.approx(-0.01)
    assert s["model_below"] == "below the model's on every world"
    assert (
        s["unidentified"]
        == "the forest (night queries) are closer on average to the urban signature than to their own"
    )
    t = _signature_table()
    t["identified (%)"] = 90.0
    t.loc["urban (rain queries)", "own, model"] = 0.30
    s = cost.signature_summary(t)
    assert s["unidentified"].startswith("none,") and s["model_below"].startswith("not below")
    with pytest.raises(ValueError, match="own, model"):
        cost.signature_summary(t.drop(columns="own, model"))


def test_slope_summary_flat_and_no_negative_zero():
    slopes = pd.DataFrame(
        {"K": [-0.001, 1.0, 0.75], "M": [0.67, 0.92, 1.0]}, index=["HOPS", "pooling", "dmat mean"]
    )
    s = cost.slope_summary(slopes)
    assert str(s["k_hops"]) == "0.0" and s["k_flat"].startswith("flat")
    assert s["k_baselines_under_one"] == "not both under 1" and s["m_hops"] == 0.67
    slopes.loc["HOPS", "K"] = 0.3
    assert cost.slope_summary(slopes)["k_flat"].startswith("not flat")
    with pytest.raises(ValueError, match="two columns"):
        cost.slope_summary(slopes.drop(index="pooling"))


def test_ratio_summary_folds():
    r = pd.DataFrame(
        {"time / HOPS": [1.0, 6.84, 8.2], "memory / HOPS": [1.0, 8.0, 8.0]},
        index=["HOPS", "pooling", "dmat mean"],
    )
    s = cost.ratio_summary(r, n_sets=8)
    assert (s["time_lo"], s["time_hi"], s["slower"]) == (6.84, 8.2, "dmat mean")
    assert s["memory_same"] and s["memory_lo"] == 8.0 and s["time_fold"] == "about and under"
    with pytest.raises(ValueError, match="no row"):
        cost.ratio_summary(r.drop(index="HOPS"), n_sets=8)


def test_ratio_summary_names_each_baseline_and_the_memory_ratio():
    r = pd.DataFrame(
        {"time / HOPS": [1.0, 6.84, 8.2], "memory / HOPS": [1.0, 8.0, 8.0]},
        index=["HOPS", "pooling", "dmat mean"],
    )
    s = cost.ratio_summary(r, n_sets=8)
    assert (s["time_pooling"], s["fold_pooling"]) == (6.84, "under")
    assert (s["time_dmat_mean"], s["fold_dmat_mean"]) == (8.2, "about")
    assert s["memory_phrase"] == "8.00 times HOPS's for both baselines"
    r.loc["pooling", "memory / HOPS"] = 7.5
    assert cost.ratio_summary(r, n_sets=8)["memory_phrase"] == "7.50 to 8.00 times HOPS's"


def test_capacity_curves_recognise_a_lone_member_and_lose_members_past_capacity():
    points, lines, capacity = cost.capacity_curves(
        dims=(64,), n_bundles=10, max_sets=64, n_points=4, grid_points=5
    )
    assert list(points.n_sets) == [1, 4, 16, 64] and set(points.dim) == {64}
    recall = points.set_index("n_sets").recall
    assert recall[1] == 1.0 and recall[64] < 0.9  # K* = 64 / (2 ln 10), about 14
    assert len(lines) == 5 and lines.recall.is_monotonic_decreasing
    assert capacity[64] == pytest.approx(hl.theory.bundle_capacity(64, 10))
    exact, approx = cost.capacities((100, 400), n_bundles=100)
    assert approx == {100: 10.9, 400: 43.4} and exact[400] > exact[100]


def test_timing_runs_share_the_middle_point_and_sort_by_places():
    by_k, by_m = cost.timing_runs(
        dim=8, n_queries=3, repeats=1, n_places=20, n_sets=(1, 2), more_places=(10, 40), at_sets=2
    )
    assert sorted(set(by_k.n_sets)) == [1, 2] and set(by_k.n_places) == {20}
    assert list(by_m.n_places) == sorted(by_m.n_places) and set(by_m.n_places) == {10, 20, 40}
    assert set(by_m.n_sets) == {2} and len(by_m) == 3 * len(set(by_m.method))
    with pytest.raises(ValueError, match="at_sets"):
        cost.timing_runs(dim=8, n_queries=3, n_places=20, n_sets=(1, 2), at_sets=4)


def _extrapolation():
    ext = hl.scaling.extrapolate(
        [10**6, 10**7, 10**8, 10**9],
        [1, 10],
        [512, 4096, 10752],
        methods=("hops", "pooling"),
        flops_per_second=1e11,
        bytes_per_second=1e10,
    )
    ext["method"] = ext.method.map({"hops": "HOPS (any K) / single", "pooling": "pooling or dmat"})
    return ext


def test_memory_summary_reads_what_fits_one_machine():
    s = cost.memory_summary(_extrapolation(), ram_gib=64)
    assert s["city_lo"] == pytest.approx(10**6 * 512 * 4 / 2**30)
    assert s["city_fits"] == "fits" and s["planet_ratio"] == pytest.approx(10)
    assert s["city_pooled"] == (
        "fits at 512 D and does not at 4,096 and 10,752 D (153 to 401 GiB), "
        "so HOPS turns a cluster problem into a laptop problem"
    )
    assert (
        s["mid_exceptions"]
        == "with one exception shown, 512-D float32 HOPS at 10⁷ places (19 GiB)"
    )
    assert s["planet_exceptions"] == "except 1-bit 512-D HOPS (60 GiB)"
    assert s["bits_per_million"] == pytest.approx(10**6 * 4096 / 8 / 2**30)
    small = cost.memory_summary(_extrapolation(), ram_gib=1)
    assert small["city_fits"] == "does not always fit" and "laptop" not in small["city_pooled"]
    assert small["mid_exceptions"] == "without exception among those shown"
    assert small["planet_exceptions"] == "without exception"
