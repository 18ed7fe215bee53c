"""Summaries of the fusion and regimes chapters (hopslite.experiments.fusion)."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.experiments import fusion


def test_curve_summary_counts_peaks_and_the_largest_drop():
    up = pd.DataFrame(
        {"hops": [10.0, 20, 30], "best_single": [10.0, 12, 12], "added": ["a", "b", "c"]}
    )
    dip = pd.DataFrame(
        {"hops": [10.0, 25, 15], "best_single": [10.0, 20, 20], "added": ["a", "b", "c"]}
    )
    found = fusion.curve_summary({"x": up, "y": dip})
    assert found == {
        "curves": 2,
        "at_end": 1,
        "never_fall": 1,
        "above": 1,
        "drop": 10.0,
        "drop_query": "y",
        "drop_added": "c",
    }


def test_holm_counts_never_exceed_the_uncorrected_ones():
    rng = np.random.default_rng(0)
    place = rng.standard_normal((300, 32))
    d = {
        c: place + s * rng.standard_normal((300, 32))
        for c, s in zip("abcde", [1.0, 1.2, 1.5, 2.0, 2.5])
    }
    t = hl.multi_reference_table(d, 0, methods=["single", "dmat mean", "pooling", "hops"])
    for key in ("hops_vs_best_single", "hops_vs_other_multi"):
        raw, corrected = t.significant_wins(0.05)[key], fusion.holm_counts(t, key, 0.05)
        assert corrected["cases"] == raw["cases"] == 5
        assert corrected["wins"] <= raw["wins"] and corrected["losses"] <= raw["losses"]
    assert fusion.holm_counts(t, "hops_vs_best_single")["wins"] >= 1  # a real, large gain survives


def test_gardens_point_outcomes_read_the_tables():
    rng = np.random.default_rng(1)
    place = rng.standard_normal((200, 32))
    d = {
        c: place + s * rng.standard_normal((200, 32))
        for c, s in zip(["day_left", "day_right", "night_right"], [1.0, 1.3, 2.0])
    }
    t = hl.multi_reference_table(d, 2, methods=["single", "dmat mean", "pooling", "hops"])
    out = fusion.gardens_point_outcomes({"default": t, "hdc-delf": t})
    assert set(out) == set(fusion.PREDICTIONS)
    hops, pool = t.recall.loc["HOPS"].round(1), t.recall.loc["Pooling"].round(1)
    assert out[2] == f"HOPS >= pooling in {2 * int((hops >= pool).sum())} of 6 cells"


def test_factor_effects_flags_moves_and_flips():
    index = pd.MultiIndex.from_tuples(
        [("f", 0), ("f", 1), ("g", 0), ("g", 1)], names=["factor", "value"]
    )
    model = pd.DataFrame({"hops - pooling": [5.0, -5.0, 5.0, 5.5]}, index=index)
    spread = pd.DataFrame({"hops - pooling": [0.2, 0.2, 0.2, 0.2]}, index=index)
    found = fusion.factor_effects(model, spread, {"f": [0, 1], "g": [0, 1]})
    assert found.loc["f", "moves"] and found.loc["f", "flips"] and found.loc["f", "pooling wins"]
    assert not found.loc["g", "moves"] and not found.loc["g", "flips"]
    assert found.loc["f", "change"] == pytest.approx(-10.0) and found.loc["g", "margin"] == 1.0


def test_predictions_are_quoted_word_for_word_from_the_preregistration():
    from pathlib import Path

    text = " ".join(
        (Path(__file__).resolve().parents[1] / "docs/preregistration/gardens_point.md")
        .read_text()
        .split()
    )
    for number, prediction in fusion.PREDICTIONS.items():
        assert f"{number}. {prediction}" in text


def test_factor_effects_read_the_sweep_order_not_the_row_order():
    index = pd.MultiIndex.from_tuples(
        [("f", 0.0), ("f", 1.0), ("f", 0.5)], names=["factor", "value"]
    )
    model = pd.DataFrame({"hops - pooling": [10.0, -4.0, 3.0]}, index=index)  # rows: 0, 1, 0.5
    spread = pd.DataFrame({"hops - pooling": [0.1, 0.1, 0.1]}, index=index)
    found = fusion.factor_effects(model, spread, {"f": [0.0, 0.5, 1.0]})
    assert found.loc["f", "change"] == pytest.approx(
        -14.0
    )  # last swept value 1.0, not the last row
