import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.experiments.reduction import (
    best_single_reference,
    dims_between,
    fit_pca,
    pca_project,
    pool_grid_cells,
    projection_sweep,
    reference_margins,
    refined_sweep,
    smallest_matching_dim,
)


def _world(rng, m=60, d=128, conditions=("a", "b", "c", "d"), noise=(0.6, 0.9, 1.2, 1.5)):
    """Places = random directions; condition k adds noise of its own size."""
    places = rng.standard_normal((m, d))
    return {
        c: (places + s * rng.standard_normal((m, d))).astype(np.float32)
        for c, s in zip(conditions, noise)
    }


def test_best_single_hand_computed():
    q = np.eye(3)
    desc = {"q": q, "bad": np.roll(q, 1, axis=0), "good": q + 0.01}
    assert best_single_reference(desc, "q") == ("good", 1.0)
    assert best_single_reference(desc, "q", tolerance=1)[1] == 1.0
    with pytest.raises(ValueError, match="query must name conditions"):
        best_single_reference(desc, "nope")


def test_full_dimension_agrees_with_multi_reference_table(rng):
    desc = _world(rng)
    sweep = projection_sweep(
        desc, queries=["d"], dims=[128], seeds=[0, 1], tolerance=0, dataset="toy"
    )
    table = hl.multi_reference_table(desc, tolerance=0, queries=["d"], methods=("single", "hops"))
    full = sweep[sweep["seed"] == 0].set_index("method")["recall"] * 100
    assert full["HOPS"] == pytest.approx(table.recall.loc["HOPS", "d"])
    assert full["best single"] == pytest.approx(table.best_single["d"])
    assert not sweep["projected"].any() and set(sweep["reference"]) == {"a", "all others"}


def test_same_matrix_for_references_and_queries(rng):
    """A reference set identical to the queries stays a perfect match in every dimension."""
    x = rng.standard_normal((40, 64)).astype(np.float32)
    desc = {"q": x, "copy": x.copy(), "other": rng.standard_normal((40, 64))}
    sweep = projection_sweep(desc, queries="q", dims=[4, 16, 64], seeds=[0, 1, 2])
    best = sweep[sweep["method"] == "best single"]
    assert (best["reference"] == "copy").all() and (best["recall"] == 1.0).all()
    assert best["projected"].tolist() == [True] * 6 + [False] * 3


def test_sweep_shape_and_recall_falls_with_dimension(rng):
    desc = _world(rng, m=80, d=256)
    sweep = projection_sweep(
        desc, queries=["c", "d"], dims=[8, 256], seeds=[0, 1], all_singles=True
    )
    assert len(sweep) == 2 * 2 * 2 * (2 + 3)
    mean = sweep.groupby(["query", "method", "dim"])["recall"].mean()
    for q in ["c", "d"]:
        assert mean[(q, "HOPS", 8)] < mean[(q, "HOPS", 256)]
        assert mean[(q, "HOPS", 256)] >= mean[(q, "best single", 256)]


def test_smallest_matching_dim_hand_computed():
    rows = []
    curves = {
        "best single": {16: 0.2, 32: 0.5, 64: 0.7, 128: 0.8},
        "HOPS": {16: 0.5, 32: 0.85, 64: 0.79, 128: 0.9},
    }
    for method, curve in curves.items():
        for dim, r in curve.items():
            rows.append(
                {
                    "dataset": "toy",
                    "query": "q",
                    "dim": dim,
                    "seed": 0,
                    "method": method,
                    "recall": r,
                    "full_dim": 128,
                }
            )
    out = smallest_matching_dim(pd.DataFrame(rows))
    # 32 matches (0.85 >= 0.8) but 64 dips below (0.79): the answer is 128, 0 % reduction
    assert out.loc[("toy", "q"), "smallest_dim"] == 128
    assert out.loc[("toy", "q"), "reduction_percent"] == 0.0
    rows[6]["recall"] = 0.8  # rows 4-7 are HOPS at 16-128: HOPS at 64 now matches exactly
    out = smallest_matching_dim(pd.DataFrame(rows))
    assert out.loc[("toy", "q"), "smallest_dim"] == 32
    assert out.loc[("toy", "q"), "reduction_percent"] == 75.0


def test_smallest_matching_dim_never_and_errors():
    rows = [
        {"dataset": "", "query": "q", "dim": 8, "seed": 0, "method": m, "recall": r, "full_dim": 8}
        for m, r in (("best single", 0.9), ("HOPS", 0.5))
    ]
    assert np.isnan(smallest_matching_dim(pd.DataFrame(rows)).iloc[0]["smallest_dim"])
    with pytest.raises(ValueError, match="not a method"):
        smallest_matching_dim(pd.DataFrame(rows), method="pooling")
    with pytest.raises(ValueError, match="no full-dimension"):
        smallest_matching_dim(pd.DataFrame(rows).assign(full_dim=16))


def test_sweep_validation(rng):
    with pytest.raises(TypeError, match="mapping"):
        projection_sweep([np.ones((3, 2))])
    with pytest.raises(ValueError, match="at least 2"):
        projection_sweep({"a": np.ones((3, 2))})
    with pytest.raises(
        ValueError,
        match=r"descriptors\['b'\] has 4 places \(rows\); expected 3 like descriptors\['a'\]",
    ):
        projection_sweep({"a": rng.random((3, 2)), "b": rng.random((4, 2))})
    two = {"a": rng.random((5, 3)), "b": rng.random((5, 3))}
    only = projection_sweep(two, "a", dims=[2, 3], seeds=[0], methods="best single")
    assert set(only["method"]) == {"best single"} and len(only) == 2
    with pytest.raises(ValueError, match="methods must be"):
        projection_sweep(two, methods=["pooling"])
    with pytest.raises(ValueError, match="dims must be >= 1"):
        projection_sweep({"a": rng.random((3, 2)), "b": rng.random((3, 2))}, dims=[0])


@pytest.mark.parametrize("n, d", [(50, 12), (8, 30)])  # the scatter and the Gram route
def test_fit_pca_matches_sklearn(rng, n, d):
    from sklearn.decomposition import PCA

    x = rng.standard_normal((n, d)) * np.linspace(3, 0.5, d) + 2.0
    mean, comps = fit_pca(x, 5)
    assert mean.shape == (d,) and comps.shape == (5, d) and comps.dtype == np.float32
    np.testing.assert_allclose(mean, x.mean(axis=0), rtol=1e-5)
    np.testing.assert_allclose(comps @ comps.T, np.eye(5), atol=1e-5)
    ref = PCA(n_components=5).fit(x).components_
    np.testing.assert_allclose(
        np.abs(np.sum(comps * ref, axis=1)), 1, atol=1e-4
    )  # same axes up to sign
    assert (comps[np.arange(5), np.abs(comps).argmax(axis=1)] > 0).all()
    z = pca_project(x, mean, comps)
    np.testing.assert_allclose(
        z,
        PCA(n_components=5).fit_transform(x) * np.sign(np.sum(comps * ref, axis=1)),
        rtol=1e-3,
        atol=1e-4,
    )
    assert np.all(np.diff(z.var(axis=0)) <= 1e-6)  # decreasing variance


def test_fit_pca_validation(rng):
    x = rng.standard_normal((6, 4))
    with pytest.raises(ValueError, match="dim must be <= 4"):
        fit_pca(x, 5)
    with pytest.raises(ValueError, match="dim must be <= 2"):
        fit_pca(x[:3], 3)
    with pytest.raises(ValueError, match="at least 2 rows"):
        fit_pca(x[:1], 1)
    mean, comps = fit_pca(x, 2)
    with pytest.raises(ValueError, match="expected 4"):
        pca_project(np.ones((2, 3)), mean, comps)
    with pytest.raises(ValueError, match=r"mean must have shape \(4,\)"):
        pca_project(x, mean[:3], comps)


def test_sweep_equals_one_projection_per_dimension(rng):
    """The sweep slices one projection per seed; it must equal projecting with each (o, seed) matrix."""
    g_big, g_small = hl.gaussian_projection(64, 40, seed=5), hl.gaussian_projection(64, 9, seed=5)
    np.testing.assert_array_equal(g_big[:9], g_small)  # the property the sweep relies on
    desc = _world(rng, m=50, d=64)
    sweep = projection_sweep(desc, queries=["c"], dims=[9, 40, 64], seeds=[5, 6])
    for o in (9, 40):
        for seed in (5, 6):
            g = hl.gaussian_projection(64, o, seed=seed)
            p = {c: hl.project(x, g) for c, x in desc.items()}
            truth = np.arange(50)
            hops = hl.recall_at_n(hl.HOPS([p[c] for c in "abd"]).rank(p["c"]), truth, n=1)[1]
            got = sweep.query("dim == @o and seed == @seed and method == 'HOPS'")["recall"].item()
            assert got == pytest.approx(hops)
    assert sweep["dim"].tolist() == sorted(sweep["dim"].tolist())  # rows by dimension


def test_dims_between():
    assert dims_between(64, 128, 4) == [76, 91, 108]
    assert dims_between(1024, 2560, 1) == [2048]
    assert dims_between(10, 11, 2) == []
    fine = dims_between(100, 400, 16)
    assert len(fine) == 31 and fine[0] == 104 and fine[-1] == 383
    ratios = np.diff(np.log2(fine))
    assert np.allclose(ratios, 1 / 16, atol=0.02)
    with pytest.raises(ValueError, match="0 < low < high"):
        dims_between(8, 8, 4)
    with pytest.raises(ValueError, match="per_octave must be >= 1"):
        dims_between(8, 16, 0)


def test_refined_sweep_finds_the_crossing_between_coarse_dims(rng):
    # places in a 16-D subspace of 256 D, noisy references, cleaner queries: HOPS averages the
    # references' noise and matches the full-size best single set well below 256 dimensions
    m, d, k = 200, 256, 16
    places = rng.standard_normal((m, k)) @ np.linalg.qr(rng.standard_normal((d, k)))[0].T
    desc = {
        c: (places + s * np.sqrt(k / d) * rng.standard_normal((m, d))).astype(np.float32)
        for c, s in zip("abcd", (1.8, 1.8, 1.8, 0.6))
    }
    coarse_dims = [16, 64, 256]
    sweep = refined_sweep(desc, queries=["d"], dims=coarse_dims, seeds=[0, 1], per_octave=4)
    coarse = smallest_matching_dim(sweep[~sweep["refined"]]).iloc[0]
    fine = smallest_matching_dim(sweep).iloc[0]
    assert coarse["smallest_dim"] in coarse_dims and coarse["smallest_dim"] > 16
    refined = sweep[sweep["refined"]]
    assert set(refined["method"]) == {"HOPS"} and not refined.empty
    lo = max(
        [o for o in coarse_dims if o < coarse["smallest_dim"]], default=coarse["smallest_dim"] / 2
    )
    assert refined["dim"].between(lo, coarse["smallest_dim"]).all()
    # the fine answer is within the coarse bracket, and brackets it to a quarter octave
    assert lo < fine["smallest_dim"] <= coarse["smallest_dim"]
    assert fine["dim_below"] < fine["smallest_dim"] <= fine["dim_below"] * 2**0.25 + 1
    mean = sweep[sweep["method"] == "HOPS"].groupby("dim")["recall"].mean()
    assert mean[fine["dim_below"]] < fine["target_recall"] <= mean[fine["smallest_dim"]]


def test_pool_grid_cells_by_hand():
    # 2 channels x 2 x 4 cells, channel by channel, row by row
    x = np.arange(16, dtype=np.float32)[None] + 1
    out = pool_grid_cells(x, (2, 4), (1, 2))
    manual = np.array(
        [(1 + 2 + 5 + 6) / 4, (3 + 4 + 7 + 8) / 4, (9 + 10 + 13 + 14) / 4, (11 + 12 + 15 + 16) / 4]
    )
    np.testing.assert_allclose(out[0], manual / np.linalg.norm(manual), rtol=1e-6)
    np.testing.assert_allclose(
        pool_grid_cells(x, (2, 4), (2, 4))[0], x[0] / np.linalg.norm(x), rtol=1e-6
    )
    with pytest.raises(ValueError, match="must divide"):
        pool_grid_cells(x, (2, 4), (1, 3))
    with pytest.raises(ValueError, match="not a multiple"):
        pool_grid_cells(np.ones((1, 10)), (2, 4), (1, 2))
    with pytest.raises(ValueError, match="all zero"):
        pool_grid_cells(np.array([[1, -1, 1, -1.0]]), (1, 4), (1, 1))


def test_reference_margins_hand_computed():
    # place i of every set points along axis i; the query set blurs places 0 and 1 together
    eye = np.eye(4, dtype=np.float32)
    query = eye.copy()
    query[0] = [1.0, 0.9, 0.0, 0.0]
    a = eye.copy()
    b = eye.copy()
    b[1] = [0.0, 1.0, 0.0, 1.0]  # set b's places 1 and 2 lean toward place 3
    b[2] = [0.0, 0.0, 1.0, 0.5]
    out = reference_margins({"q": query, "a": a, "b": b}, "q").iloc[0]
    assert out["best single"] == "a"  # both find every place; the first of equal recalls
    cos_q0 = 1.0 / np.sqrt(1.81)
    single = [cos_q0 - 0.9 * cos_q0, 1.0, 1.0, 1.0]  # margins of the four queries against a
    signatures = a + b
    s = signatures / np.linalg.norm(signatures, axis=1, keepdims=True)
    qn = query / np.linalg.norm(query, axis=1, keepdims=True)
    sims = qn @ s.T
    fused = [sims[i, i] - np.delete(sims[i], i).max() for i in range(4)]
    assert out["median margin: best single"] == pytest.approx(np.median(single), abs=1e-6)
    assert out["median margin: HOPS"] == pytest.approx(np.median(fused), abs=1e-6)
    assert np.array(fused) - np.array(single) == pytest.approx(
        [0.0703, -0.1056, -0.0299, -0.4472], abs=1e-3
    )
    assert out["HOPS margin larger (%)"] == 25.0  # only query 0's margin grows


def test_reference_margins_fusion_widens_independent_noise(rng):
    places = rng.standard_normal((200, 64))
    sets = {c: places + 1.2 * rng.standard_normal((200, 64)) for c in ["q", "a", "b", "c"]}
    out = reference_margins(sets, "q", tolerance=1, dataset="toy").iloc[0]
    assert out["dataset"] == "toy" and out["query"] == "q"
    assert out["median margin: HOPS"] > out["median margin: best single"]
    assert out["HOPS margin larger (%)"] > 50


def test_reference_margins_needs_three_conditions(rng):
    x = rng.standard_normal((10, 8))
    with pytest.raises(ValueError, match="two references"):
        reference_margins({"q": x, "a": x})
    with pytest.raises(ValueError):
        reference_margins({"q": x, "a": x, "b": x}, "nope")


@pytest.mark.parametrize("sweep", [projection_sweep, refined_sweep])
def test_cached_sweep_equals_the_computed_one_and_is_read_back(rng, monkeypatch, sweep):
    import hopslite.experiments.reduction as reduction

    desc = _world(rng)
    kwargs = dict(queries=["d"], dims=[16, 64, 128], seeds=[0, 1], tolerance=1, dataset="w")
    computed = sweep(desc, **kwargs)
    first = sweep(desc, cache=True, **kwargs)
    pd.testing.assert_frame_equal(first, computed, check_exact=True)
    calls = []
    original = reduction._recall
    monkeypatch.setattr(
        reduction, "_recall", lambda *a: calls.append(a) or original(*a)
    )  # counts the recalls measured
    again = sweep(desc, cache=True, **kwargs)
    pd.testing.assert_frame_equal(again, computed, check_exact=True)
    assert calls == []  # read back, not measured again
    changed = {**desc, "a": desc["a"][::-1].copy()}  # other references: another entry
    other = sweep(changed, cache=True, **kwargs)
    assert calls  # measured
    pd.testing.assert_frame_equal(other, sweep(changed, **kwargs), check_exact=True)
