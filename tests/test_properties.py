"""Property tests of the public core, with hypothesis.

For arbitrary finite inputs of any magnitude (rows scaled by 2**-140 to 2**140 in
float64, up to the dtype's range otherwise) and any real dtype, every function either
returns what a float64 reference written here computes, or raises a ValueError or
TypeError that names the offending argument, and only when the input really is bad.
C and Fortran order, and float32 versus float64 copies of the same values, give the
same rankings bit for bit.

Shapes are small and example counts bounded so that the module runs in seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import hopslite as hl

F32_MAX = float(np.finfo(np.float32).max)
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])

INPUT_DTYPES = [np.float64, np.float32, np.float16, np.int64, np.int32, np.int8, np.uint8]


@st.composite
def matrices(draw, n_rows=None, n_cols=None, dtype=None):
    """A 2-D array of ``dtype`` with rows of wildly different magnitudes."""
    n = draw(st.integers(1, 5)) if n_rows is None else n_rows
    d = draw(st.integers(1, 6)) if n_cols is None else n_cols
    dtype = np.dtype(draw(st.sampled_from(INPUT_DTYPES)) if dtype is None else dtype)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pattern = draw(st.sampled_from(["normal", "sparse", "ties", "small ints"]))
    base = rng.standard_normal((n, d))
    if pattern == "sparse":
        base[rng.random((n, d)) < 0.6] = 0.0
    elif pattern == "ties" and n > 1:
        base[1:] = base[0]
    elif pattern == "small ints":
        base = rng.integers(-3, 4, (n, d)).astype(np.float64)
    if dtype.kind == "f":
        info = np.finfo(dtype)
        top = int(np.log2(float(info.max))) - 3 - int(np.ceil(np.log2(max(d, 1))))
        low = max(-140, int(np.log2(float(info.tiny))) + 2)
        exps = draw(st.lists(st.integers(low, min(140, top)), min_size=n, max_size=n))
        x = np.ldexp(base, np.array(exps)[:, None])
    else:
        info = np.iinfo(dtype)
        exps = draw(st.lists(st.integers(0, info.bits - 4), min_size=n, max_size=n))
        x = np.round(np.ldexp(base, np.array(exps)[:, None]))
        x = np.clip(x, info.min, info.max)
    out = x.astype(dtype)
    if draw(st.booleans()):
        out = np.asfortranarray(out)
    return out


def _unit64(x):
    x = np.asarray(x, dtype=np.float64)
    # scale first so that float64 itself cannot overflow in the reference
    peak = np.abs(x).max(axis=1, keepdims=True)
    x = x / np.where(peak > 0, peak, 1)
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def _has_zero_row(x) -> bool:
    return bool(np.any(~np.asarray(x).astype(bool).any(axis=1)))


def _expect_error_or(fn, bad: dict, *, errors=(ValueError,)):
    """Run ``fn``; if any entry of ``bad`` ({name: is_bad}) is true, require an error naming it."""
    names = [name for name, is_bad in bad.items() if is_bad]
    if names:
        with pytest.raises(errors) as exc:
            fn()
        assert any(name in str(exc.value) for name in names), (names, str(exc.value))
        return None
    return fn()


# -- similarities ---------------------------------------------------------------------


@SETTINGS
@given(q=matrices(n_cols=4), r=matrices(n_cols=4), dtype=st.sampled_from([np.float32, np.float64]))
def test_cosine_similarity_equals_the_float64_reference(q, r, dtype):
    out = _expect_error_or(
        lambda: hl.cosine_similarity(q, r, dtype=dtype),
        {"queries": _has_zero_row(q), "references": _has_zero_row(r)},
    )
    if out is None:
        return
    assert out.dtype == dtype and out.shape == (len(q), len(r))
    np.testing.assert_allclose(
        out, _unit64(q) @ _unit64(r).T, atol=2e-6 if dtype == np.float32 else 1e-12
    )
    pc = hl.paired_cosine(q, q, dtype=dtype)
    np.testing.assert_allclose(pc, 1.0, atol=2e-6)
    unit = hl.l2_normalize(r, dtype=dtype)
    np.testing.assert_allclose(unit, _unit64(r), atol=2e-6 if dtype == np.float32 else 1e-12)


@SETTINGS
@given(
    q=matrices(n_cols=3),
    r=matrices(n_cols=3),
    k=st.integers(1, 6),
    block_bytes=st.sampled_from([1, 7, 64, 2**20]),
)
def test_top_k_returns_the_reference_top_k(q, r, k, block_bytes):
    bad = {"queries": _has_zero_row(q), "references": _has_zero_row(r), "k": k > len(r)}
    out = _expect_error_or(lambda: hl.top_k(q, r, k, block_bytes=block_bytes), bad)
    if out is None:
        return
    idx, vals = out
    ref = _unit64(q) @ _unit64(r).T
    best = -np.sort(-ref, axis=1)[:, :k]
    assert idx.shape == vals.shape == (len(q), k)
    assert all(len(set(row)) == k for row in idx.tolist())  # distinct references
    np.testing.assert_allclose(np.take_along_axis(ref, idx, axis=1), best, atol=3e-6)
    np.testing.assert_allclose(vals, best, atol=3e-6)
    # memory layout and an exact float64 copy of the same values do not change anything
    same = hl.top_k(np.asfortranarray(q), np.ascontiguousarray(r), k, block_bytes=block_bytes)
    assert np.array_equal(same[0], idx) and np.array_equal(same[1], vals)
    if q.dtype == np.float32:
        wide = hl.top_k(q.astype(np.float64), r.astype(np.float64), k, block_bytes=block_bytes)
        assert np.array_equal(wide[0], idx) and np.array_equal(wide[1], vals)


@settings(max_examples=30, deadline=None)
@given(
    dtype=st.one_of(
        st.sampled_from([np.float16, np.complex64, np.int64, np.bool_, None, "x", object]),
        st.just(np.longdouble),
    )
)
def test_dtype_argument_is_checked(dtype):
    q = np.eye(2, dtype=np.float32)
    with pytest.raises(TypeError, match="dtype must be np.float32 or np.float64"):
        hl.cosine_similarity(q, q, dtype=dtype)
    with pytest.raises(TypeError, match="dtype"):
        hl.top_k(q, q, dtype=dtype)


# -- maps -----------------------------------------------------------------------------


def _sets(draw, k, m, d):
    return [draw(matrices(n_rows=m, n_cols=d, dtype=np.float32)) for _ in range(k)]


@st.composite
def map_inputs(draw):
    k, m, d = draw(st.integers(1, 3)), draw(st.integers(1, 5)), draw(st.integers(1, 4))
    return _sets(draw, k, m, d), draw(matrices(n_cols=d)), draw(st.integers(1, m))


def _check_rank(ranked, scores, k, atol=3e-6):
    """``ranked`` (Q, k) holds k distinct places whose reference scores are the best k."""
    assert ranked.shape == (scores.shape[0], k) and ranked.dtype == np.int64
    assert all(len(set(row)) == k for row in ranked.tolist())
    best = -np.sort(-scores, axis=1)[:, :k]
    np.testing.assert_allclose(np.take_along_axis(scores, ranked, axis=1), best, atol=atol)


@SETTINGS
@given(inputs=map_inputs())
def test_the_four_maps_rank_like_their_float64_references(inputs):
    sets, q, k = inputs
    zero_q = _has_zero_row(q)
    unit_q = None if zero_q else _unit64(q)
    # SingleReference
    m = _expect_error_or(
        lambda: hl.SingleReference(sets[0]), {"references": _has_zero_row(sets[0])}
    )
    if m is not None:
        ranked = _expect_error_or(lambda: m.rank(q, k), {"queries": zero_q})
        if ranked is not None:
            _check_rank(ranked, unit_q @ _unit64(sets[0]).T, k)
            assert np.array_equal(m.rank(np.asfortranarray(q), k), ranked)
    # HOPS: a float32 sum (checked against float64 in the bundle test), ranked by cosine
    sums = np.sum(np.stack(sets).astype(np.float64), axis=0)
    try:
        hops = hl.HOPS(sets)
    except ValueError as exc:
        assert "signatures" in str(exc) or "reference_sets" in str(exc)
        sig = hl.bundle(sets) if "overflow" not in str(exc) else None
        assert sig is None or _has_zero_row(sig)
    else:
        ranked = _expect_error_or(lambda: hops.rank(q, k), {"queries": zero_q})
        if ranked is not None:
            _check_rank(ranked, unit_q @ _unit64(hops.references).T, k)
            assert np.array_equal(hl.HOPS([s.astype(np.float64) for s in sets]).rank(q, k), ranked)
        assert np.abs(sums).max() < F32_MAX
    # Pooling and distance-matrix aggregation
    any_zero = any(_has_zero_row(s) for s in sets)
    pooled = _expect_error_or(lambda: hl.Pooling(sets), {"reference_sets": any_zero})
    if pooled is None:
        return
    cos = np.stack([unit_q @ _unit64(s).T for s in sets]) if not zero_q else None  # (K, Q, M)
    ranked = _expect_error_or(lambda: pooled.rank(q, k), {"queries": zero_q})
    if ranked is not None:
        _check_rank(ranked, cos.max(axis=0), k)
    for reduce, fn in [("mean", np.mean), ("min", np.min), ("max", np.max), ("median", np.median)]:
        dmat = hl.DistanceMatrixAggregation(sets, reduce)
        ranked = _expect_error_or(lambda: dmat.rank(q, k), {"queries": zero_q})
        if ranked is not None:
            _check_rank(ranked, -fn(1.0 - cos, axis=0), k)
            assert np.array_equal(dmat.rank(np.asfortranarray(q), k), ranked)


@SETTINGS
@given(k=st.integers(1, 4), data=st.data())
def test_bundle_and_place_signatures_equal_the_float64_sum(k, data):
    m, d = data.draw(st.integers(1, 4)), data.draw(st.integers(1, 5))
    sets = [data.draw(matrices(n_rows=m, n_cols=d)) for _ in range(k)]
    as32 = [np.asarray(s, dtype=np.float64).astype(np.float32) for s in sets]
    exact = np.sum(np.stack(sets).astype(np.float64), axis=0)
    fits = all(np.abs(np.asarray(s, np.float64)).max() <= F32_MAX for s in sets)
    if not fits:
        with pytest.raises(ValueError, match=r"reference_sets\[\d\] holds values up to"):
            hl.bundle(sets)
        return
    try:
        out = hl.bundle(sets)
    except ValueError as exc:
        assert "overflows the float32 signatures" in str(exc)
        assert np.abs(exact).max() > F32_MAX / 4
        return
    assert out.dtype == np.float32 and out.shape == (m, d)
    bound = (
        k * np.finfo(np.float32).eps * np.sum(np.abs(np.stack(as32)).astype(np.float64), axis=0)
    )
    assert np.all(np.abs(out - exact) <= bound + 1e-37)
    sig = hl.PlaceSignatures(m, d)
    for s in sets:
        sig.add(s)
    assert np.array_equal(sig.signatures, out) and sig.n_traverses == k


# -- projection -----------------------------------------------------------------------


@SETTINGS
@given(x=matrices(n_cols=5), dim_out=st.integers(1, 4), seed=st.integers(-3, 2**70))
def test_projection_equals_the_float64_product_or_says_why_not(x, dim_out, seed):
    g = _expect_error_or(lambda: hl.gaussian_projection(5, dim_out, seed=seed), {"seed": seed < 0})
    if g is None:
        return
    x64 = np.asarray(x, dtype=np.float64)
    exact = x64 @ g.astype(np.float64).T
    if np.abs(x64).max() > F32_MAX:
        with pytest.raises(ValueError, match="descriptors holds values up to"):
            hl.project(x, g)
        return
    try:
        out = hl.project(x, g)
    except ValueError as exc:
        assert "beyond the float32 range" in str(exc) and np.abs(exact).max() > F32_MAX / 2
        return
    x32 = x64.astype(np.float32).astype(np.float64)
    bound = 8 * np.finfo(np.float32).eps * (np.abs(x32) @ np.abs(g.astype(np.float64)).T)
    assert out.dtype == np.float32 and out.shape == (len(x), dim_out)
    assert np.all(np.abs(out - x32 @ g.astype(np.float64).T) <= bound + 1e-37)
    assert np.array_equal(hl.project(np.asfortranarray(x), g), out)


# -- metrics --------------------------------------------------------------------------

_INT_DTYPES = [np.int64, np.int32, np.uint64, np.uint8, np.int8]


@st.composite
def index_arrays(draw, shape):
    dtype = np.dtype(draw(st.sampled_from(_INT_DTYPES)))
    info = np.iinfo(dtype)
    values = draw(
        st.lists(
            st.one_of(st.integers(0, 6), st.integers(int(info.min), int(info.max))),
            min_size=int(np.prod(shape)),
            max_size=int(np.prod(shape)),
        )
    )
    return np.array(values, dtype=dtype).reshape(shape)


@SETTINGS
@given(q=st.integers(1, 5), k=st.integers(1, 4), tolerance=st.integers(0, 3), data=st.data())
def test_recall_and_match_errors_equal_the_python_reference(q, k, tolerance, data):
    ranked = data.draw(index_arrays((q, k)))
    true = data.draw(index_arrays((q,)))
    n = data.draw(
        st.one_of(st.integers(-1, k + 1), st.lists(st.integers(1, k), min_size=1, max_size=3))
    )
    r_int, t_int = ranked.astype(object), true.astype(object)  # exact Python integers
    bad = {
        "ranked_places": bool((r_int < 0).any() or (r_int > 2**63 - 1).any()),
        "true_places": bool((t_int < 0).any() or (t_int > 2**63 - 1).any()),
    }
    errs = _expect_error_or(lambda: hl.match_errors(ranked, true), bad)
    if errs is not None:
        assert errs.tolist() == [int(r_int[i, 0]) - int(t_int[i]) for i in range(q)]
    ns = [n] if isinstance(n, int) else n
    bad["n"] = any(v < 1 or v > k for v in ns)
    out = _expect_error_or(lambda: hl.recall_at_n(ranked, true, n=n, tolerance=tolerance), bad)
    if out is None:
        return
    for v in ns:
        hits = [
            any(abs(int(r_int[i, j]) - int(t_int[i])) <= tolerance for j in range(v))
            for i in range(q)
        ]
        assert out[v] == sum(hits) / q


@SETTINGS
@given(st.integers(0, 2**32 - 1), st.integers(2, 300), st.floats(1e-3, 1e3), st.integers(2, 40))
def test_equal_cosines_agree_to_a_few_epsilons_and_computed_ties_go_low(seed, dim, factor, n_refs):
    """What ties mean (docs/guarantees.md): a reference row, its duplicate and its
    positive multiple score within 8 float32 epsilons of each other (BLAS may round
    the columns differently); scores equal as computed go to the lower index."""
    from hopslite.similarity import select_top_k

    rng = np.random.default_rng(seed)
    refs = rng.standard_normal((n_refs, dim)).astype(np.float32)
    refs[-1] = refs[0]  # a duplicate, last
    refs[n_refs // 2] = refs[0] * np.float32(factor)  # a multiple
    queries = np.concatenate([refs[:1], rng.standard_normal((3, dim)).astype(np.float32)])
    sims = hl.cosine_similarity(queries, refs)
    eps = float(np.finfo(np.float32).eps)
    for j in (n_refs // 2, n_refs - 1):
        assert np.abs(sims[:, j] - sims[:, 0]).max() <= 8 * eps
    idx, vals = select_top_k(sims, n_refs)
    assert np.all(np.diff(vals, axis=1) <= 0)
    same = vals[:, 1:] == vals[:, :-1]  # equal as computed: the lower index first
    assert np.all(idx[:, 1:][same] > idx[:, :-1][same])
