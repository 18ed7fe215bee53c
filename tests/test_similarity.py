import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopslite import cosine_similarity, l2_normalize, top_k
from hopslite.similarity import select_top_k


def test_cosine_hand_computed():
    q = [[1, 0], [1, 1]]
    r = [[2, 0], [0, 3], [-1, -1]]
    s = cosine_similarity(q, r)
    h = np.sqrt(0.5)
    np.testing.assert_allclose(s, [[1, 0, -h], [h, h, -1]], atol=1e-6)
    assert s.dtype == np.float32
    assert cosine_similarity(q, r, dtype=np.float64).dtype == np.float64


def test_l2_normalize():
    np.testing.assert_allclose(l2_normalize([[3, 4]]), [[0.6, 0.8]])
    with pytest.raises(ValueError, match="all-zero"):
        l2_normalize([[0, 0]])


@pytest.mark.parametrize("fn", [cosine_similarity, lambda q, r: top_k(q, r, 1)])
def test_bad_input_is_named(fn):
    with pytest.raises(ValueError, match="queries have 3 dimensions but references have 2"):
        fn(np.ones((2, 3)), np.ones((4, 2)))
    with pytest.raises(ValueError, match="references has 1 all-zero rows"):
        fn(np.ones((2, 2)), [[1, 1], [0, 0]])
    with pytest.raises(ValueError, match="queries contains 1 non-finite"):
        fn([[np.nan, 1]], np.ones((2, 2)))
    with pytest.raises(ValueError, match="queries is empty"):
        fn(np.ones((0, 2)), np.ones((2, 2)))


def test_top_k_hand_computed():
    q = [[1, 0], [0, 1]]
    r = [[1, 0.1], [0, 1], [1, 0], [1, 1]]
    idx, sim = top_k(q, r, k=3)
    np.testing.assert_array_equal(idx, [[2, 0, 3], [1, 3, 0]])
    np.testing.assert_allclose(sim[0], [1, 1 / np.sqrt(1.01), np.sqrt(0.5)], rtol=1e-6)
    assert idx.dtype == np.int64 and sim.dtype == np.float32


def test_top_k_k_out_of_range():
    with pytest.raises(ValueError, match="k must be <= 2; got 3"):
        top_k(np.ones((1, 2)), np.eye(2), k=3)
    with pytest.raises(ValueError, match="k must be >= 1"):
        top_k(np.ones((1, 2)), np.eye(2), k=0)


def test_ties_go_to_lower_index():
    r = np.array([[1, 0], [0, 1], [1, 0], [1, 0], [0, 1]], dtype=np.float32)
    q = np.array([[1, 0]], dtype=np.float32)
    np.testing.assert_array_equal(top_k(q, r, 1)[0], [[0]])
    np.testing.assert_array_equal(top_k(q, r, 2)[0], [[0, 2]])
    np.testing.assert_array_equal(top_k(q, r, 4)[0], [[0, 2, 3, 1]])
    np.testing.assert_array_equal(top_k(q, r, 5)[0], [[0, 2, 3, 1, 4]])


@given(
    seed=st.integers(0, 2**31 - 1),
    n_queries=st.integers(1, 40),
    n_refs=st.integers(1, 60),
    dim=st.integers(1, 16),
    k=st.integers(1, 60),
    block_bytes=st.sampled_from([1, 64, 1000, 2**20]),
    levels=st.sampled_from([0, 3]),
)
def test_blocked_top_k_equals_brute_force(seed, n_queries, n_refs, dim, k, block_bytes, levels):
    """Blocked search equals a full stable argsort of the similarity matrix.

    ``levels=3`` draws integer entries in {-1, 0, 1, 2}, so exact ties are frequent.
    """
    rng = np.random.default_rng(seed)
    draw = (lambda s: rng.integers(-1, levels, size=s)) if levels else rng.standard_normal
    q = draw((n_queries, dim)).astype(np.float32)
    r = draw((n_refs, dim)).astype(np.float32)
    q[~q.any(axis=1), 0] = 1  # cosine needs nonzero rows
    r[~r.any(axis=1), 0] = 1
    k = min(k, n_refs)
    idx, sim = top_k(q, r, k, block_bytes=block_bytes)
    full = cosine_similarity(q, r)
    expected = np.argsort(-full, axis=1, kind="stable")[:, :k]
    # The same similarity matrix, computed in one product: identical order.
    np.testing.assert_allclose(sim, np.take_along_axis(full, expected, axis=1), atol=1e-6)
    if levels:  # exact small integers: ties are exact and must follow the policy
        np.testing.assert_array_equal(idx, expected)
    else:
        # Rounding may swap near-equal neighbours (both products are exact to float32
        # rounding only): require equal indices on rows without near-ties.
        np.testing.assert_allclose(np.take_along_axis(full, idx, axis=1), sim, atol=1e-6)
        ordered = -np.sort(-full, axis=1)[:, : min(k + 1, n_refs)]
        clear = np.all(-np.diff(ordered, axis=1) > 1e-5, axis=1)
        np.testing.assert_array_equal(idx[clear], expected[clear])


# A row on which np.argpartition(-row, 2)[:3] picks columns 5, 6, 15 (numpy 2.4): the
# three best are 5, 6 and 10, and the tie at 2 must go to the lower index, 10.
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


def test_select_top_k_ties_when_argpartition_is_ambiguous():
    scores = np.array([[0.5, 0.9, 0.5, 0.5, 0.1, 0.5]], dtype=np.float32)
    idx, vals = select_top_k(scores, 3)
    np.testing.assert_array_equal(idx, [[1, 0, 2]])
    np.testing.assert_array_equal(vals, np.float32([[0.9, 0.5, 0.5]]))
    scores = np.array([AMBIGUOUS_ROW, AMBIGUOUS_ROW[::-1]], dtype=np.float32)
    assert sorted(np.argpartition(-scores[0], 2)[:3]) != [5, 6, 10]  # the fix-up is needed
    idx, vals = select_top_k(scores, 3)
    np.testing.assert_array_equal(idx, [[5, 6, 10], [0, 1, 2]])
    np.testing.assert_array_equal(vals, np.full((2, 3), 2, np.float32))


def test_top_k_memory_is_blocked(monkeypatch):
    """No block of scores larger than block_bytes is ever formed."""
    import hopslite.similarity as sim

    seen = []
    original = sim.select_top_k

    def spy(scores, k):
        seen.append(scores.nbytes)
        return original(scores, k)

    monkeypatch.setattr(sim, "select_top_k", spy)
    rng = np.random.default_rng(0)
    top_k(rng.standard_normal((1000, 8)), rng.standard_normal((500, 8)), 2, block_bytes=40_000)
    assert len(seen) == 50 and max(seen) <= 40_000


def test_paired_cosine():
    from hopslite import paired_cosine

    np.testing.assert_allclose(
        paired_cosine([[1, 0], [1, 1]], [[5, 0], [-1, -1]]), [1, -1], atol=1e-6
    )
    with pytest.raises(ValueError, match=r"a has shape \(1, 2\) but b has shape \(2, 2\)"):
        paired_cosine([[1, 0]], [[1, 0], [0, 1]])


# -- behaviours pinned down by the surviving mutants of docs/mutation.md -------------------


def test_every_cosine_function_is_exact_on_rows_near_the_float32_limits():
    from hopslite.similarity import paired_cosine

    rng = np.random.default_rng(21)
    base = rng.standard_normal((5, 4))
    scales = np.array([[1e30], [1e-25], [1.0], [-1e30], [3e-20]])
    x = (base * scales).astype(np.float32)  # squares overflow, or fall into subnormals
    y = rng.standard_normal((5, 4)).astype(np.float32)
    x64, y64 = x.astype(np.float64), y.astype(np.float64)
    unit_x = x64 / np.linalg.norm(x64, axis=1, keepdims=True)
    unit_y = y64 / np.linalg.norm(y64, axis=1, keepdims=True)
    for a, b, ua, ub in ((x, y, unit_x, unit_y), (y, x, unit_y, unit_x)):
        with np.errstate(all="raise"):
            np.testing.assert_allclose(cosine_similarity(a, b), ua @ ub.T, atol=1e-6)
            np.testing.assert_allclose(paired_cosine(a, b), (ua * ub).sum(1), atol=1e-6)
            np.testing.assert_allclose(l2_normalize(a), ua, atol=1e-6)
            idx, vals = top_k(a, b, 3)
        expected = np.argsort(-(ua @ ub.T), axis=1, kind="stable")[:, :3]
        np.testing.assert_array_equal(idx, expected)
        np.testing.assert_allclose(
            vals, np.take_along_axis(ua @ ub.T, expected, axis=1), atol=1e-6
        )


def test_float64_computations_keep_float64_precision():
    from hopslite.similarity import paired_cosine

    a = np.array([[1.0, 1e-4], [1.0, 2.0]])
    b = np.array([[1.0, 0.0], [2.0, 4.0 + 1e-7]])
    exact = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    for out in (
        paired_cosine(a, b, dtype=np.float64),
        paired_cosine(b, a, dtype=np.float64),
        np.diag(cosine_similarity(a, b, dtype=np.float64)),
        top_k(a, b, 2, dtype=np.float64)[1][[0, 1], [0, 0]],
    ):
        assert out.dtype == np.float64
        np.testing.assert_allclose(out, exact, rtol=0, atol=1e-15)
    assert 1.0 - exact[0] > 0  # float32 would round this cosine to exactly 1


def test_top_k_defaults_and_errors():
    q = np.array([[1.0, 0.1], [0.0, 1.0]])
    r = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    idx, vals = top_k(q, r)  # k = 1 by default
    assert idx.tolist() == [[0], [1]] and vals.shape == (2, 1)
    with pytest.raises(ValueError, match="^queries has 1 all-zero rows"):
        top_k(np.zeros((1, 2)), r)
    with pytest.raises(ValueError, match="^block_bytes must be >= 1; got 0$"):
        top_k(q, r, block_bytes=0)


def test_top_k_cosines_stay_in_the_unit_interval_and_indices_are_int64():
    rng = np.random.default_rng(5)
    x = rng.standard_normal((300, 37)).astype(np.float32)
    best = top_k(x, x, 1)[1]  # each row against itself: cos 1 up to float32 rounding
    worst = top_k(x, -x, 300)[1][:, -1]  # each row against its opposite: cos -1
    assert best.max() <= 1.0 and worst.min() >= -1.0
    idx, _ = select_top_k(rng.standard_normal((4, 6)), 3)
    assert idx.dtype == np.int64


def test_select_top_k_on_long_rows_against_a_full_sort():
    rng = np.random.default_rng(6)
    scores = rng.standard_normal((3, 20_000))
    for k in (2, 7, 50):
        idx, vals = select_top_k(scores, k)
        expected = np.argsort(-scores, axis=1, kind="stable")[:, :k]
        np.testing.assert_array_equal(idx, expected)
        np.testing.assert_array_equal(vals, np.take_along_axis(scores, expected, axis=1))
