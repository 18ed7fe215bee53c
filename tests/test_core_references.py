"""Every core public function against an independent float64 NumPy reference.

The references below are written out here from the paper's definitions (eqs. 1-6)
and do not import any hopslite helper. The inputs make the alternatives disagree:
3 and 4 reference sets (odd and even K, so the median is a middle value once and a
mean of two once), places duplicated across every set (exact ties, which must go to
the lower index), and a check that the maps' reference rankings really differ on
them, so that swapping one reducer or map for another fails.
"""

import itertools

import numpy as np
import pytest

import hopslite as hl

# ----------------------------------------------------------------- float64 references


def ref_cosine(q, r):
    q = np.asarray(q, np.float64)
    r = np.asarray(r, np.float64)
    return (q / np.linalg.norm(q, axis=1, keepdims=True)) @ (
        r / np.linalg.norm(r, axis=1, keepdims=True)
    ).T


def ref_scores(name, sets, q):
    """(Q, M) score of every place, larger is better, for each reference map."""
    sets = np.asarray(sets, np.float64)
    per_set = np.stack([ref_cosine(q, s) for s in sets])  # (K, Q, M)
    if name == "single":
        return per_set[0]
    if name == "hops":  # eq. 2: the sum of the K descriptors of every place
        return ref_cosine(q, sets.sum(axis=0))
    if name == "pooling":  # eq. 4: the best copy of every place
        return per_set.max(axis=0)
    reduce = {"mean": np.mean, "min": np.min, "max": np.max, "median": np.median}[name]
    return -reduce(1.0 - per_set, axis=0)  # eqs. 5-6: reduced cosine distance


def ref_rank(scores, k):
    """Best first; ties to the lower index (a stable sort of the negated scores)."""
    return np.argsort(-scores, axis=1, kind="stable")[:, :k]


def make_map(name, sets):
    if name == "single":
        return hl.SingleReference(sets[0])
    if name == "hops":
        return hl.HOPS(sets)
    if name == "pooling":
        return hl.Pooling(sets)
    return hl.DistanceMatrixAggregation(sets, name)


MAPS = ["single", "hops", "pooling", "mean", "min", "max", "median"]


def assert_ranks_match(got, scores, k, *, exact, min_clear=0.8):
    """``got`` (Q, k) is the reference ranking of ``scores``.

    exact: the scores are exactly representable sums (no rounding difference between
    float32 and float64 can reorder them), so the indices must agree everywhere,
    ties included. Otherwise rows with a near-tie (< 1e-5) among the first k + 1 are
    only required to pick places of optimal score; at least ``min_clear`` of the rows
    must be clear.
    """
    expected = ref_rank(scores, k)
    assert got.shape == expected.shape and got.dtype == np.int64
    np.testing.assert_allclose(
        np.take_along_axis(scores, got, axis=1),
        np.take_along_axis(scores, expected, axis=1),
        atol=1e-5,
    )
    if exact:
        np.testing.assert_array_equal(got, expected)
        return
    top = -np.sort(-scores, axis=1)[:, : min(k + 1, scores.shape[1])]
    clear = np.all(-np.diff(top, axis=1) > 1e-5, axis=1)
    assert clear.mean() >= min_clear
    np.testing.assert_array_equal(got[clear], expected[clear])


def signed_unit_rows(rng, n, dim=8, nonzero=4):
    """Rows with ``nonzero`` entries +-1: norm 2 exactly, cosines multiples of 1/4."""
    x = np.zeros((n, dim), np.float32)
    for row in x:
        cols = rng.choice(dim, nonzero, replace=False)
        row[cols] = rng.choice([-1.0, 1.0], nonzero)
    return x


@pytest.fixture(params=[3, 4], ids=["K=3", "K=4"])
def exact_case(request):
    """K sets of 9 places and 60 queries on which every cosine is exact in float32;
    place 6 repeats place 2 in every set (exact ties)."""
    rng = np.random.default_rng(100 + request.param)
    sets = np.stack([signed_unit_rows(rng, 9) for _ in range(request.param)])
    sets[:, 6] = sets[:, 2]
    queries = signed_unit_rows(rng, 60)
    queries[:5] = sets[0, 2]  # queries that certainly hit the duplicated place
    return sets, queries


@pytest.fixture(params=[3, 4], ids=["K=3", "K=4"])
def random_case(request):
    rng = np.random.default_rng(200 + request.param)
    base = rng.standard_normal((40, 16))
    sets = np.stack([base + 1.2 * rng.standard_normal((40, 16)) for _ in range(request.param)])
    queries = base[rng.integers(0, 40, 80)] + 1.2 * rng.standard_normal((80, 16))
    return sets.astype(np.float32), queries.astype(np.float32)


# --------------------------------------------------------------------- reference maps


@pytest.mark.parametrize("name", MAPS)
@pytest.mark.parametrize("k", [1, 2, 5])
def test_map_ranks_like_its_numpy_definition_on_exact_input(exact_case, name, k):
    sets, queries = exact_case
    got = make_map(name, sets).rank(queries, k)
    # HOPS sums have unequal norms, so their cosines are not exact: many near-ties
    exact = name != "hops"
    assert_ranks_match(
        got, ref_scores(name, sets, queries), k, exact=exact, min_clear=0.8 if exact else 0.0
    )
    if name != "hops":
        # the duplicate (place 6) never ranks above its twin (place 2)
        for row in got.tolist():
            if 6 in row:
                assert 2 in row and row.index(2) < row.index(6), row


@pytest.mark.parametrize("name", MAPS)
@pytest.mark.parametrize("k", [1, 3, 40])
def test_map_ranks_like_its_numpy_definition_on_random_input(random_case, name, k):
    sets, queries = random_case
    got = make_map(name, sets).rank(queries, k)
    assert_ranks_match(got, ref_scores(name, sets, queries), k, exact=False)


def test_hops_ties_go_to_the_lower_place(exact_case):
    sets, _ = exact_case
    queries = np.repeat(sets[:, 2].sum(axis=0, keepdims=True), 3, axis=0)  # place 2 = place 6
    np.testing.assert_array_equal(hl.HOPS(sets).rank(queries, 2), [[2, 6]] * 3)


def _assert_the_maps_disagree(sets, queries):
    """The inputs can tell the maps apart: any two of them (except pooling and DMA
    min, equal by definition) rank some query differently."""
    ranks = {name: ref_rank(ref_scores(name, sets, queries), 3) for name in MAPS}
    for a, b in itertools.combinations(MAPS, 2):
        if {a, b} == {"pooling", "min"}:
            np.testing.assert_array_equal(ranks[a], ranks[b])
        else:
            assert not np.array_equal(ranks[a], ranks[b]), (a, b)


def test_the_maps_disagree_on_the_exact_input(exact_case):
    _assert_the_maps_disagree(*exact_case)


def test_the_maps_disagree_on_the_random_input(random_case):
    _assert_the_maps_disagree(*random_case)


@pytest.mark.parametrize("reduce", ["mean", "min", "max", "median"])
def test_dma_distances_are_the_reduced_cosine_distances(random_case, reduce):
    sets, queries = random_case
    got = hl.DistanceMatrixAggregation(sets, reduce).distances(queries)
    assert got.dtype == np.float32 and got.shape == (len(queries), sets.shape[1])
    np.testing.assert_allclose(got, -ref_scores(reduce, sets, queries), atol=1e-6)


def test_hops_add_equals_the_sum_of_all_sets(random_case):
    sets, queries = random_case
    grown = hl.HOPS(sets[:1])
    for s in sets[1:]:
        grown.add(s)
    assert grown.n_traverses == len(sets)
    np.testing.assert_allclose(grown.references, sets.astype(np.float64).sum(axis=0), atol=1e-5)
    assert_ranks_match(grown.rank(queries, 3), ref_scores("hops", sets, queries), 3, exact=False)


def test_hops_normalize_inputs_sums_unit_vectors(random_case):
    sets, queries = random_case
    s64 = sets.astype(np.float64)
    unit_sum = (s64 / np.linalg.norm(s64, axis=2, keepdims=True)).sum(axis=0)
    hops = hl.HOPS(sets, normalize_inputs=True)
    np.testing.assert_allclose(hops.references, unit_sum, atol=1e-5)
    expected = ref_rank(ref_cosine(queries, unit_sum), 1)
    np.testing.assert_array_equal(hops.rank(queries, 1), expected)


def test_map_costs(random_case):
    sets, _ = random_case
    k, m, d = sets.shape
    for name in MAPS:
        ref_map = make_map(name, sets)
        vectors = m if name in ("single", "hops") else k * m
        assert (ref_map.n_places, ref_map.dim) == (m, d), name
        assert ref_map.n_stored_vectors == ref_map.dot_products_per_query == vectors, name
        assert ref_map.memory_bytes == vectors * d * 4, name


# ------------------------------------------------------------------------ similarity


def test_similarity_functions_against_numpy(random_case):
    sets, queries = random_case
    refs = sets[0]
    expected = ref_cosine(queries, refs)
    for dtype, atol in ((np.float32, 1e-6), (np.float64, 1e-12)):
        got = hl.cosine_similarity(queries, refs, dtype=dtype)
        assert got.dtype == dtype
        np.testing.assert_allclose(got, expected, atol=atol)
    q64 = queries.astype(np.float64)
    np.testing.assert_allclose(
        hl.l2_normalize(queries), q64 / np.linalg.norm(q64, axis=1, keepdims=True), atol=1e-7
    )
    a, b = queries[:40], refs
    np.testing.assert_allclose(hl.paired_cosine(a, b), np.diag(ref_cosine(a, b)), atol=1e-6)
    for k in (1, 2, 7, 40):
        idx, sim = hl.top_k(queries, refs, k, block_bytes=512)
        assert_ranks_match(idx, expected, k, exact=False)
        np.testing.assert_allclose(sim, np.take_along_axis(expected, idx, axis=1), atol=1e-6)


#: Scores on which np.argpartition(-row, 2)[:3] picks columns 5, 6, 15 (numpy 2.4),
#: while the three best with ties to the lower index are 5, 6 and 10.
AMBIGUOUS_ROW = [
    1,
    1,
    0,
    1,
    1,
    2,
    2,
    1,
    1,
    1,
    2,
    0,
    1,
    0,
    1,
    2,
    1,
    1,
    2,
    1,
    2,
    0,
    1,
    2,
    2,
    1,
    1,
    1,
    1,
    0,
    2,
    0,
    1,
    0,
    2,
    2,
    2,
]


def test_top_k_ties_with_an_ambiguous_partition():
    """References at three angles to the query (cosines 1, 0.707, 0) in the order of
    AMBIGUOUS_ROW: argpartition's pick of the tied best is not the lowest indices."""
    levels = np.array([[0, 1], [1, 1], [1, 0]], np.float32)  # level 0, 1, 2
    refs = levels[AMBIGUOUS_ROW]
    queries = np.array([[1, 0], [0, 1]], np.float32)
    assert sorted(np.argpartition(-(refs @ queries[0]), 2)[:3]) != [5, 6, 10]
    expected = ref_cosine(queries, refs)
    for k in (1, 2, 3, 4, 7, 12, 36, 37):
        idx, sim = hl.top_k(queries, refs, k)
        np.testing.assert_array_equal(idx, ref_rank(expected, k), err_msg=f"k={k}")
        np.testing.assert_allclose(sim, np.take_along_axis(expected, idx, axis=1), atol=1e-6)
    np.testing.assert_array_equal(hl.top_k(queries, refs, 3)[0][0], [5, 6, 10])


def test_top_k_clips_similarities_to_one():
    x = np.full((1, 3), 1 / 3, np.float32)
    idx, sim = hl.top_k(x * 7, x, 1)
    assert sim[0, 0] <= 1.0 and idx[0, 0] == 0
    assert hl.cosine_similarity(x * 7, x).max() <= 1.0
    assert hl.paired_cosine(x * 7, x).max() <= 1.0
    assert hl.cosine_similarity(x, -x).min() >= -1.0 and hl.paired_cosine(x, -x).min() >= -1.0


# ---------------------------------------------------------------------------- hdc


def test_bundle_and_place_signatures_against_numpy(random_case):
    sets, _ = random_case
    expected = sets.astype(np.float64).sum(axis=0)
    np.testing.assert_allclose(hl.bundle(sets), expected, atol=1e-5)
    np.testing.assert_allclose(hl.bundle(list(sets)), expected, atol=1e-5)
    s64 = sets.astype(np.float64)
    unit = (s64 / np.linalg.norm(s64, axis=2, keepdims=True)).sum(axis=0)
    np.testing.assert_allclose(hl.bundle(sets, normalize_inputs=True), unit, atol=1e-5)
    sig = hl.PlaceSignatures(sets.shape[1], sets.shape[2], normalize_inputs=True)
    for k, s in enumerate(sets, start=1):
        sig.add(s)
        np.testing.assert_allclose(
            sig.signatures,
            (s64[:k] / np.linalg.norm(s64[:k], axis=2, keepdims=True)).sum(0),
            atol=1e-5,
        )
    assert sig.n_traverses == len(sets) and (sig.n_places, sig.dim) == sets.shape[1:]


def test_bind_and_permute_against_numpy():
    rng = np.random.default_rng(7)
    a, b = rng.standard_normal((2, 3, 10))
    np.testing.assert_allclose(hl.bind(a, b), a * b, rtol=1e-6)
    for shift in (-12, -1, 0, 1, 3, 10):
        expected = np.array([[row[(j - shift) % 10] for j in range(10)] for row in a])
        np.testing.assert_allclose(hl.permute(a, shift), expected, rtol=1e-6)
    assert hl.permute(a).dtype == np.float32 and hl.bind(a, b).dtype == np.float32


def test_gaussian_projection_is_the_seeded_normal_stream_over_sqrt_n():
    """Exact: entries are the generator's float32 standard normals times 1/sqrt(n)."""
    for dim_in, dim_out, seed in ((50, 7, 0), (9, 30, 11)):
        z = np.random.default_rng(seed).standard_normal((dim_out, dim_in), dtype=np.float32)
        g = hl.gaussian_projection(dim_in, dim_out, seed=seed)
        assert g.dtype == np.float32 and g.shape == (dim_out, dim_in)
        np.testing.assert_allclose(g, z.astype(np.float64) / np.sqrt(dim_in), rtol=1e-6)


def test_project_against_numpy():
    rng = np.random.default_rng(8)
    x = rng.standard_normal((6, 20))
    g = rng.standard_normal((4, 20))
    got = hl.project(x, g)
    assert got.dtype == np.float32 and got.shape == (6, 4)
    np.testing.assert_allclose(got, x @ g.T, rtol=1e-5, atol=1e-5)


def test_random_hypervectors_exact_values():
    """Exact draws: the seeded generator's float32 normals, each row divided by its
    norm; bipolar: the generator's choice between -1 and +1."""
    z = np.random.default_rng(4).standard_normal((5, 33), dtype=np.float32).astype(np.float64)
    g = hl.random_hypervectors(5, 33, seed=4)
    assert g.dtype == np.float32 and g.shape == (5, 33)
    np.testing.assert_allclose(g, z / np.linalg.norm(z, axis=1, keepdims=True), rtol=1e-6)
    signs = np.random.default_rng(9).choice([-1.0, 1.0], size=(6, 40))
    b = hl.random_hypervectors(6, 40, kind="bipolar", seed=9)
    assert b.dtype == np.float32
    np.testing.assert_array_equal(b, signs)
    assert 0 < (b > 0).sum() < b.size  # both signs occur
    with pytest.raises(ValueError, match="num must be >= 1"):
        hl.random_hypervectors(0, 3)
    with pytest.raises(ValueError, match="dim must be >= 1"):
        hl.random_hypervectors(3, 0)


# ------------------------------------------------------------------------- metrics


def ref_recall(ranked, true, n, tolerance):
    hits = [
        any(abs(int(p) - int(t)) <= tolerance for p in row[:n]) for row, t in zip(ranked, true)
    ]
    return sum(hits) / len(hits)


def test_recall_and_match_errors_against_a_loop():
    rng = np.random.default_rng(3)
    ranked = rng.integers(0, 25, size=(200, 6))
    true = rng.integers(0, 25, size=200)
    for tolerance in (0, 1, 2, 5):
        got = hl.recall_at_n(ranked, true, n=(1, 2, 5, 6), tolerance=tolerance)
        assert list(got) == [1, 2, 5, 6]
        for n, value in got.items():
            assert isinstance(value, float)
            assert value == pytest.approx(ref_recall(ranked, true, n, tolerance), abs=1e-12), (
                n,
                tolerance,
            )
    # the values differ between N and between tolerances: a mix-up would show
    assert len({ref_recall(ranked, true, n, t) for n in (1, 2, 5) for t in (0, 1, 2)}) == 9
    assert hl.recall_at_n(ranked, true, n=3) == {3: pytest.approx(ref_recall(ranked, true, 3, 0))}
    errors = hl.match_errors(ranked, true)
    np.testing.assert_array_equal(errors, [int(row[0]) - int(t) for row, t in zip(ranked, true)])
    assert errors.dtype == np.int64


# ------------------------------------------------- survivors of the mutation run


def test_paired_cosine_checks_and_clips():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((4000, 32)).astype(np.float32)
    # float32 rounding takes some cos(a_i, a_i) past 1 (and cos(a_i, -a_i) past -1)
    inv = 1 / np.sqrt(np.einsum("ij,ij->i", a, a))
    raw = np.einsum("nd,nd->n", a, a) * inv.astype(np.float32) ** 2
    assert raw.max() > 1
    assert hl.paired_cosine(a, a).max() <= 1.0 and hl.paired_cosine(a, -a).min() >= -1.0
    assert hl.cosine_similarity(a[:300], a[:300]).max() <= 1.0
    assert hl.cosine_similarity(a[:300], -a[:300]).min() >= -1.0
    got = hl.paired_cosine(a[:5], a[5:10], dtype=np.float64)
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, np.diag(ref_cosine(a[:5], a[5:10])), atol=1e-12)
    with pytest.raises(ValueError, match=r"^a has 1 all-zero rows"):
        hl.paired_cosine([[0.0, 0.0]], [[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"^b has 1 all-zero rows"):
        hl.paired_cosine([[1.0, 0.0]], [[0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^b contains 1 non-finite"):
        hl.paired_cosine([[1.0, 0.0]], [[np.nan, 0.0]])


def test_l2_normalize_names_and_dtype():
    x = np.array([[1.0, 2.0, 2.0]])
    got = hl.l2_normalize(x, dtype=np.float64)
    assert got.dtype == np.float64
    np.testing.assert_allclose(got, x / 3.0, rtol=1e-15)
    assert hl.l2_normalize(x).dtype == np.float32
    with pytest.raises(ValueError, match=r"^x has 1 all-zero rows"):
        hl.l2_normalize([[0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^refs has 1 all-zero rows"):
        hl.l2_normalize([[0.0, 0.0]], name="refs")


def test_hdc_defaults_and_names():
    np.testing.assert_array_equal(
        hl.random_hypervectors(3, 8), hl.random_hypervectors(3, 8, seed=0)
    )
    x = np.arange(24, dtype=np.float32).reshape(2, 3, 4)  # (..., D): the last axis rolls
    np.testing.assert_array_equal(hl.permute(x), np.roll(x, 1, axis=2))
    np.testing.assert_array_equal(hl.permute(x, 2)[1, 2], [22, 23, 20, 21])
    sig = hl.PlaceSignatures(1, 2, normalize_inputs=True)
    with pytest.raises(ValueError, match=r"^descriptors has all-zero rows"):
        sig.add([[0.0, 0.0]])
    with pytest.raises(ValueError, match=r"^reference_sets\[1\] has all-zero rows"):
        hl.bundle([[[1.0, 0.0]], [[0.0, 0.0]]], normalize_inputs=True)


def test_describe_names_array_like_inputs():
    from hopslite._validation import check_reference_sets

    with pytest.raises(TypeError, match=r"got an array of shape \(\) and dtype float32$"):
        check_reference_sets(np.float32(5))


def test_dma_distances_of_a_one_place_map():
    dma = hl.DistanceMatrixAggregation([[[1.0, 0.0]], [[0.0, 1.0]]], "mean")
    np.testing.assert_allclose(dma.distances([[1.0, 0.0]]), [[0.5]], atol=1e-7)


def test_zero_queries_and_reprs():
    with pytest.raises(ValueError, match=r"^queries has 1 all-zero rows"):
        hl.cosine_similarity([[0.0, 0.0]], [[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"^references has 1 all-zero rows"):
        hl.SingleReference([[0.0, 0.0], [1.0, 0.0]])
    sets = np.ones((2, 3, 4), np.float32)
    assert repr(hl.DistanceMatrixAggregation(sets, "median")) == (
        "DistanceMatrixAggregation(n_places=3, dim=4, n_stored_vectors=6, reduce='median')"
    )
    assert repr(hl.HOPS(sets)) == "HOPS(n_places=3, dim=4, n_stored_vectors=3)"
