import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.experiments import scaling, theory


def test_sample_descriptor_model_shapes_and_structure():
    refs, queries = scaling.sample_descriptor_model(
        50, 3, 2000, sigma_place=1.0, sigma_shift=2.0, sigma_noise=0.5, seed=1
    )
    assert refs.shape == (3, 50, 2000) and queries.shape == (50, 2000)
    assert refs.dtype == np.float32 and queries.dtype == np.float32
    # squared norms concentrate at sp^2 + ss^2 + se^2
    assert np.mean((refs**2).sum(-1)) == pytest.approx(1 + 4 + 0.25, rel=0.05)
    # the shift is shared: places of one condition are correlated, across conditions not
    centred = refs - refs.mean(axis=1, keepdims=True)
    assert np.mean((centred**2).sum(-1)) == pytest.approx(1.25, rel=0.05)
    same = scaling.sample_descriptor_model(50, 3, 2000, seed=1)
    again = scaling.sample_descriptor_model(50, 3, 2000, seed=1)
    np.testing.assert_array_equal(same[0], again[0])
    no_shift = scaling.sample_descriptor_model(
        5, 1, 10, sigma_shift=3.0, query_shift=False, sigma_noise=0.0, seed=0
    )
    diff = no_shift[0][0] - no_shift[1]  # without noise: the reference shift, for every place
    np.testing.assert_allclose(diff, np.broadcast_to(diff[0], diff.shape), atol=1e-6)
    assert np.abs(diff).max() > 0.1


def test_sample_descriptor_model_validates():
    with pytest.raises(ValueError, match="sigma_noise"):
        scaling.sample_descriptor_model(5, 2, 8, sigma_noise=-1.0)
    with pytest.raises(TypeError, match="n_sets"):
        scaling.sample_descriptor_model(5, 2.5, 8)


def test_noiseless_model_is_perfect_and_recall_matches_theory():
    perfect = scaling.simulated_recall_at_1(
        100,
        2,
        64,
        sigma_noise=0.0,
        sigma_shift=1.0,
        query_shift=False,
        methods=list(scaling.METHODS),
    )
    assert perfect == {m: 1.0 for m in scaling.METHODS}
    sim = scaling.simulated_recall_at_1(1000, 4, 256, sigma_noise=2.0, query_shift=False, seed=3)
    pred = theory.predicted_recall_at_1([1, 4], 256, 1000, 1.0, 2.0)
    assert sim["single"] == pytest.approx(pred[0], abs=0.06)
    assert sim["hops"] == pytest.approx(pred[1], abs=0.06)
    assert sim["hops"] > sim["single"]


def test_simulated_recall_subset_of_queries_and_bad_method():
    r = scaling.simulated_recall_at_1(200, 2, 32, n_queries=20, seed=0)
    assert set(r) == {"single", "hops"} and all(0 <= v <= 1 for v in r.values())
    with pytest.raises(ValueError, match="unknown method"):
        scaling.simulated_recall_at_1(20, 2, 8, methods=("nope",))


def test_time_maps_structure_tiny():
    df = scaling.time_maps(n_places=[30, 60], n_sets=[1, 3], dim=16, n_queries=5, repeats=1)
    assert isinstance(df, pd.DataFrame) and len(df) == 2 * 2 * 3
    assert {
        "method",
        "n_places",
        "n_sets",
        "seconds",
        "ms_per_query",
        "memory_bytes",
        "dot_products_per_query",
    } <= set(df.columns)
    assert (df.seconds > 0).all()
    row = df[(df.method == "pooling") & (df.n_places == 60) & (df.n_sets == 3)].iloc[0]
    assert row.memory_bytes == 3 * 60 * 16 * 4 and row.dot_products_per_query == 180
    hops = df[(df.method == "hops") & (df.n_places == 60)]
    assert (hops.memory_bytes == 60 * 16 * 4).all()


def test_scaling_exponent():
    x = np.array([1, 2, 4, 8])
    assert scaling.scaling_exponent(x, 3 * x) == pytest.approx(1.0)
    assert scaling.scaling_exponent(x, np.full(4, 2.0)) == pytest.approx(0.0, abs=1e-12)
    assert scaling.scaling_exponent(x, x**2) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="> 0"):
        scaling.scaling_exponent([1, 2], [0, 1])
    with pytest.raises(ValueError, match="distinct"):
        scaling.scaling_exponent([2, 2], [1, 3])


def test_memory_bytes_hand_computed_and_matches_maps(rng):
    assert scaling.memory_bytes(1000, 5, 512, "hops") == 1000 * 512 * 4
    assert scaling.memory_bytes(1000, 5, 512, "pooling") == 5 * 1000 * 512 * 4
    assert scaling.memory_bytes(1000, 5, 512, "dmat mean", bytes_per_value=1 / 8) == 5 * 1000 * 64
    assert scaling.memory_bytes(1e9, 10, 10752, "pooling") == pytest.approx(
        4.3008e14
    )  # no overflow
    sets = rng.standard_normal((3, 7, 5)).astype(np.float32)
    for method, make in scaling.METHODS.items():
        assert scaling.memory_bytes(7, 3, 5, method) == make(sets).memory_bytes
    with pytest.raises(ValueError, match="unknown method"):
        scaling.memory_bytes(10, 1, 8, "hop")


def test_query_flops():
    assert scaling.query_flops(100, 4, 8, "hops") == 2 * 8 * 100
    assert scaling.query_flops(100, 4, 8, "pooling") == 2 * 8 * 400
    assert scaling.query_flops(100, 4, 8, "dmat mean") == 2 * 8 * 400 + 400
    np.testing.assert_allclose(scaling.query_flops(10, [1, 2], 4, "pooling"), [80, 160])


def test_extrapolate_table():
    df = scaling.extrapolate(
        [10**6, 10**9],
        [1, 10],
        [512],
        methods=("hops", "pooling"),
        flops_per_second=1e10,
        bytes_per_second=1e10,
        ram_bytes=64 * 2**30,
    )
    assert len(df) == 2 * 2 * 2 * 2
    row = df[
        (df.method == "pooling")
        & (df.code == "float32")
        & (df.n_places == 10**6)
        & (df.n_sets == 10)
    ].iloc[0]
    assert row.memory_bytes == 10 * 10**6 * 512 * 4 and row.fits
    assert row.batch_seconds_per_query == pytest.approx(2 * 512 * 10**7 / 1e10)
    assert row.latency_seconds == pytest.approx(row.memory_bytes / 1e10)
    bits = df[(df.code == "1-bit")]
    assert bits.batch_seconds_per_query.isna().all()
    big = df[(df.method == "hops") & (df.code == "float32") & (df.n_places == 10**9)]
    assert not big.fits.any()
    with pytest.raises(ValueError, match="> 0"):
        scaling.extrapolate([10], [1], [8], flops_per_second=0, bytes_per_second=1)


def test_measure_matmul_rate_positive():
    rates = scaling.measure_matmul_rate(dim=32, n_rows=64, n_queries=8, stream_rows=100, repeats=1)
    assert rates["flops_per_second"] > 0 and rates["bytes_per_second"] > 0


def test_empirical_snr_hand_case_and_theory():
    # 3 places, own cosine 1, others 0 and 0.5 or so: hand-computed on unit vectors
    q = np.eye(3, dtype=np.float32)
    r = np.array([[1, 0, 0], [0.6, 0.8, 0], [0, 0, 1]], dtype=np.float32)
    sims = q @ r.T
    own = np.diag(sims)
    off = [np.delete(sims[i], i) for i in range(3)]
    expected = np.mean([own[i] - off[i].mean() for i in range(3)]) / np.sqrt(
        np.mean([o.var() for o in off])
    )
    assert scaling.empirical_snr(q, r) == pytest.approx(expected, rel=1e-6)
    refs, queries = scaling.sample_descriptor_model(
        1500, 4, 512, sigma_noise=2.0, sigma_shift=1.0, query_shift=False, seed=2
    )
    measured = scaling.empirical_snr(queries, hl.bundle(refs))
    assert measured == pytest.approx(float(theory.signature_snr(4, 512, 1.0, 2.0)), rel=0.05)
    with pytest.raises(ValueError, match="same number"):
        scaling.empirical_snr(q, r[:2])


def test_paper_hops_gains_hand_computed_cell():
    from hopslite.experiments import paper

    gains = scaling.paper_hops_gains()
    assert len(gains) == sum(len(t["descriptors"]) for t in paper.MULTI_REFERENCE.values())
    # Nordland, NetVLAD, by hand from Table 2: per query, HOPS minus the best single row
    t = paper.MULTI_REFERENCE["nordland"]["recall"]["NetVLAD"]
    queries = paper.MULTI_REFERENCE["nordland"]["queries"]
    singles = [r for r in t if r not in paper.MULTI_ROWS]
    best = [max(t[r][q] for r in singles if t[r][q] is not None) for q in queries]
    row = gains.loc[("nordland", "NetVLAD")]
    assert row.best_single == pytest.approx(np.mean(best))
    assert row.gain == pytest.approx(np.mean([t["hops"][q] - b for q, b in zip(queries, best)]))
    assert row.dim == 4096
    assert gains.loc[("robotcar", "CosPlace"), "dim"] == 512
