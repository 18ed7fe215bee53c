"""The findings of the chapter on random vectors follow from the cosines they read."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

hdc = hl.chapters.hdc_basics


def test_bundle_findings_read_the_largest_bundle():
    ks = [1, 2, 4]
    member = np.tile(np.linspace(0.0, 1.0, 101), (3, 1))
    member[-1] += 1.0  # only the largest K counts
    nonmember = -member
    f = hdc.bundle_findings(ks, member, nonmember, dims=(1024,))
    assert f["k_max"] == 4 and f["z95"] == hdc.Z95
    assert f["member_low"] == pytest.approx(1.05) and f["outsider_high"] == pytest.approx(-1.05)
    assert f["k_meet_1024"] == pytest.approx(1024 / 1.645**2)
    with pytest.raises(ValueError, match="shape"):
        hdc.bundle_findings(ks, member[:2], nonmember[:2])


class _ByDimension:
    def __init__(self, largest, total, headroom):
        self.largest_gain, self.total = largest, total
        self.largest_gain_has_most_headroom = headroom


def test_capacity_findings_judge_the_snr_against_the_4_recognition_needs():
    gains = pd.DataFrame({"K": [3, 5, 4], "dim": [512, 4096, 512]})
    by_dim = _ByDimension({"a": "SALAD", "b": "CosPlace", "c": "SALAD"}, (7, 20), False)
    f = hdc.capacity_findings(gains, 9.5, by_dim)
    assert (f["k_min"], f["k_paper"], f["n_small"]) == (3, 5, 512)
    assert f["theory_snr"] == pytest.approx(np.sqrt(512 / 5), rel=0.01)
    assert (f["snr_verdict"], f["top"], f["headroom"]) == (
        "more than twice",
        ["CosPlace", "SALAD"],
        "not always the one",
    )
    assert (f["small_wins"], f["small_pairs"]) == (7, 20)
    assert hdc.capacity_findings(gains, 5.0, by_dim)["snr_verdict"] == "above"
    assert hdc.capacity_findings(gains, 3.0, by_dim)["snr_verdict"] == "below"


def _checks(unbound=1.0):
    return {
        "cos(bundle(a, b), a)": 0.71,
        "cos(bundle(a, b), c)": 0.01,
        "cos(bind(a, b), a)": -0.02,
        "cos(bind(bind(a, b), b), a)  (unbinding)": unbound,
        "cos(permute(a), a)": 0.005,
        "cos(permute(permute(a), -1), a)": 1.0,
    }


def test_operation_findings_measure_in_noise_standard_deviations():
    f = hdc.operation_findings(_checks(), dim=10_000)
    assert f["noise"] == pytest.approx(0.01) and f["unrelated_sd"] == pytest.approx(2.0)
    assert (f["bundle_a"], f["bundle_c"], f["undone"]) == (0.71, 0.01, "exactly")
    assert hdc.operation_findings(_checks(0.99), dim=10_000)["undone"] == "to 0.990000"


def test_the_random_vector_figures_draw():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rng = np.random.default_rng(0)
    cosines = {n: rng.normal(0, 1 / np.sqrt(n), 500) for n in (64, 256)}
    fig = hl.report.random_vectors.cosine_density_figure(cosines)
    assert [ax.get_title() for ax in fig.axes[:2]] == ["n = 64", "n = 256"]
    fig = hl.report.random_vectors.tail_bound_figure(cosines, [64, 256], np.linspace(0, 0.3, 9))
    assert len(fig.axes[0].lines) == 4  # simulated and bound per dimension
    ks = np.array([1, 2, 4])
    sims = {64: (rng.random((3, 10)), rng.random((3, 10)))}
    fig = hl.report.random_vectors.bundle_cosine_figure(ks, sims)
    assert fig.axes[0].get_title() == "n = 64 dimensions"
    with pytest.raises(ValueError, match="1 to 3"):
        hl.report.random_vectors.tail_bound_figure(cosines, [], np.linspace(0, 0.3, 9))
    plt.close("all")
