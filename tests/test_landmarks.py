import numpy as np
import pytest

import hopslite as hl
from hopslite.experiments import diagnostics, landmarks, reduction
from hopslite.experiments.chapters import landmarks as landmarks_chapter
from hopslite.experiments.landmarks import compression_table, landmark_recall, landmark_signatures
from hopslite.experiments.reduction import fit_pca, pca_project


def test_signatures_by_hand():
    x = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 0], [0, 2, 0]], dtype=np.float32)
    labels = [7, 3, 7, 3, 9]
    unique, sig = landmark_signatures(x, labels)
    np.testing.assert_array_equal(unique, [3, 7, 9])
    np.testing.assert_array_equal(sig, [[1, 2, 0], [1, 0, 1], [0, 2, 0]])
    _, unit = landmark_signatures(x, labels, normalize_inputs=True)
    np.testing.assert_allclose(unit[0], [1 / np.sqrt(2), 1 + 1 / np.sqrt(2), 0], rtol=1e-6)
    np.testing.assert_allclose(unit[2], [0, 1, 0])


def test_signatures_equal_bundle_for_aligned_views(rng):
    views = rng.standard_normal((4, 6, 8)).astype(np.float32)  # 4 views of 6 landmarks
    x = views.reshape(-1, 8)
    labels = np.tile(np.arange(6), 4)
    perm = rng.permutation(len(x))
    unique, sig = landmark_signatures(x[perm], labels[perm])
    np.testing.assert_array_equal(unique, np.arange(6))
    np.testing.assert_allclose(sig, hl.bundle(views), rtol=1e-5, atol=1e-6)


def test_signatures_errors():
    with pytest.raises(ValueError, match="entries"):
        landmark_signatures(np.ones((3, 2)), [0, 1])
    with pytest.raises(ValueError, match="cancel"):
        landmark_signatures(np.array([[1.0, 2.0], [-1.0, -2.0]]), [0, 0])
    with pytest.raises(ValueError, match="all-zero"):
        landmark_signatures(np.array([[0.0, 0.0], [1.0, 2.0]]), [0, 1])


def test_recall_by_label():
    refs = np.array([[1, 0], [0, 1], [1, 1]], dtype=np.float32)
    ref_labels = [5, 6, 6]
    queries = np.array([[1, 0.1], [0.1, 1], [1, -0.2]], dtype=np.float32)
    # nearest references: 0 (label 5), 1 (6), 0 (5); true labels 5, 5, 5
    assert landmark_recall(refs, ref_labels, queries, [5, 5, 5]) == pytest.approx(2 / 3)
    with pytest.raises(ValueError, match="dimensions"):
        landmark_recall(refs, ref_labels, np.ones((2, 3)), [5, 6])


def _landmark_data(rng, n_labels=40, dim=64, noise=2.5):
    centres = rng.standard_normal((n_labels, dim)).astype(np.float32)
    counts = rng.integers(7, 10, size=n_labels)
    ref_labels = np.repeat(np.arange(n_labels), counts)
    refs = centres[ref_labels] + noise * rng.standard_normal((len(ref_labels), dim)).astype(
        np.float32
    )
    q_labels = np.arange(n_labels)
    queries = centres + noise * rng.standard_normal((n_labels, dim)).astype(np.float32)
    return refs, ref_labels, queries, q_labels


def test_compression_table_columns_and_memory(rng):
    refs, rl, q, ql = _landmark_data(rng)
    t = compression_table(refs, rl, q, ql, seeds=(0, 1))
    assert list(t.columns) == [
        "n_vectors",
        "dim",
        "memory_mib",
        "basis_mib",
        "recall@1",
        "recall_std",
    ]
    assert t["n_vectors"].tolist() == [len(refs), 40, 40, len(refs), len(refs)]
    o = 64 * 40 // len(refs)
    assert list(t.index[3:]) == [
        f"all references, Gaussian projection to {o} D",
        f"all references, PCA to {o} D",
    ]
    for proj in (
        t.iloc[3],
        t.iloc[4],
    ):  # the two reductions keep every reference in the HOPS memory
        assert proj["dim"] == o
        assert proj["memory_mib"] <= t.loc["HOPS, one per landmark", "memory_mib"]
    assert t["basis_mib"].tolist() == [0, 0, 0, 0, pytest.approx((o + 1) * 64 * 4 / 2**20)]
    assert t.iloc[4]["recall_std"] == 0
    assert t.loc["all references", "memory_mib"] == pytest.approx(len(refs) * 64 * 4 / 2**20)
    assert t["recall@1"].between(0, 100).all()
    # noisy views of one centre: their sum is closer to the centre than any one view
    assert (
        t.loc["HOPS, one per landmark", "recall@1"]
        > t.loc["one random reference per landmark", "recall@1"]
    )


def test_compression_table_options(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=10)
    t = compression_table(
        refs, rl, q, ql, seeds=[3], projected_dim=16, one_per_landmark=False, pca=False
    )
    assert list(t.index) == [
        "all references",
        "HOPS, one per landmark",
        "all references, Gaussian projection to 16 D",
    ]
    assert (t["recall_std"] == 0).all()
    with pytest.raises(ValueError, match="seeds"):
        compression_table(refs, rl, q, ql, seeds=[])


def test_pca_row_is_fitted_on_the_references_only(rng, monkeypatch):
    refs, rl, q, ql = _landmark_data(rng, n_labels=30)
    fitted = []
    real_fit = landmarks.fit_pca
    monkeypatch.setattr(
        landmarks, "fit_pca", lambda x, dim: fitted.append(np.array(x)) or real_fit(x, dim)
    )
    t = compression_table(refs, rl, q, ql, seeds=[0], projected_dim=12, one_per_landmark=False)
    assert len(fitted) == 1
    np.testing.assert_array_equal(fitted[0], refs.astype(np.float32))
    mean, comps = fit_pca(refs, 12)
    expected = landmark_recall(pca_project(refs, mean, comps), rl, pca_project(q, mean, comps), ql)
    assert t.loc["all references, PCA to 12 D", "recall@1"] == pytest.approx(100 * expected)
    # shifting the queries (which would move a basis fitted on them) leaves the basis as it was
    compression_table(
        refs,
        rl,
        q + 5 * rng.standard_normal(q.shape[1]).astype(np.float32),
        ql,
        seeds=[0],
        projected_dim=12,
        one_per_landmark=False,
    )
    assert len(fitted) == 2
    np.testing.assert_array_equal(fitted[1], fitted[0])


def test_pca_row_keeps_the_dominant_directions(rng):
    """Landmark signal in a few high-variance directions: PCA keeps it, a random projection blurs it."""
    n_labels, dim, keep = 60, 256, 8
    centres = np.zeros((n_labels, dim), dtype=np.float32)
    centres[:, :keep] = 4 * rng.standard_normal((n_labels, keep))
    ref_labels = np.repeat(np.arange(n_labels), 8)
    refs = centres[ref_labels] + rng.standard_normal((len(ref_labels), dim)).astype(np.float32)
    queries = centres + rng.standard_normal((n_labels, dim)).astype(np.float32)
    t = compression_table(
        refs,
        ref_labels,
        queries,
        np.arange(n_labels),
        seeds=[0, 1],
        projected_dim=keep,
        one_per_landmark=False,
    )
    assert (
        t.loc[f"all references, PCA to {keep} D", "recall@1"]
        > t.loc[f"all references, Gaussian projection to {keep} D", "recall@1"] + 20
    )


def test_pca_row_validation(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=3, dim=64)  # 21 to 27 references
    with pytest.raises(ValueError, match="dim must be <="):
        compression_table(refs, rl, q, ql, seeds=[0], projected_dim=40)
    assert len(compression_table(refs, rl, q, ql, seeds=[0], projected_dim=40, pca=False)) == 4


def test_first_per_label_keeps_the_first_rows_of_every_label():
    labels = [4, 2, 4, 2, 2, 4, 9, 9]
    np.testing.assert_array_equal(landmarks.first_per_label(labels, 1), [0, 1, 6])
    np.testing.assert_array_equal(landmarks.first_per_label(labels, 2), [0, 1, 2, 3, 6, 7])
    with pytest.raises(ValueError, match="label 9 has 2 rows; k = 3"):
        landmarks.first_per_label(labels, 3)
    with pytest.raises(ValueError, match="k"):
        landmarks.first_per_label(labels, 0)


def test_shares_query_condition():
    got = landmarks.shares_query_condition(
        [0, 0, 1, 1, 2],
        ["dusk", "rain", "rain", "sunny", "rain"],
        [0, 1, 1],
        ["rain", "sunny", "dusk"],
    )
    # landmark 0's query is rain; landmark 1 has two queries (sunny, dusk); landmark 2 has none
    np.testing.assert_array_equal(got, [False, True, False, True, False])
    with pytest.raises(ValueError, match="query_conditions has shape"):
        landmarks.shares_query_condition([0], ["a"], [0, 1], ["a"])


def test_centre_on_references_uses_the_references_mean(rng):
    refs = rng.standard_normal((20, 6)).astype(np.float32) + 3
    queries = rng.standard_normal((4, 6)).astype(np.float32) + 3
    r, q = landmarks.centre_on_references(refs, queries)
    mean = refs.mean(axis=0)
    np.testing.assert_allclose(
        r, (refs - mean) / np.linalg.norm(refs - mean, axis=1, keepdims=True), atol=1e-6
    )
    np.testing.assert_allclose(
        q, (queries - mean) / np.linalg.norm(queries - mean, axis=1, keepdims=True), atol=1e-6
    )
    # a common offset of every vector disappears: the result does not see it
    r2, q2 = landmarks.centre_on_references(refs + 10, queries + 10)
    np.testing.assert_allclose(r2, r, atol=1e-4)
    np.testing.assert_allclose(q2, q, atol=1e-4)
    with pytest.raises(ValueError, match="dimensions|columns"):
        landmarks.centre_on_references(refs, queries[:, :5])
    with pytest.raises(ValueError, match=">= 2 rows"):
        landmarks.centre_on_references(refs[:1], queries)
    with pytest.raises(ValueError, match="equals the references' mean"):
        landmarks.centre_on_references([[1.0, 2.0], [3.0, 4.0]], [[2.0, 3.0]])


def test_equal_memory_comparison_matches_compression_table(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=30)
    keep = landmarks.first_per_label(rl, 2)
    cases = {"all": (refs, rl, q, ql), "two": (refs[keep], rl[keep], q, ql)}
    t = landmarks.equal_memory_comparison(cases, seeds=(0, 1), projected_dims={"two": 5})
    full = compression_table(refs, rl, q, ql, seeds=(0, 1), one_per_landmark=False, pca=False)
    assert t.loc["all", "all"] == pytest.approx(full.loc["all references", "recall@1"])
    assert t.loc["all", "hops"] == pytest.approx(full.loc["HOPS, one per landmark", "recall@1"])
    assert t.loc["all", "projection"] == pytest.approx(full["recall@1"].iloc[-1])
    assert t.loc["all", "projected_dim"] == 64 * 30 // len(refs)
    assert t.loc["two", "projected_dim"] == 5 and t.loc["two", "references"] == 60
    assert (
        t.loc["two", "per_landmark"] == 2
        and t.loc["two", "landmarks"] == 30
        and t.loc["two", "dim"] == 64
    )
    np.testing.assert_allclose(t["hops_minus_projection"], t["hops"] - t["projection"])
    with pytest.raises(ValueError, match="do not exist"):
        landmarks.equal_memory_comparison(cases, projected_dims={"three": 4})
    with pytest.raises(ValueError, match="expected"):
        landmarks.equal_memory_comparison({"bad": (refs, rl, q)})
    with pytest.raises(ValueError, match="empty"):
        landmarks.equal_memory_comparison({})


def test_mean_cosines_match_the_pairwise_matrix(rng):
    x = rng.standard_normal((12, 5)).astype(np.float32) + 1
    labels = np.array([0, 0, 0, 1, 1, 2, 2, 2, 2, 3, 0, 1])
    unit = x / np.linalg.norm(x, axis=1, keepdims=True)
    cos = unit @ unit.T
    same = (labels[:, None] == labels[None, :]) & ~np.eye(12, dtype=bool)
    other = labels[:, None] != labels[None, :]
    within, between = landmarks.mean_cosines(x, labels)
    assert within == pytest.approx(cos[same].mean(), abs=1e-6)
    assert between == pytest.approx(cos[other].mean(), abs=1e-6)
    with pytest.raises(ValueError, match="two labels"):
        landmarks.mean_cosines(x[:3], [0, 1, 2])


def test_per_landmark_sweep_is_the_comparison_of_the_first_k(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=20)
    sweep = landmarks_chapter.per_landmark_sweep(refs, rl, q, ql, [1, 3], seeds=[0])
    assert list(sweep.index) == [1, 3] and sweep.index.name == "k"
    assert sweep["per_landmark"].tolist() == [1, 3]
    assert sweep.loc[1, "projected_dim"] == 64  # one vector per landmark: nothing to compress
    assert sweep.loc[1, "hops"] == sweep.loc[1, "all"]  # one reference is its own signature
    keep = landmarks.first_per_label(rl, 3)
    direct = landmarks.equal_memory_comparison({"k": (refs[keep], rl[keep], q, ql)}, seeds=[0])
    assert sweep.loc[3, "hops"] == direct.loc["k", "hops"]
    assert sweep.loc[3, "projection"] == direct.loc["k", "projection"]
    with pytest.raises(ValueError, match="needs at least 10"):
        landmarks_chapter.per_landmark_sweep(refs, rl, q, ql, [10], seeds=[0])
    with pytest.raises(ValueError, match="ks is empty"):
        landmarks_chapter.per_landmark_sweep(refs, rl, q, ql, [], seeds=[0])


def test_collection_factors_change_one_thing_per_row(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=20)
    conditions = np.array(["dusk", "rain"])[np.arange(len(rl)) % 2]
    q_cond = np.full(len(ql), "rain")
    t = landmarks_chapter.collection_factors(
        refs, rl, q, ql, conditions, q_cond, paper_dim=32, seeds=[0]
    )
    assert list(t.index) == list(landmarks_chapter.FACTOR_ROWS)
    assert t.loc["no near-duplicate", "references"] == (conditions == "dusk").sum()
    assert t.loc["as rendered", "references"] == t.loc["centred", "references"] == len(rl)
    assert t.loc["projected to the paper's dimension", "projected_dim"] == 32
    assert t.loc["as rendered", "projected_dim"] == 64 * 20 // len(rl)
    # the paper-dimension row only changes the projection
    for col in ("all", "hops"):
        assert t.loc["projected to the paper's dimension", col] == t.loc["as rendered", col]
    # centring removes the shared offset of the data: the cosine across landmarks falls to about 0
    shifted = landmarks_chapter.collection_factors(
        refs + 10, rl, q + 10, ql, conditions, q_cond, seeds=[0]
    )
    assert shifted.loc["as rendered", "between"] > 0.8
    assert abs(shifted.loc["centred", "between"]) < 0.05
    assert shifted.loc["centred", "within"] > shifted.loc["centred", "between"]
    with pytest.raises(ValueError, match="nothing is left"):
        landmarks_chapter.collection_factors(
            refs, rl, q, ql, np.full(len(rl), "rain"), q_cond, seeds=[0]
        )


def test_native_dimension_sweep_pools_the_grid(rng):
    refs, rl, q, ql = _landmark_data(rng, n_labels=20, dim=4 * 2 * 4)  # 4 channels on a 2 x 4 grid
    t = landmarks_chapter.native_dimension_sweep(
        refs, rl, q, ql, (2, 4), [(2, 4), (1, 2), (1, 1)], seeds=[0]
    )
    assert list(t.index) == ["2 x 4", "1 x 2", "1 x 1"] and t.index.name == "grid"
    assert t["dim"].tolist() == [32, 8, 4]
    assert t["projected_dim"].tolist() == [max(1, d * 20 // len(rl)) for d in (32, 8, 4)]
    assert (t["d_eff"] <= t["dim"]).all() and (t["d_eff"] >= 1).all()
    pooled = (
        reduction.pool_grid_cells(refs, (2, 4), (1, 2)),
        reduction.pool_grid_cells(q, (2, 4), (1, 2)),
    )
    direct = landmarks.equal_memory_comparison({"p": (pooled[0], rl, pooled[1], ql)}, seeds=[0])
    assert (
        t.loc["1 x 2", "hops"] == direct.loc["p", "hops"]
        and t.loc["1 x 2", "all"] == direct.loc["p", "all"]
    )
    assert t.loc["1 x 2", "d_eff"] == pytest.approx(diagnostics.participation_ratio(pooled[0]))
    with pytest.raises(ValueError, match="divide"):
        landmarks_chapter.native_dimension_sweep(refs, rl, q, ql, (2, 4), [(3, 1)], seeds=[0])
    with pytest.raises(ValueError, match="intos is empty"):
        landmarks_chapter.native_dimension_sweep(refs, rl, q, ql, (2, 4), [], seeds=[0])


def test_margin_effects_are_relative_to_the_collection_as_it_is():
    import pandas as pd

    factors = pd.DataFrame(
        {"hops_minus_projection": [-4.0, 1.0, -6.0, 9.0]},
        index=list(landmarks_chapter.FACTOR_ROWS),
    )
    native = pd.DataFrame(
        {"hops_minus_projection": [-4.5, -1.0], "dim": [2560, 640]}, index=["4 x 8", "2 x 4"]
    )
    t = landmarks_chapter.margin_effects(factors, native)
    assert list(t.index) == [
        "no near-duplicate",
        "pooled to 2 x 4 (640 D)",
        "centred",
    ]  # largest effect first
    assert t["margin"].tolist() == [1.0, -1.0, -6.0]
    assert t["effect"].tolist() == [5.0, 3.0, -2.0]
    assert list(landmarks_chapter.margin_effects(factors).index) == [
        "no near-duplicate",
        "centred",
    ]
    with pytest.raises(ValueError, match="native must be"):
        landmarks_chapter.margin_effects(factors, native.iloc[:0])
