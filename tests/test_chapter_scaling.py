"""The descriptor-model chapter's simulations agree with the closed forms they sit beside,
and its summaries read the tables they are given."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

ch = hl.chapters.scaling


def test_shift_noise_runs_theory_ignores_reference_shifts_and_charges_query_shifts():
    runs = ch.shift_noise_runs(dim=32, n_places=50, shifts=(0, 4), noises=(0.5, 4))
    assert list(runs) == [*ch.SHIFT_CASES, "noise"]
    refs, query, centred = (runs[k] for k in ch.SHIFT_CASES)
    assert refs.theory.iloc[0] == refs.theory.iloc[1] == centred.theory.iloc[1]
    assert query.theory.iloc[1] < query.theory.iloc[0] == refs.theory.iloc[0]
    noise = runs["noise"]
    assert list(noise.sigma) == [0.5, 4] and noise.simulated.iloc[1] < noise.simulated.iloc[0]
    assert all(((r.simulated >= 0) & (r.simulated <= 100)).all() for r in runs.values())


def _runs(query, noise):
    def frame(sim, th, x=(0, 4)):
        return pd.DataFrame({"sigma": x, "simulated": sim, "theory": th})

    labels = list(ch.SHIFT_CASES)
    return {
        labels[0]: frame([80.0, 82.0], [81.0, 81.0]),
        labels[1]: frame(query, [80.0, 40.0]),
        labels[2]: frame([80.04, 79.96], [81.0, 81.0]),
        "noise": frame(noise, [99.0, 11.0], x=(0.5, 4.0)),
    }


def test_shift_noise_summary_reads_first_last_and_gaps():
    s = ch.shift_noise_summary(_runs([80.0, 45.0], [99.0, 10.0]))
    assert s["refs_spread"] == pytest.approx(2.0) and s["centred"] == "80.0"
    assert (s["query_first"], s["query_last"], s["query_verb"]) == (80.0, 45.0, "falls")
    assert (s["noise_low"], s["noise_high"], s["noise_verb"]) == (0.5, 4.0, "is what hurts")
    assert s["gap_max"] == pytest.approx(5.0) and s["gap_side"] == "above"
    s = ch.shift_noise_summary(_runs([40.0, 45.0], [9.0, 10.0]))
    assert (s["query_verb"], s["noise_verb"]) == ("does not fall", "does not hurt")


def test_snr_curves_stay_under_their_ceiling_and_grow_with_k():
    c = ch.snr_curves((1, 4), dim=64, n_places=50, noises=(1.0, 2.0), grid_points=10)
    assert c["ceiling"][2.0] == pytest.approx(
        hl.theory.signature_snr_limit(64, 1.0, np.hypot(1, 2))
    )
    for se, line in c["lines"].groupby("sigma_noise"):
        assert line.snr.is_monotonic_increasing and (line.snr < c["ceiling"][se]).all()
    assert len(c["points"]) == 4 and len(c["sqrt_k"]) == 4
    root = c["sqrt_k"]
    assert root.snr.iloc[-1] / root.snr.iloc[0] == pytest.approx(np.sqrt(root.n_sets.iloc[-1]))


def test_recall_curves_gap_is_simulation_minus_theory():
    points, lines = ch.recall_curves(dims=(32,), n_places=(50,), ks=(1, 4), max_sets=4)
    assert list(lines.n_sets) == [1, 2, 3, 4] and lines.theory.is_monotonic_increasing
    assert np.allclose(points.gap, points.simulated - points.theory)
    assert list(points.n_sets) == [1, 4]


def test_recall_gap_summary_per_dimension():
    points = pd.DataFrame({"dim": [128, 128, 512, 512], "gap": [-1.04, 2.0, 0.3, 0.5]})
    assert ch.recall_gap_summary(points) == {
        "gaps_128": "-1.0 to +2.0",
        "gaps_512": "+0.3 to +0.5",
        "side": "above",
    }


def test_dimension_sweep_hops_predicted_above_single():
    sim, pred = ch.dimension_sweep((32, 64), n_places=50, grid_points=5)
    assert list(sim.index) == [32, 64] and {"single", "hops"} <= set(sim.columns)
    assert pred.index[0] == 32 and pred.index[-1] == pytest.approx(64)
    assert (pred.hops >= pred.single).all()


def test_equal_snr_summary_verdicts():
    equal = pd.DataFrame(
        {
            "single, simulated": [40.01, 39.98],
            "single, theory": [38.0, 42.0],
            "gain, simulated": [3.0, 9.0],
            "gain, theory": [2.0, 8.0],
        }
    )
    s = ch.equal_snr_summary(equal)
    assert (s["single"], s["single_theory"], s["theory"]) == ("40.0", "38.0 to 42.0", "2.0 to 8.0")
    assert s["verdict"] == "in theory and simulation alike" and (s["first"], s["last"]) == (3, 9)
    equal["gain, simulated"] = [9.0, 3.0]
    assert ch.equal_snr_summary(equal)["verdict"].endswith("are not in that order")


def test_paper_reading_summary_on_the_papers_tables():
    reading = hl.experiments.paper_gains.gains_against_dimension_and_baseline(
        hl.scaling.paper_hops_gains().reset_index()
    )
    label = {"robotcar": "RobotCar", "nordland": "Nordland", "sfu": "SFU"}
    s = ch.paper_reading_summary(reading, label)
    assert s["least"] == "on RobotCar only" and s["falls"] == "1 of 3"
    assert s["counter"].startswith("SALAD on RobotCar starts higher")
    assert s["verdict"].startswith("Neither")
    reading["least"] = reading["falls_with_baseline"] = True
    reading["counterexample"] = ""
    s = ch.paper_reading_summary(reading, label)
    assert s["least"] == "on RobotCar, Nordland and SFU only"
    assert (
        s["verdict"] == "The baseline recall and the dimension orders the gains on every dataset."
    )
    assert s["counter"].startswith("no descriptor")
