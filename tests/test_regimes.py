"""Tests of hopslite.experiments.chapters.hops_regimes: the extended descriptor model and its sweeps."""

import numpy as np
import pytest

import hopslite as hl
from hopslite.experiments import diagnostics
from hopslite.experiments.chapters import hops_regimes as R
from hopslite.experiments.scaling import sample_descriptor_model

SIG = dict(sigma_place=1.0, sigma_shift=1.0, sigma_noise=2.0)


def _corr(a, b):
    return float(np.corrcoef(a.ravel(), b.ravel())[0, 1])


# -- the model ------------------------------------------------------------------------
def _base_model_draws(m, k, n, seed, sigma_place, sigma_shift, sigma_noise, query_shift=True):
    """The descriptor model's draws written out: places, K + 1 shifts, K noises, the query noise."""
    rng = np.random.default_rng(seed)
    scale = np.float32(1 / np.sqrt(n))

    def gauss(shape, sigma):
        return rng.standard_normal(shape, dtype=np.float32) * np.float32(sigma) * scale

    places = gauss((m, n), sigma_place)
    shifts = gauss((k + 1, 1, n), sigma_shift)
    refs = places[None] + shifts[:k] + gauss((k, m, n), sigma_noise)
    queries = places + gauss((m, n), sigma_noise)
    return refs, queries + shifts[k] if query_shift else queries


@pytest.mark.parametrize("query_shift", [True, False])
def test_neutral_factors_draw_the_base_model_and_scaling_calls_it(query_shift):
    expected = _base_model_draws(40, 3, 16, 7, **SIG, query_shift=query_shift)
    ours = R.sample_regime_model(
        40, 3, 16, seed=7, query_shift=query_shift, rho=0.0, duplicate=0.0, **SIG
    )
    base = sample_descriptor_model(40, 3, 16, seed=7, query_shift=query_shift, **SIG)
    for a, b, c in zip(ours, base, expected):
        assert a.dtype == np.float32 and np.array_equal(a, c) and np.array_equal(b, c)


def test_each_factor_keeps_the_base_draws_before_its_own():
    # the factors' draws come after the base ones: the shifts (drawn second) never change
    base_refs, _ = _base_model_draws(30, 3, 8, 2, **SIG)
    for factor in (dict(rho=0.5), dict(duplicate=0.5), dict(difficulty=0.5), dict(d_eff=4)):
        refs, _ = R.sample_regime_model(30, 3, 8, seed=2, **SIG, **factor)
        assert not np.array_equal(refs, base_refs), factor
    # difficulty's draw follows rho's and duplicate's: with rho and duplicate neutral it is unchanged
    a = R.sample_regime_model(30, 3, 8, seed=2, difficulty=0.5, **SIG)
    b = R.sample_regime_model(30, 3, 8, seed=2, difficulty=0.5, rho=0.0, duplicate=0.0, **SIG)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_shapes():
    refs, queries = R.sample_regime_model(
        30,
        5,
        12,
        duplicate=0.5,
        n_duplicates=3,
        difficulty=0.5,
        rho=0.3,
        d_eff=4,
        noise_spread=0.5,
        query_rho=0.2,
    )
    assert refs.shape == (5, 30, 12) and queries.shape == (30, 12)
    assert refs.dtype == queries.dtype == np.float32


def _noise(**factors):
    """Reference and query noise of the model: the draws minus place and shift."""
    kw = dict(sigma_place=0.0, sigma_shift=0.0, sigma_noise=1.0, query_shift=False)
    refs, queries = R.sample_regime_model(400, 4, 64, seed=3, **kw, **factors)
    return refs, queries


def test_rho_sets_the_noise_correlation_between_references():
    refs, _ = _noise(rho=0.0)
    assert abs(_corr(refs[0], refs[1])) < 0.03
    refs, queries = _noise(rho=0.6)
    for k, j in [(0, 1), (1, 3), (2, 3)]:
        assert _corr(refs[k], refs[j]) == pytest.approx(0.6, abs=0.03)
    assert abs(_corr(refs[0], queries)) < 0.03  # the query stays independent
    assert refs.var() == pytest.approx(1 / 64, rel=0.05)  # same noise energy


def test_rho_one_makes_references_identical_up_to_the_shift():
    refs, queries = R.sample_regime_model(200, 3, 32, rho=1.0, seed=1, **SIG)
    diff = refs[1] - refs[0]
    assert np.allclose(diff, diff[0], atol=1e-5)  # the same vector for every place: s_1 - s_0
    refs0, queries0 = R.sample_regime_model(
        200, 3, 32, rho=1.0, seed=1, sigma_place=1.0, sigma_shift=0.0, sigma_noise=2.0
    )
    assert np.allclose(refs0[0], refs0[2], atol=1e-6)
    truth = np.arange(200)
    single = hl.recall_at_n(hl.SingleReference(refs0[0]).rank(queries0), truth, n=(1,))[1]
    hops = hl.recall_at_n(hl.HOPS(refs0).rank(queries0), truth, n=(1,))[1]
    pooling = hl.recall_at_n(hl.Pooling(refs0).rank(queries0), truth, n=(1,))[1]
    assert hops == single == pooling


def test_duplicate_couples_only_the_group():
    refs, _ = _noise(duplicate=0.8, n_duplicates=3)
    assert _corr(refs[0], refs[1]) == pytest.approx(0.8, abs=0.03)
    assert _corr(refs[1], refs[2]) == pytest.approx(0.8, abs=0.03)
    assert abs(_corr(refs[0], refs[3])) < 0.03


def test_query_rho_couples_the_query_to_set_zero_only():
    refs, queries = _noise(query_rho=0.5)
    assert _corr(refs[0], queries) == pytest.approx(np.sqrt(0.5), abs=0.03)
    assert abs(_corr(refs[1], queries)) < 0.03
    assert queries.var() == pytest.approx(1 / 64, rel=0.05)


def test_noise_spread_orders_the_sets_and_keeps_the_energy():
    w = R.noise_scales(4, 0.5)
    assert np.all(np.diff(w) > 0) and np.mean(w**2) == pytest.approx(1.0)
    assert np.array_equal(R.noise_scales(4, 0.0), np.ones(4)) and np.array_equal(
        R.noise_scales(1, 2.0), [1.0]
    )
    refs, _ = _noise(noise_spread=0.5)
    assert np.sqrt(refs.var(axis=(1, 2)) * 64) == pytest.approx(w, rel=0.05)


def test_d_eff_confines_the_place_signal_with_the_same_energy():
    refs, queries = R.sample_regime_model(
        300, 2, 64, d_eff=8, sigma_noise=0.0, sigma_shift=0.0, seed=2
    )
    assert np.all(queries[:, 8:] == 0)
    assert np.mean(np.sum(queries**2, axis=1)) == pytest.approx(1.0, rel=0.1)
    assert diagnostics.participation_ratio(queries) <= 8


def test_difficulty_scales_each_place_in_every_condition():
    refs, queries = R.sample_regime_model(
        500, 3, 64, difficulty=0.8, sigma_noise=0.0, sigma_shift=0.0, seed=4
    )
    norms = np.linalg.norm(refs, axis=2)  # (K, M): the same scale a_i in every condition
    assert np.allclose(norms[0], norms[1]) and np.allclose(
        norms[0], np.linalg.norm(queries, axis=1)
    )
    assert np.std(np.log(norms[0])) > 0.6
    assert np.mean(norms[0] ** 2) == pytest.approx(1.0, rel=0.25)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(rho=1.5), "rho must be a number in \\[0, 1\\]"),
        (dict(query_rho=-0.1), "query_rho"),
        (dict(duplicate=0.5, n_duplicates=1), "n_duplicates must be >= 2"),
        (dict(duplicate=0.5, n_duplicates=9), "n_duplicates must be <= 3"),
        (dict(d_eff=100), "d_eff must be <= 16"),
        (dict(noise_spread=-1), "noise_spread must be a finite number >= 0"),
        (dict(difficulty=np.nan), "difficulty"),
        (dict(sigma_noise=-2), "sigma_noise"),
    ],
)
def test_model_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        R.sample_regime_model(10, 3, 16, **kwargs)


def test_evaluate_references_agrees_with_the_maps():
    refs, queries = R.sample_regime_model(120, 3, 32, seed=5, **SIG)
    out = R.evaluate_references(refs, queries)
    assert list(out) == list(R.QUANTITIES)
    truth = np.arange(120)
    for key, cls in [("hops", hl.HOPS), ("pooling", hl.Pooling)]:
        assert out[key] == pytest.approx(
            100 * hl.recall_at_n(cls(refs).rank(queries), truth, n=(1,))[1]
        )
    dmat = hl.DistanceMatrixAggregation(refs, "mean").rank(queries)
    assert out["dmat mean"] == pytest.approx(100 * hl.recall_at_n(dmat, truth, n=(1,))[1])
    best = max(hl.recall_at_n(hl.SingleReference(r).rank(queries), truth, n=(1,))[1] for r in refs)
    assert out["best single"] == pytest.approx(100 * best)
    assert out["hops - pooling"] == pytest.approx(out["hops"] - out["pooling"])
    with pytest.raises(ValueError, match=">= 2 sets"):
        R.evaluate_references(refs[:1], queries)
    with pytest.raises(ValueError, match="queries"):
        R.evaluate_references(refs, queries[:, :5])


def test_evaluate_conditions_agrees_with_the_multi_reference_table():
    refs, queries = R.sample_regime_model(150, 3, 32, seed=6, **SIG)
    descs = {"a": refs[0], "b": refs[1], "c": refs[2], "q": queries}
    frame = R.evaluate_conditions(descs, tolerance=1)
    table = hl.multi_reference_table(descs, 1)
    for q in descs:
        assert frame.loc[q, "hops"] == pytest.approx(table.recall.loc["HOPS", q])
        assert frame.loc[q, "pooling"] == pytest.approx(table.recall.loc["Pooling", q])
        assert frame.loc[q, "dmat mean"] == pytest.approx(table.recall.loc["dMat mean", q])
        assert frame.loc[q, "best single"] == pytest.approx(table.best_single[q])
    assert set(frame.n_references) == {3}
    sub = R.evaluate_conditions(descs, 1, queries=["q"], references=["a", "b", "q"])
    assert list(sub.index) == ["q"] and sub.loc["q", "n_references"] == 2
    with pytest.raises(ValueError, match="unknown condition"):
        R.evaluate_conditions(descs, queries=["zz"])
    with pytest.raises(ValueError, match="needs >= 2"):
        R.evaluate_conditions(descs, references=["a", "q"])


# -- the sweep ------------------------------------------------------------------------
def test_sweep_factor_shape_and_what_rho_does():
    base = dict(n_places=120, n_sets=3, dim=32, **SIG)
    df = R.sweep_factor("rho", [0.0, 0.95], base=base, seeds=(0, 1))
    assert list(df.columns) == ["factor", "value", "quantity", "mean", "sd", "n_seeds"]
    assert len(df) == 2 * len(R.QUANTITIES) and set(df.n_seeds) == {2}
    gap = df[df.quantity == "hops - pooling"].set_index("value")["mean"]
    corr = df[df.quantity == "margin correlation"].set_index("value")["mean"]
    assert corr[0.95] > corr[0.0] + 0.5  # the measured error correlation follows rho
    assert abs(gap[0.95]) < abs(gap[0.0])  # correlated errors close the gap between the two
    one = R.sweep_factor("d_eff", [8], base=base, seeds=(3,))
    assert set(one.sd) == {0.0}
    # the same seeds for every value: a sweep is a function of its arguments
    again = R.sweep_factor("rho", [0.95], base=base, seeds=(0, 1))
    assert np.allclose(again["mean"].to_numpy(), df[df.value == 0.95]["mean"].to_numpy())


@pytest.mark.parametrize(
    "args, match",
    [
        (("nope", [0.1]), "unknown factor"),
        (("rho", []), "values is empty"),
        (("rho", [0.1], dict(base=dict(R.BASE_MODEL, rho=0.2))), "base must not set 'rho'"),
        (("rho", [0.1], dict(seeds=())), "seeds is empty"),
        (("rho", [2.0]), "rho must be"),
    ],
)
def test_sweep_errors(args, match):
    factor, values, *kw = args
    with pytest.raises(ValueError, match=match):
        R.sweep_factor(factor, values, **(kw[0] if kw else {}))


# -- transforms -----------------------------------------------------------------------
def test_center_and_whiten():
    rng = np.random.default_rng(8)
    descs = {
        c: (rng.standard_normal((60, 10)) * np.arange(1, 11) + 3).astype(np.float32) for c in "abc"
    }
    centred = R.center_conditions(descs)
    assert all(np.allclose(x.mean(axis=0), 0, atol=1e-5) for x in centred.values())
    fit_on = (rng.standard_normal((5000, 10)) * np.arange(1, 11) + 3).astype(np.float32)
    mean, proj = R.fit_whitening(fit_on, 4)
    assert mean.shape == (10,) and proj.shape == (10, 4)
    white = R.whiten({"x": fit_on}, mean, proj)["x"]
    assert np.allclose(np.cov(white.T), np.eye(4), atol=0.02)
    assert np.allclose(
        np.abs(proj[[9, 8, 7, 6], [0, 1, 2, 3]]), 1 / np.arange(10, 6, -1), atol=0.01
    )  # largest axes
    wide = rng.standard_normal((5, 10)).astype(np.float32)  # fewer rows than dimensions: SVD path
    assert R.fit_whitening(wide, 4)[1].shape == (10, 4)
    with pytest.raises(ValueError, match="dim must be <= 4"):
        R.fit_whitening(wide, 5)
    with pytest.raises(ValueError, match="fewer than dim"):
        R.fit_whitening(np.outer(rng.standard_normal(50), np.ones(10)), 3)
    with pytest.raises(ValueError, match="mean has shape"):
        R.whiten(descs, mean[:3], proj)
    with pytest.raises(ValueError, match="descriptors\\['a'\\]"):
        R.whiten({"a": wide[:, :7]}, mean, proj)


def test_evaluate_without_removes_conditions_as_queries_and_references():
    refs, queries = R.sample_regime_model(100, 4, 32, seed=9, duplicate=0.9, n_duplicates=2, **SIG)
    descs = {"a": refs[0], "b": refs[1], "c": refs[2], "d": refs[3], "q": queries}
    frame = R.evaluate_without(descs, 0, {"all": [], "no b": ["b"], "no a, b": ["a", "b"]})
    assert list(frame.index.get_level_values("variant").unique()) == ["all", "no b", "no a, b"]
    assert "b" not in frame.loc["no b"].index and list(frame.loc["no a, b"].index) == [
        "c",
        "d",
        "q",
    ]
    alone = R.evaluate_conditions({c: x for c, x in descs.items() if c != "b"})
    assert np.allclose(frame.loc["no b"].to_numpy(), alone.to_numpy())
    assert frame.loc[("all", "q"), "duplicate level"] > frame.loc[("no b", "q"), "duplicate level"]
    with pytest.raises(ValueError, match="without\\['x'\\] has unknown"):
        R.evaluate_without(descs, 0, {"x": ["zz"]})
    with pytest.raises(ValueError, match="without is empty"):
        R.evaluate_without(descs, 0, {})
    with pytest.raises(ValueError, match="in variant 'few'"):
        R.evaluate_without(descs, 0, {"few": ["a", "b", "c"]})


def test_world_findings_per_variant_and_world():
    import pandas as pd

    variants = list(R.URBAN_VARIANTS)
    index = pd.MultiIndex.from_tuples(
        [("urban", v) for v in variants] + [("railway", "all"), ("forest", "all")]
    )
    summary = pd.DataFrame(
        {"hops_wins": [1, 2, 3, 4, 5, 0, 6], "queries": [6, 5, 4, 6, 6, 4, 6]}, index=index
    ).assign(duplicate=[0.9, 0.5, 0.4, 0.1, 0.2, 0.3, 0.6])
    f = R.world_findings(summary)
    assert (f["urban_all"], f["urban_wo2s"], f["urban_whitened"]) == ("1/6", "3/4", "5/6")
    assert f["urban_wo2_dup"] == 0.5 and (f["railway_wins"], f["forest_wins"]) == ("0/4", "6/6")


def test_rank_findings_compares_signs():
    import pandas as pd

    rank = pd.DataFrame(
        {"worlds (query conditions)": [0.2, -0.7, 0.1], "model (sweep points)": [0.5, 0.3, 0.4]},
        index=["a", "b", "c"],
    )
    f = hl.report.hops_regimes.rank_findings(rank, ["a", "b", "c"])
    assert f["rank_strongest"] == "b" and f["rank_strongest_value"] == -0.7
    assert (f["rank_same"], f["rank_same_list"], f["rank_opposite"]) == (2, "a and c", "b")
    rank["model (sweep points)"] = [-1.0, 1.0, -1.0]
    assert hl.report.hops_regimes.rank_findings(rank, ["a", "b", "c"])["rank_same_list"] == "none"


def test_repair_findings_reads_sources_and_repair():
    import pandas as pd

    shares = pd.DataFrame({"x": [80.0, 10.0], "y": [20.0, 90.0]}, index=["dusk", "night"])
    repair = pd.DataFrame(
        {"dusk": [50.0, 30.0, 55.0, 60.0], "night": [20.0, 25.0, 24.0, 22.0]},
        index=["best single", "pooling", "standardised pooling", "HOPS"],
    )
    f = R.repair_findings(shares, repair)
    assert (f["dusk_top_set"], f["dusk_top_share"], f["night_top_set"]) == ("x", 80.0, "y")
    assert f["night_standardised_pooling"] == 24.0 and f["dusk_best_single"] == 50.0
    assert (f["repaired"], f["std_beats_hops"]) == ("1/2", "1/2")


def test_agreement_findings_in_the_worlds_range():
    import pandas as pd

    world = pd.DataFrame({"margin correlation": [0.2, 0.4], "hops - pooling": [1.0, -2.0]})
    model = pd.DataFrame(
        {"margin correlation": [0.1, 0.3, 0.35, 0.9], "hops - pooling": [-5.0, 2.0, 3.0, -1.0]}
    )
    f = hl.report.hops_regimes.agreement_findings(model, world)
    assert f["margin_range"] == "0.20 to 0.40" and f["model_share"] == 100.0
    assert f["world_share"] == 50.0 and f["who_wins"] == "disagree"
    far = model.assign(**{"margin correlation": 0.95})
    assert np.isnan(hl.report.hops_regimes.agreement_findings(far, world)["model_share"])
