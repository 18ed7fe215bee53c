import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopslite import (
    HOPS,
    DistanceMatrixAggregation,
    Pooling,
    SingleReference,
    cosine_similarity,
    maps,
    top_k,
)

REDUCES = ["mean", "min", "max", "median"]


def all_maps(sets):
    return [SingleReference(sets[0]), HOPS(sets), Pooling(sets)] + [
        DistanceMatrixAggregation(sets, r) for r in REDUCES
    ]


def test_hand_computed_two_sets():
    # place 0 looks like [1, 0] in set A and [0, 1] in set B; place 1 the reverse-ish
    a = [[1.0, 0.0], [0.6, 0.8]]
    b = [[0.0, 1.0], [0.8, 0.6]]
    q = [[0.9, 0.1]]
    # Single A: cos to p0 = .994, p1 = .657 -> 0. HOPS: p0 = [1, 1], p1 = [1.4, 1.4]
    # both at 45 degrees: a tie, which goes to the lower index, 0.
    assert SingleReference(b).rank(q).tolist() == [[1]]
    assert HOPS([a, b]).rank(q, k=2).tolist() == [[0, 1]]
    # Pooling: best copy is A[0] (0.994) -> place 0.
    assert Pooling([a, b]).rank(q, k=2).tolist() == [[0, 1]]
    sims = cosine_similarity(q, np.array([a, b]).reshape(4, 2)).reshape(2, 2)  # set, place
    d = 1 - sims  # (2 sets, 2 places)
    for reduce, fn in zip(REDUCES, [np.mean, np.min, np.max, np.median]):
        expected = np.argsort(fn(d, axis=0), kind="stable").tolist()
        assert DistanceMatrixAggregation([a, b], reduce).rank(q, k=2).tolist() == [expected]


def test_hand_computed_three_sets_where_the_reducers_disagree():
    # Cosine distances of the query [1, 0] to each place (rows) in each set (columns):
    dist = np.array(
        [
            [0.0, 0.9, 0.9],  # mean .600  min 0   max .90  median .90
            [0.5, 0.5, 0.5],  # mean .500  min .5  max .50  median .50
            [0.2, 0.45, 0.95],
        ]
    )  # mean .533  min .2  max .95  median .45
    cos = 1 - dist
    sets = np.stack([cos.T, np.sqrt(1 - cos.T**2)], axis=-1)  # (3 sets, 3 places, 2)
    q = [[1.0, 0.0]]
    expected = {"mean": [1, 2, 0], "min": [0, 2, 1], "max": [1, 0, 2], "median": [2, 1, 0]}
    for reduce, ranking in expected.items():
        dma = DistanceMatrixAggregation(sets, reduce)
        assert dma.rank(q, k=3).tolist() == [ranking], reduce
    np.testing.assert_allclose(
        DistanceMatrixAggregation(sets, "median").distances(q), [[0.9, 0.5, 0.45]], atol=1e-6
    )
    np.testing.assert_allclose(
        DistanceMatrixAggregation(sets, "mean").distances(q),
        [[0.6, 0.5, (0.2 + 0.45 + 0.95) / 3]],
        atol=1e-6,
    )
    # even K: the median of 4 is the mean of the middle two
    four = np.concatenate(
        [sets, sets[:1]]
    )  # place distances (0, .9, .9, 0), (.5 x 4), (.2, .45, .95, .2)
    np.testing.assert_allclose(
        DistanceMatrixAggregation(four, "median").distances(q), [[0.45, 0.5, 0.325]], atol=1e-6
    )
    assert Pooling(sets).rank(q, k=3).tolist() == [[0, 2, 1]]  # the best copy: min distance


def test_costs_and_memory():
    sets = np.ones((3, 10, 4), dtype=np.float32)
    single, hops, pooling, *dmas = all_maps(sets)
    for m in (single, hops):
        assert (m.n_places, m.n_stored_vectors, m.memory_bytes, m.dot_products_per_query) == (
            10,
            10,
            160,
            10,
        )
    for m in [pooling, *dmas]:
        assert (m.n_places, m.n_stored_vectors, m.memory_bytes, m.dot_products_per_query) == (
            10,
            30,
            480,
            30,
        )


def test_rank_returns_distinct_places_best_first(rng):
    sets = rng.standard_normal((4, 30, 16)).astype(np.float32)
    q = sets[1] + 0.3 * rng.standard_normal((30, 16))
    for m in all_maps(sets):
        ranked = m.rank(q, k=30)
        assert ranked.shape == (30, 30) and ranked.dtype == np.int64
        assert all(sorted(row) == list(range(30)) for row in ranked.tolist()), m


@given(
    seed=st.integers(0, 2**31 - 1),
    k_sets=st.integers(1, 4),
    m=st.integers(2, 25),
    k=st.integers(1, 5),
)
def test_multi_reference_maps_of_identical_sets_rank_like_single(seed, k_sets, m, k):
    rng = np.random.default_rng(seed)
    ref = rng.standard_normal((m, 12)).astype(np.float32)
    q = rng.standard_normal((7, 12)).astype(np.float32)
    k = min(k, m)
    expected = SingleReference(ref).rank(q, k)
    sets = [ref] * k_sets
    for other in [HOPS(sets), Pooling(sets)] + [
        DistanceMatrixAggregation(sets, r) for r in REDUCES
    ]:
        np.testing.assert_array_equal(other.rank(q, k), expected, err_msg=repr(other))


@given(seed=st.integers(0, 2**31 - 1), m=st.integers(1, 30), k=st.integers(1, 5))
def test_hops_of_one_set_ranks_like_single_reference(seed, m, k):
    rng = np.random.default_rng(seed)
    ref = rng.standard_normal((m, 10)).astype(np.float32)
    q = rng.standard_normal((5, 10)).astype(np.float32)
    k = min(k, m)
    np.testing.assert_array_equal(HOPS([ref]).rank(q, k), SingleReference(ref).rank(q, k))


def test_pooling_is_max_over_copies(rng):
    sets = rng.standard_normal((3, 20, 8)).astype(np.float32)
    q = rng.standard_normal((15, 8)).astype(np.float32)
    best = np.max([cosine_similarity(q, s) for s in sets], axis=0)  # (Q, M)
    expected = np.argsort(-best, axis=1, kind="stable")[:, :5]
    np.testing.assert_array_equal(Pooling(sets).rank(q, 5), expected)
    # and DMA "min" distance is the same thing
    np.testing.assert_array_equal(DistanceMatrixAggregation(sets, "min").rank(q, 5), expected)


def test_dma_blocked_equals_full(rng):
    sets = rng.standard_normal((3, 50, 8)).astype(np.float32)
    q = rng.standard_normal((40, 8)).astype(np.float32)
    full = DistanceMatrixAggregation(sets, "median")
    tiny = DistanceMatrixAggregation(sets, "median", block_bytes=1)
    np.testing.assert_array_equal(full.rank(q, 4), tiny.rank(q, 4))
    # the median of the three cosine distances, computed here in float64
    s64 = sets.astype(np.float64) / np.linalg.norm(sets, axis=2, keepdims=True)
    q64 = q.astype(np.float64) / np.linalg.norm(q, axis=1, keepdims=True)
    median = np.median(1 - np.einsum("qd,kmd->kqm", q64, s64), axis=0)
    np.testing.assert_allclose(full.distances(q), median, atol=1e-6)
    expected = np.argsort(median, axis=1, kind="stable")[:, :4]
    np.testing.assert_array_equal(full.rank(q, 4), expected)


def test_hops_add_stacks_a_traverse(rng):
    sets = rng.standard_normal((3, 10, 6)).astype(np.float32)
    q = rng.standard_normal((8, 6)).astype(np.float32)
    grown = HOPS(sets[:1]).add(sets[1]).add(sets[2])
    assert grown.n_traverses == 3 and grown.n_stored_vectors == 10
    np.testing.assert_array_equal(grown.rank(q, 3), HOPS(sets).rank(q, 3))
    np.testing.assert_array_equal(top_k(q, sets.sum(0), 3)[0], grown.rank(q, 3))


def test_bad_input():
    sets = np.ones((2, 5, 3))
    with pytest.raises(
        ValueError, match=r"reference_sets\[1\] has shape \(4, 3\); expected \(5, 3\)"
    ):
        Pooling([np.ones((5, 3)), np.ones((4, 3))])
    with pytest.raises(ValueError, match="reduce must be one of"):
        DistanceMatrixAggregation(sets, "sum")
    with pytest.raises(
        ValueError, match="queries have 2 dimensions but the map's references have 3"
    ):
        HOPS(sets).rank(np.ones((1, 2)))
    with pytest.raises(ValueError, match="k must be <= 5; got 6"):
        Pooling(sets).rank(np.ones((1, 3)), k=6)
    with pytest.raises(ValueError, match="cancel out"):
        HOPS([np.ones((2, 3)), -np.ones((2, 3))])
    with pytest.raises(ValueError, match="all-zero"):
        DistanceMatrixAggregation([np.ones((2, 3)), np.zeros((2, 3))])
    with pytest.raises(ValueError, match="queries has 1 all-zero rows"):
        SingleReference(np.ones((2, 3))).rank(np.zeros((1, 3)))


def test_scores_from_similarities_rank_like_the_maps():
    """The scoring the tables use is the scoring behind every map's rank()."""
    import hopslite as hl
    from hopslite.similarity import select_top_k

    rng = np.random.default_rng(7)
    places = rng.standard_normal((60, 24)).astype(np.float32)
    sets = places + 0.9 * rng.standard_normal((3, 60, 24)).astype(np.float32)
    queries = places + 0.9 * rng.standard_normal((60, 24)).astype(np.float32)
    sims = np.stack([cosine_similarity(queries, s) for s in sets])  # (K, Q, M)
    norms = np.linalg.norm(sets, axis=2)
    cases = {
        "hops": (
            HOPS(sets),
            HOPS.scores_from_similarities(sims, norms, np.linalg.norm(sets.sum(0), axis=1)),
        ),
        "pooling": (Pooling(sets), Pooling.scores_from_similarities(sims)),
    }
    for r in hl.maps.REDUCTIONS:
        cases[r] = (
            DistanceMatrixAggregation(sets, r),
            DistanceMatrixAggregation.scores_from_similarities(sims, r),
        )
    for name, (ref_map, scores) in cases.items():
        assert scores.shape == (60, 60) and scores.dtype == np.float32, name
        np.testing.assert_array_equal(
            select_top_k(scores, 5)[0], ref_map.rank(queries, k=5), err_msg=name
        )


def test_the_table_path_calls_the_maps_scoring(monkeypatch):
    import hopslite as hl

    rng = np.random.default_rng(8)
    d = {c: rng.standard_normal((30, 8)) for c in "abc"}
    calls = []
    for cls in (HOPS, Pooling, DistanceMatrixAggregation):
        original = cls.scores_from_similarities
        monkeypatch.setattr(
            cls,
            "scores_from_similarities",
            staticmethod(
                lambda *a, _o=original, _c=cls, **k: calls.append(_c.__name__) or _o(*a, **k)
            ),
        )
    hl.multi_reference_table(d, methods=["single", "dmat median", "pooling", "hops"])
    assert {"HOPS", "Pooling", "DistanceMatrixAggregation"} == set(calls)


def test_the_method_registry_names_every_map_once():
    from hopslite.maps import METHOD_LABELS, build_map, memory_bytes, method_key, method_label

    assert method_key("dMat-Mean") == method_key("dmat") == "dmat mean"
    assert method_label("HOPS") == method_label("hops") == "HOPS"
    with pytest.raises(ValueError, match="unknown method 'hop'; choose from"):
        method_key("hop")
    with pytest.raises(TypeError, match="must be a string"):
        method_key(3)
    sets = np.random.default_rng(9).standard_normal((3, 10, 4)).astype(np.float32)
    for key in METHOD_LABELS:
        m = build_map(key, sets)
        assert m.memory_bytes == memory_bytes(10, 3, 4, key), key
    assert type(build_map("single", sets)) is SingleReference
    np.testing.assert_array_equal(build_map("single", sets).references, sets[0])


# -- behaviours pinned down by the surviving mutants of docs/mutation.md -------------------


def _three_sets_with_queries():
    rng = np.random.default_rng(11)
    places = rng.standard_normal((9, 6))
    sets = places + 0.8 * rng.standard_normal((3, 9, 6))
    queries = places[:7] + 0.8 * rng.standard_normal((7, 6))
    return sets, queries


def test_scores_from_similarities_values_against_numpy():
    """The scores themselves (the tables print them), not only their ranking."""
    rng = np.random.default_rng(12)
    for k_sets in (3, 4):  # odd and even K: the median is a middle value, then a mean of two
        sets = rng.standard_normal((k_sets, 6, 5))
        q = rng.standard_normal((4, 5))
        unit_sets = sets / np.linalg.norm(sets, axis=2, keepdims=True)
        unit_q = q / np.linalg.norm(q, axis=1, keepdims=True)
        sims = np.einsum("qd,kmd->kqm", unit_q, unit_sets)  # float64 cosines
        dist = 1.0 - sims
        reducers = {
            "mean": dist.mean(0),
            "min": dist.min(0),
            "max": dist.max(0),
            "median": np.sort(dist, axis=0)[(k_sets - 1) // 2 : k_sets // 2 + 1].mean(0),
        }
        for reduce, reduced in reducers.items():
            scores = DistanceMatrixAggregation.scores_from_similarities(
                sims.astype(np.float32), reduce
            )
            np.testing.assert_allclose(scores, -reduced, atol=1e-6, err_msg=reduce)
            dma = DistanceMatrixAggregation(sets, reduce)
            np.testing.assert_allclose(dma.distances(q), reduced, atol=1e-6, err_msg=reduce)
        # reduce defaults to the paper's mean (eq. 6), in both functions
        np.testing.assert_allclose(
            DistanceMatrixAggregation.scores_from_similarities(sims), -dist.mean(0)
        )
        np.testing.assert_allclose(maps.reduce_distances(dist), dist.mean(0))
        # HOPS: the cosine to the sum of the K descriptors, larger is better
        signatures = sets.sum(0)
        expected = unit_q @ (signatures / np.linalg.norm(signatures, axis=1, keepdims=True)).T
        scores = HOPS.scores_from_similarities(
            sims.astype(np.float32),
            np.linalg.norm(sets, axis=2),
            np.linalg.norm(signatures, axis=1),
        )
        np.testing.assert_allclose(scores, expected, atol=1e-6)
        np.testing.assert_allclose(Pooling.scores_from_similarities(sims), sims.max(0))


def test_rank_is_invariant_to_the_scale_of_queries_and_references():
    """Cosine ranking ignores a positive factor per row, even one near the float32 limits."""
    sets, q = _three_sets_with_queries()
    for scale in (1e-12, 1e-30, 1e30):
        for method in maps.METHOD_LABELS:
            expected = maps.build_map(method, sets).rank(q, k=4)
            np.testing.assert_array_equal(
                maps.build_map(method, sets).rank(q * scale, k=4),
                expected,
                err_msg=f"{method}, queries x {scale}",
            )
            np.testing.assert_array_equal(
                maps.build_map(method, sets * scale).rank(q, k=4),
                expected,
                err_msg=f"{method}, references x {scale}",
            )


def test_stored_references_are_rescaled_copies_the_caller_cannot_change():
    refs = np.array([[3e30, 4e30], [1.0, 0.0], [0.0, 2.0]], dtype=np.float32)
    single = SingleReference(refs)
    # the huge row is stored times a power of two: largest magnitude in [0.5, 1)
    assert 0.5 <= np.abs(single.references[0]).max() < 1
    np.testing.assert_allclose(
        single.references[0] / np.linalg.norm(single.references[0]), [0.6, 0.8], rtol=1e-6
    )
    np.testing.assert_array_equal(single.references[1:], refs[1:])  # ordinary rows bit for bit
    ordinary = np.array([[1.0, 0.0], [0.0, 1.0]], dtype=np.float32)
    m = SingleReference(ordinary)
    assert ordinary.flags.writeable  # the caller's array is left as it was
    ordinary[:] = ordinary[::-1]
    assert m.rank([[1.0, 0.1]]).tolist() == [[0]]
    assert not m.references.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        m.references[0, 0] = 5.0


def test_zero_queries_are_rejected_by_every_map():
    sets, _ = _three_sets_with_queries()
    for method in maps.METHOD_LABELS:
        with pytest.raises(ValueError, match="queries has 1 all-zero rows"):
            maps.build_map(method, sets).rank(np.zeros((1, 6)))


def test_zero_reference_rows_name_the_argument():
    sets = np.ones((2, 3, 2))
    sets[1, 2] = 0
    for cls in (Pooling, DistanceMatrixAggregation):
        with pytest.raises(
            ValueError, match=r"^reference_sets has all-zero descriptors .*index \(1, 2\)"
        ):
            cls(sets)
    with pytest.raises(
        ValueError, match=r"^the HOPS signatures \(the reference sets cancel out\) has all-zero"
    ):
        HOPS([np.ones((2, 3)), -np.ones((2, 3))])
    for cls in (Pooling, DistanceMatrixAggregation):
        with pytest.raises(ValueError, match="^block_bytes must be >= 1; got 0$"):
            cls(np.ones((2, 3, 2)), block_bytes=0)
    with pytest.raises(
        ValueError, match=r"^reduce must be one of \['mean', 'min', 'max', 'median'\]; got 'sum'"
    ):
        maps.reduce_distances(np.ones((2, 1, 1)), "sum")


def test_build_map_keeps_the_reduction_and_method_key_reads_underscores():
    sets, _ = _three_sets_with_queries()
    for reduce in REDUCES:
        for name in (f"dmat {reduce}", f"dMat_{reduce}", f"DMAT-{reduce.upper()}"):
            assert maps.method_key(name) == f"dmat {reduce}"
            assert maps.build_map(name, sets).reduce == reduce, name


def test_vectors_per_place_and_memory_bytes_bounds_and_dtype():
    for method, per_place in (
        ("hops", [1.0, 1.0]),
        ("single", [1.0, 1.0]),
        ("pooling", [1.0, 5.0]),
        ("dmat max", [1.0, 5.0]),
    ):
        out = maps.vectors_per_place(method, [1, 5])
        assert out.dtype == np.float64 and out.tolist() == per_place, method
        assert maps.vectors_per_place(method, 1).dtype == np.float64
    with pytest.raises(ValueError, match=r"^n_sets must be >= 1; got \[1. 0.\]"):
        maps.vectors_per_place("hops", [1, 0])
    assert maps.memory_bytes(1, 1, 1, "hops") == 4.0  # the smallest valid map
    assert maps.memory_bytes(1, 1, 1, "pooling", bytes_per_value=0.125) == 0.125  # 1-bit codes
    # beyond int64 (NumPy would hold these lists as Python objects): float64, no overflow
    huge = maps.memory_bytes([10**20, 1], 3, [10**20, 1], "pooling", bytes_per_value=[10**20, 4])
    assert huge.dtype == np.float64
    np.testing.assert_allclose(huge, [3e60, 12.0], rtol=1e-12)
    message = r"^n_places and dim must be >= 1 and bytes_per_value > 0$"
    for args in [(0, 1, 1, 4.0), (1, 1, 0, 4.0), (1, 1, 1, 0.0), (1, 1, 1, -1.0)]:
        with pytest.raises(ValueError, match=message):
            maps.memory_bytes(args[0], args[1], args[2], "hops", bytes_per_value=args[3])
