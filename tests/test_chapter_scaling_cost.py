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
    assert s["unidentified"].startswith("none") and s["model_below"].startswith("not below")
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
