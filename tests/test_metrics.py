import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopslite import match_errors, recall_at_n


def test_recall_hand_computed():
    ranked = [[0, 5, 9], [3, 1, 2], [7, 8, 2], [4, 4, 4]]
    true = [0, 2, 2, 9]
    assert recall_at_n(ranked, true, n=(1, 2, 3)) == {1: 0.25, 2: 0.25, 3: 0.75}
    assert recall_at_n(ranked, true, n=1, tolerance=1) == {1: 0.5}  # 3 is within 1 of 2
    assert recall_at_n(ranked, true, n=(1, 3), tolerance=5) == {1: 1.0, 3: 1.0}


def test_recall_errors():
    with pytest.raises(ValueError, match="n must be <= 1; got 5"):
        recall_at_n([[1], [2]], [1, 2], n=(1, 5))
    with pytest.raises(ValueError, match="tolerance must be >= 0; got -1"):
        recall_at_n([[1]], [1], n=1, tolerance=-1)
    with pytest.raises(TypeError, match="tolerance"):
        recall_at_n([[1]], [1], n=1, tolerance=0.5)
    with pytest.raises(ValueError, match="true_places has 1 entries; expected 2"):
        recall_at_n([[1], [2]], [1], n=1)
    with pytest.raises(ValueError, match="must be 2-D"):
        recall_at_n([1, 2], [1, 2], n=1)
    with pytest.raises(TypeError, match="integer place indices"):
        recall_at_n([[1.5]], [1], n=1)
    with pytest.raises(ValueError, match="non-empty"):
        recall_at_n(np.zeros((0, 1), int), [], n=1)


@given(seed=st.integers(0, 2**31 - 1), q=st.integers(1, 50), k=st.integers(1, 10))
def test_recall_is_monotone_in_n_and_tolerance(seed, q, k):
    rng = np.random.default_rng(seed)
    ranked = rng.integers(0, 30, size=(q, k))
    true = rng.integers(0, 30, size=q)
    ns = list(range(1, k + 1))
    for tol in range(4):
        r = recall_at_n(ranked, true, n=ns, tolerance=tol)
        values = [r[n] for n in ns]
        assert values == sorted(values)
        if tol:
            looser = recall_at_n(ranked, true, n=ns, tolerance=tol)
            tighter = recall_at_n(ranked, true, n=ns, tolerance=tol - 1)
            assert all(looser[n] >= tighter[n] for n in ns)
        assert all(0 <= v <= 1 for v in values)


def test_match_errors():
    errors = match_errors([[3, 0], [1, 9], [5, 5]], [1, 1, 8])
    np.testing.assert_array_equal(errors, [2, 0, -3])
    assert errors.dtype == np.int64


def test_error_messages_in_full():
    with pytest.raises(ValueError, match=r"^n is empty; give at least one N$"):
        recall_at_n([[1]], [1], n=())
    with pytest.raises(
        ValueError,
        match=r"^ranked_places must be 2-D \(Q, k\); got 1-D shape \(2,\) \(use ranked\[:, None\] for a single",
    ):
        match_errors([1, 2], [1, 2])
    with pytest.raises(
        ValueError, match=r"^ranked_places must be a non-empty \(Q, k\) array; got shape \(2, 0\)$"
    ):
        recall_at_n(np.zeros((2, 0), int), [1, 2], n=1)
    with pytest.raises(
        TypeError, match=r"^ranked_places must hold integer place indices; got dtype float64$"
    ):
        match_errors([[1.0]], [1])
    ranked = np.array([[3, 1]], dtype=np.int32)
    assert (
        recall_at_n(ranked, [1], n=2) == {2: 1.0} and match_errors(ranked, [1]).dtype == np.int64
    )
    assert recall_at_n(np.array([[3, 1]], dtype=np.uint8), [2], n=(2, 1), tolerance=1) == {
        2: 1.0,
        1: 1.0,
    }


# -- behaviours pinned down by the surviving mutants of docs/mutation.md -------------------


def test_recall_n_forms_and_their_errors():
    ranked = [[0, 1], [2, 1], [1, 0]]
    true = [0, 1, 2]
    expected = {1: 1 / 3, 2: 2 / 3}
    assert recall_at_n(ranked, true, n=np.array([[1, 2]])) == expected  # any array of N, flattened
    assert recall_at_n(ranked, true, n=range(1, 3)) == expected
    message = "^n must be an integer or a sequence of integers; got "
    for bad in (None, 2.0, "12", b"1"):
        with pytest.raises(TypeError, match=message + re.escape(repr(bad)) + "$"):
            recall_at_n(ranked, true, n=bad)

    class OneDimensionalNotIterable:  # has an array form, but list() cannot read it
        def __array__(self, dtype=None, copy=None):
            return np.array([1, 2])

    with pytest.raises(TypeError, match=message + "<"):
        recall_at_n(ranked, true, n=OneDimensionalNotIterable())
    for bad, shown in (([[1, 2]], "[1, 2]"), ((1, True), "True")):  # nested N, a bool N
        with pytest.raises(TypeError, match=f"^n must be an integer; got {re.escape(shown)}$"):
            recall_at_n(ranked, true, n=bad)


def test_recall_true_places_count_must_match():
    with pytest.raises(
        ValueError,
        match=re.escape("true_places has 1 entries; expected 2 (one per row of ranked_places)"),
    ):
        recall_at_n([[1], [2]], [1])


# -- McNemar ----------------------------------------------------------------------------
def test_mcnemar_hand_computed():
    from hopslite import mcnemar

    # 6 queries only a gets, 0 only b: p = 2 * C(6, 0) / 2**6
    a = [1, 1, 1, 1, 1, 1, 1, 0, 0, 1]
    b = [0, 0, 0, 0, 0, 0, 1, 0, 0, 1]
    assert mcnemar(a, b) == ((6, 0), 2 / 64)
    assert mcnemar(b, a) == ((0, 6), 2 / 64)  # symmetric p, swapped counts
    # b = 1, c = 4: p = 2 * (C(5,0) + C(5,1)) / 32 = 12 / 32
    a = np.array([True, False, False, False, False, True])
    b = np.array([False, True, True, True, True, True])
    discordant, p = mcnemar(a, b)
    assert discordant == (1, 4) and p == 12 / 32
    # no discordant query, or as many each way: p = 1
    assert mcnemar([True, False], [True, False]) == ((0, 0), 1.0)
    assert mcnemar([True, False], [False, True]) == ((1, 1), 1.0)


def test_mcnemar_matches_scipy():
    from scipy.stats import binomtest

    from hopslite import mcnemar

    rng = np.random.default_rng(3)
    for q, pa, pb in [(40, 0.5, 0.6), (300, 0.7, 0.72), (1000, 0.3, 0.38), (7, 0.5, 0.5)]:
        a = rng.random(q) < pa
        b = rng.random(q) < pb
        (only_a, only_b), p = mcnemar(a, b)
        assert (only_a, only_b) == (int((a & ~b).sum()), int((b & ~a).sum()))
        if only_a + only_b:
            assert p == pytest.approx(binomtest(only_a, only_a + only_b, 0.5).pvalue, rel=1e-9)
        assert 0 < p <= 1


def test_mcnemar_detects_a_real_difference_and_not_a_null_one():
    from hopslite import mcnemar

    rng = np.random.default_rng(0)
    a = rng.random(2000) < 0.6
    assert mcnemar(a, a | (rng.random(2000) < 0.2)).pvalue < 1e-6  # b fixes many, breaks none
    assert mcnemar(a, rng.permutation(a)).pvalue > 0.05  # same recall, reshuffled


def test_mcnemar_errors():
    from hopslite import mcnemar

    with pytest.raises(
        ValueError,
        match=r"hits_b has 2 queries; expected 3 like hits_a "
        r"\(the two methods must answer the same queries\)$",
    ):
        mcnemar([1, 0, 1], [1, 0])
    with pytest.raises(ValueError, match=r"hits_a is empty"):
        mcnemar([], [])
    with pytest.raises(ValueError, match=r"hits_a must be a 1-D \(Q,\) vector .* shape \(2, 2\)"):
        mcnemar([[1, 0], [0, 1]], [1, 0])
    with pytest.raises(ValueError, match=r"hits_b must hold only 0/1 .* got 2 at index 1"):
        mcnemar([1, 0], [1, 2])
    with pytest.raises(TypeError, match=r"hits_a must be bool or 0/1 numbers; got dtype <U1"):
        mcnemar(["a", "b"], [1, 0])
    with pytest.raises(ValueError, match=r"hits_a must hold only 0/1"):
        mcnemar([0.5, 1.0], [1, 0])


def test_holm_matches_its_definition_and_keeps_nan():
    from hopslite.metrics import holm

    p = np.array([0.01, 0.04, 0.03, np.nan, 0.5])
    adjusted = holm(p)
    # m = 4 tests: sorted 0.01*4, 0.03*3, 0.04*2, 0.5*1, then running maxima
    np.testing.assert_allclose(adjusted[[0, 2, 1, 4]], [0.04, 0.09, 0.09, 0.5])
    assert np.isnan(adjusted[3])
    assert (adjusted >= np.nan_to_num(p, nan=0))[~np.isnan(p)].all()
    np.testing.assert_allclose(holm([0.2]), [0.2])  # one test: unchanged
    np.testing.assert_allclose(holm([0.6, 0.7]), [1.0, 1.0])  # capped at 1
    with pytest.raises(ValueError, match=r"pvalues must lie in \[0, 1\]; got \[1.5\]"):
        holm([0.1, 1.5])


def test_holm_bounds_and_float32_input():
    from hopslite.metrics import holm

    # 0 and 1 are p-values: 0 * 3, then max(0, 0.25 * 2), then max(0.5, 1 * 1)
    np.testing.assert_array_equal(holm([1.0, 0.0, 0.25]), [1.0, 0.0, 0.5])
    # the message lists the first three values outside [0, 1], and only those
    with pytest.raises(
        ValueError, match=r"^pvalues must lie in \[0, 1\]; got \[-0.5, 2.0, 1.5\]$"
    ):
        holm([0.0, -0.5, 1.0, 2.0, 1.5, -1.0])
    # float32 p-values are adjusted in float64: 3 * float32(0.1), not its float32 rounding
    p32 = np.array([0.1, 0.5, 0.9], dtype=np.float32)
    adjusted = holm(p32)
    assert adjusted.dtype == np.float64
    np.testing.assert_array_equal(adjusted, [3 * np.float64(p32[0]), 1.0, 1.0])
    assert adjusted[0] != np.float64(np.float32(adjusted[0]))  # the two differ
