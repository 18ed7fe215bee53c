import numpy as np
import pytest

from hopslite import HOPS, SingleReference, bundle, cosine_similarity, random_hypervectors
from hopslite.experiments.variants import (
    BinaryHOPS,
    ForgettingSignatures,
    binarize,
    center_sets,
    consensus_weights,
    decayed_bundle,
    dequantize_int8,
    hamming_distance,
    hamming_similarity,
    hamming_top_k,
    majority_bundle,
    quantize_int8,
    reference_quality,
    superpose_maps,
    weighted_bundle,
)


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def test_weighted_bundle_hand_computed():
    a = [[1, 0], [0, 1]]
    b = [[0, 2], [2, 0]]
    np.testing.assert_allclose(weighted_bundle([a, b], [2, 0.5]), [[2, 1], [1, 2]])
    np.testing.assert_allclose(weighted_bundle([a, b], [1, 1]), bundle([a, b]))
    np.testing.assert_allclose(
        weighted_bundle([a, b], [1, 1], normalize_inputs=True), [[1, 1], [1, 1]]
    )


def test_weighted_bundle_bad_weights():
    sets = np.ones((2, 3, 4))
    with pytest.raises(ValueError, match="one entry per reference set"):
        weighted_bundle(sets, [1, 2, 3])
    with pytest.raises(ValueError, match=">= 0"):
        weighted_bundle(sets, [1, -1])
    with pytest.raises(ValueError, match="all zero"):
        weighted_bundle(sets, [0, 0])
    with pytest.raises(ValueError, match="finite"):
        weighted_bundle(sets, [np.nan, 1])


def test_decayed_bundle_and_running_signatures_agree(rng):
    sets = rng.standard_normal((4, 5, 6)).astype(np.float32)
    expected = 0.125 * sets[0] + 0.25 * sets[1] + 0.5 * sets[2] + sets[3]
    np.testing.assert_allclose(decayed_bundle(sets, 0.5), expected, rtol=1e-5)
    sig = ForgettingSignatures(5, 6, decay=0.5)
    for s in sets:
        sig.add(s)
    np.testing.assert_allclose(sig.signatures, expected, rtol=1e-5)
    np.testing.assert_allclose(
        ForgettingSignatures.from_sets(sets, decay=0.5).signatures, expected, rtol=1e-5
    )
    np.testing.assert_allclose(decayed_bundle(sets, 1.0), bundle(sets), rtol=1e-6)
    np.testing.assert_allclose(decayed_bundle(sets, 0.0), sets[-1])
    assert "decay=0.5" in repr(sig)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        decayed_bundle(sets, 1.5)
    with pytest.raises(TypeError, match=r"decay must be a number in \[0, 1\]; got True"):
        ForgettingSignatures(2, 2, decay=True)


def test_forgetting_doctest_example():
    sig = ForgettingSignatures(1, 2, decay=0.5)
    assert sig.add([[4, 0]]).add([[0, 2]]).signatures.tolist() == [[2.0, 2.0]]


def test_center_sets():
    sets = [[[1, 2], [3, 4]], [[0, 0], [2, 2]]]
    centred, means = center_sets(sets)
    np.testing.assert_allclose(means, [[2, 3], [1, 1]])
    np.testing.assert_allclose(centred, [[[-1, -1], [1, 1]], [[-1, -1], [1, 1]]])


def test_reference_quality_and_consensus_weights(rng):
    base = rng.standard_normal((50, 64)).astype(np.float32)
    good = [base + 0.1 * rng.standard_normal(base.shape) for _ in range(2)]
    bad = rng.standard_normal(base.shape)  # unrelated to the places
    sets = np.array(good + [bad], dtype=np.float32)
    q = reference_quality(sets)
    # sets 0 and 1 find each other perfectly and the unrelated set by chance only
    assert q.shape == (3,) and q[0] == q[1] and 0.5 <= q[0] < 0.6 and q[2] < 0.1
    w = consensus_weights(sets)
    assert w.sum() == pytest.approx(3) and w[2] < w[0] and w[2] < w[1]
    with pytest.raises(ValueError, match="at least 2"):
        reference_quality(sets[:1])


def test_quantize_int8_hand_computed():
    x = [[127.0, -1.0], [-63.5, 0.5]]
    codes, scale = quantize_int8(x)
    np.testing.assert_allclose(scale, [1.0, 1 / 127])
    assert codes.dtype == np.int8
    assert codes.tolist() == [[127, -127], [-64, 64]]  # rint(-63.5) = -64 (half to even)
    np.testing.assert_allclose(
        dequantize_int8(codes, scale), [[127, -1], [-64, 64 / 127]], rtol=1e-6
    )
    codes2, _ = quantize_int8([[300.0, 0.0]], scale=[1.0, 1.0])
    assert codes2.tolist() == [[127, 0]]  # clipped
    with pytest.raises(ValueError, match="positive"):
        quantize_int8(x, scale=[1.0, 0.0])
    with pytest.raises(ValueError, match="int8"):
        dequantize_int8(np.zeros((2, 2)), [1, 1])


def test_quantize_int8_error_bound(rng):
    x = rng.standard_normal((20, 7)).astype(np.float32)
    codes, scale = quantize_int8(x)
    assert np.all(np.abs(dequantize_int8(codes, scale) - x) <= scale / 2 + 1e-6)


def test_binarize_and_hamming_hand_computed():
    x = [[1, -1, 2, 0, 1, 1, 1, 1, -3], [-1, -1, -1, -1, -1, -1, -1, -1, 5]]
    packed = binarize(x)
    assert packed.dtype == np.uint8 and packed.shape == (2, 2)
    assert packed.tolist() == [[0b10101111, 0], [0, 0b10000000]]
    d = hamming_distance(packed, packed)
    assert d.tolist() == [[0, 7], [7, 0]]
    np.testing.assert_array_equal(hamming_distance(packed, packed, lookup_table=True), d)
    np.testing.assert_allclose(hamming_similarity(packed, packed, 9), 1 - 2 * d / 9)
    with pytest.raises(ValueError, match="does not match"):
        hamming_similarity(packed, packed, 8)
    with pytest.raises(ValueError, match="packed bits"):
        hamming_distance(np.zeros((2, 2)), packed)
    with pytest.raises(ValueError, match="bytes per row"):
        hamming_distance(packed, packed[:, :1])


def test_hamming_similarity_is_cosine_of_signs(rng):
    x = rng.standard_normal((30, 100))
    y = rng.standard_normal((20, 100))
    expected = cosine_similarity(np.sign(x), np.sign(y))
    np.testing.assert_allclose(
        hamming_similarity(binarize(x), binarize(y), 100), expected, atol=1e-6
    )
    word = hamming_distance(binarize(x), binarize(y))
    np.testing.assert_array_equal(
        word, hamming_distance(binarize(x), binarize(y), lookup_table=True)
    )


def test_hamming_top_k_ties_and_order():
    refs = binarize([[1, 1, 1, 1], [1, 1, 1, -1], [1, 1, 1, -1], [-1, -1, -1, -1]])
    idx, dist = hamming_top_k(binarize([[1, 1, 1, -1]]), refs, k=3)
    assert idx.tolist() == [[1, 2, 0]] and dist.tolist() == [[0, 0, 1]]
    idx_small, _ = hamming_top_k(binarize([[1, 1, 1, -1]] * 5), refs, k=2, block_bytes=1)
    assert idx_small.tolist() == [[1, 2]] * 5


def test_majority_bundle_hand_computed():
    sets = [[[1, 1, -1, -1]], [[1, -1, 1, -1]], [[1, -1, -1, 1]]]
    assert np.unpackbits(majority_bundle(sets), axis=1)[0, :4].tolist() == [1, 0, 0, 0]
    even = majority_bundle([[[1, -1] * 50], [[-1, 1] * 50]], seed=3)  # all ties
    bits = np.unpackbits(even, axis=1)[0, :100]
    assert 20 < bits.sum() < 80  # a fair coin per tie
    np.testing.assert_array_equal(even, majority_bundle([[[1, -1] * 50], [[-1, 1] * 50]], seed=3))


def test_binary_hops_map(rng):
    places = rng.standard_normal((60, 256))
    sets = places[None] + 0.5 * rng.standard_normal((3, 60, 256))
    queries = places + 0.5 * rng.standard_normal((60, 256))
    for bundling in ("sum", "majority"):
        m = BinaryHOPS(sets, bundling=bundling)
        assert m.memory_bytes == 60 * 32 and m.n_stored_vectors == 60
        ranked = m.rank(queries, 5)
        assert ranked.shape == (60, 5) and (ranked[:, 0] == np.arange(60)).mean() > 0.95
    single = BinaryHOPS(sets[:1])
    np.testing.assert_array_equal(single.codes, binarize(sets[0]))
    np.testing.assert_array_equal(single.codes, BinaryHOPS(sets[:1], bundling="majority").codes)
    with pytest.raises(ValueError, match="bundling"):
        BinaryHOPS(sets, bundling="mean")
    with pytest.raises(ValueError, match="dimensions"):
        BinaryHOPS(sets).rank(queries[:, :10])


def test_superpose_maps(rng):
    a = np.array([[3.0, 4.0], [0.0, 2.0]])
    b = np.array([[1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_allclose(superpose_maps([a, b]), [[1.6, 0.8], [0.0, 0.0]], atol=1e-6)
    np.testing.assert_allclose(superpose_maps([a, b], normalize=False), a + b)
    keys = np.array([[1.0, -1.0], [-1.0, -1.0]])
    np.testing.assert_allclose(
        superpose_maps([a, b], keys), [[0.6 - 1, -0.8], [0, -1 + 1]], atol=1e-6
    )
    with pytest.raises(ValueError, match="one per map"):
        superpose_maps([a, b], keys[:1])


def test_binding_removes_cross_map_interference(rng):
    # Two maps sharing a strong common component: without keys, the other map's
    # rows add that component to every row; bound with keys it becomes noise.
    common = 3 * rng.standard_normal(512)
    sig_a = rng.standard_normal((40, 512)) + common
    sig_b = rng.standard_normal((40, 512)) + common
    keys = random_hypervectors(2, 512, kind="bipolar", seed=2)
    stacked = superpose_maps([sig_a, sig_b], keys)
    ranked = SingleReference(stacked).rank(sig_a * keys[0], 1)[:, 0]
    assert (ranked == np.arange(40)).mean() == 1.0
    assert HOPS([stacked]).n_places == 40


@pytest.mark.parametrize("dim, k", [(9, 3), (64, 1), (2560, 5)])
def test_hamming_top_k_equals_the_counted_distances_with_ties_to_the_lower_index(dim, k):
    rng = np.random.default_rng(dim)
    refs = binarize(rng.standard_normal((40, dim)))
    refs[7] = refs[3]  # equal rows: equal distances, the lower index first
    queries = binarize(rng.standard_normal((25, dim)))
    queries[0] = refs[7]
    dist = hamming_distance(queries, refs)
    order = np.lexsort((np.broadcast_to(np.arange(40), dist.shape), dist), axis=1)[:, :k]
    idx, d = hamming_top_k(queries, refs, k, block_bytes=64)  # several blocks
    np.testing.assert_array_equal(idx, order)
    np.testing.assert_array_equal(d, np.take_along_axis(dist, order, axis=1))
    assert d.dtype == np.int32 and idx[0, 0] == 3 and d[0, 0] == 0
