import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.experiments.reduction import (best_single_reference, fit_pca, pca_project, projection_sweep,
                                            smallest_matching_dim)


def _world(rng, m=60, d=128, conditions=("a", "b", "c", "d"), noise=(0.6, 0.9, 1.2, 1.5)):
    """Places = random directions; condition k adds noise of its own size."""
    places = rng.standard_normal((m, d))
    return {c: (places + s * rng.standard_normal((m, d))).astype(np.float32) for c, s in zip(conditions, noise)}


def test_best_single_hand_computed():
    q = np.eye(3)
    desc = {"q": q, "bad": np.roll(q, 1, axis=0), "good": q + 0.01}
    assert best_single_reference(desc, "q") == ("good", 1.0)
    assert best_single_reference(desc, "q", tolerance=1)[1] == 1.0
    with pytest.raises(ValueError, match="queries must name conditions"):
        best_single_reference(desc, "nope")


def test_full_dimension_agrees_with_multi_reference_table(rng):
    desc = _world(rng)
    sweep = projection_sweep(desc, queries=["d"], dims=[128], seeds=[0, 1], tolerance=0, dataset="toy")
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
    sweep = projection_sweep(desc, queries=["c", "d"], dims=[8, 256], seeds=[0, 1], all_singles=True)
    assert len(sweep) == 2 * 2 * 2 * (2 + 3)
    mean = sweep.groupby(["query", "method", "dim"])["recall"].mean()
    for q in ["c", "d"]:
        assert mean[(q, "HOPS", 8)] < mean[(q, "HOPS", 256)]
        assert mean[(q, "HOPS", 256)] >= mean[(q, "best single", 256)]


def test_smallest_matching_dim_hand_computed():
    rows = []
    curves = {"best single": {16: 0.2, 32: 0.5, 64: 0.7, 128: 0.8},
              "HOPS": {16: 0.5, 32: 0.85, 64: 0.79, 128: 0.9}}
    for method, curve in curves.items():
        for dim, r in curve.items():
            rows.append({"dataset": "toy", "query": "q", "dim": dim, "seed": 0, "method": method,
                         "recall": r, "full_dim": 128})
    out = smallest_matching_dim(pd.DataFrame(rows))
    # 32 matches (0.85 >= 0.8) but 64 dips below (0.79): the answer is 128, 0 % reduction
    assert out.loc[("toy", "q"), "smallest_dim"] == 128
    assert out.loc[("toy", "q"), "reduction_percent"] == 0.0
    rows[6]["recall"] = 0.8  # rows 4-7 are HOPS at 16-128: HOPS at 64 now matches exactly
    out = smallest_matching_dim(pd.DataFrame(rows))
    assert out.loc[("toy", "q"), "smallest_dim"] == 32
    assert out.loc[("toy", "q"), "reduction_percent"] == 75.0


def test_smallest_matching_dim_never_and_errors():
    rows = [{"dataset": "", "query": "q", "dim": 8, "seed": 0, "method": m, "recall": r, "full_dim": 8}
            for m, r in (("best single", 0.9), ("HOPS", 0.5))]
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
    with pytest.raises(ValueError, match=r"descriptors\['b'\] has 4 places \(rows\); expected 3 like descriptors\['a'\]"):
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
    np.testing.assert_allclose(np.abs(np.sum(comps * ref, axis=1)), 1, atol=1e-4)  # same axes up to sign
    assert (comps[np.arange(5), np.abs(comps).argmax(axis=1)] > 0).all()
    z = pca_project(x, mean, comps)
    np.testing.assert_allclose(z, PCA(n_components=5).fit_transform(x) * np.sign(np.sum(comps * ref, axis=1)),
                               rtol=1e-3, atol=1e-4)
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
