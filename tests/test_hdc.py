import re
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hopslite import (
    PlaceSignatures,
    bind,
    bundle,
    cosine_similarity,
    gaussian_projection,
    permute,
    project,
)
from hopslite.hdc import normalize_rows


def test_bundle_hand_computed():
    a = [[1, 2], [3, 4]]
    b = [[10, 20], [30, 40]]
    np.testing.assert_array_equal(bundle([a, b]), [[11, 22], [33, 44]])
    assert bundle([a, b]).dtype == np.float32
    np.testing.assert_array_equal(bundle(np.array([a, b])), bundle([a, b]))


def test_bundle_normalize_inputs():
    out = bundle([[[3, 4]], [[0, 2]]], normalize_inputs=True)
    np.testing.assert_allclose(out, [[0.6, 1.8]], rtol=1e-6)


def test_bundle_bad_input():
    with pytest.raises(ValueError, match=r"reference_sets\[1\] has shape"):
        bundle([np.ones((3, 4)), np.ones((3, 5))])
    with pytest.raises(ValueError, match="all-zero"):
        bundle([np.zeros((2, 2))], normalize_inputs=True)
    with pytest.raises(ValueError, match="non-finite"):
        bundle([[[np.nan, 1.0]]])


def test_place_signatures_stack_equals_bundle(rng):
    sets = rng.standard_normal((4, 10, 8)).astype(np.float32)
    sig = PlaceSignatures(10, 8)
    for s in sets:
        sig.add(s)
    assert sig.n_traverses == 4
    np.testing.assert_allclose(sig.signatures, bundle(sets), rtol=1e-6)
    np.testing.assert_allclose(PlaceSignatures.from_sets(sets).signatures, bundle(sets), rtol=1e-6)


def test_place_signatures_is_read_only_and_checks_shape(rng):
    sig = PlaceSignatures.from_sets([rng.standard_normal((3, 2))])
    with pytest.raises(ValueError):
        sig.signatures[0, 0] = 1.0
    with pytest.raises(ValueError, match="descriptors has 4 rows; expected one per place \\(3\\)"):
        sig.add(np.ones((4, 2)))
    with pytest.raises(ValueError, match="descriptors has 3 columns; expected 2"):
        sig.add(np.ones((3, 3)))
    with pytest.raises(ValueError, match="n_places must be >= 1"):
        PlaceSignatures(0, 3)
    assert repr(sig) == "PlaceSignatures(n_places=3, dim=2, n_traverses=1)"


def test_bind_and_permute_are_invertible_and_dissimilar(rng):
    a = rng.choice([-1.0, 1.0], size=(1, 4096))
    b = rng.choice([-1.0, 1.0], size=(1, 4096))
    ab = bind(a, b)
    np.testing.assert_array_equal(bind(ab, b), a)
    assert abs(cosine_similarity(ab, a)[0, 0]) < 0.06
    p = permute(a, 3)
    np.testing.assert_array_equal(permute(p, -3), a)
    assert abs(cosine_similarity(p, a)[0, 0]) < 0.06
    np.testing.assert_array_equal(permute([[1, 2, 3]], 1), [[3, 1, 2]])
    with pytest.raises(ValueError, match="one shape"):
        bind(np.ones(3), np.ones(4))


def test_gaussian_projection_statistics_and_seed():
    g = gaussian_projection(1000, 200, seed=1)
    assert g.shape == (200, 1000) and g.dtype == np.float32
    assert abs(g.mean()) < 0.002
    assert abs(g.var() * 1000 - 1.0) < 0.02  # variance 1 / dim_in
    np.testing.assert_array_equal(g, gaussian_projection(1000, 200, seed=1))
    assert not np.array_equal(g, gaussian_projection(1000, 200, seed=2))
    with pytest.raises(ValueError, match="dim_out must be >= 1"):
        gaussian_projection(10, 0)


def test_project_hand_computed_and_errors():
    g = np.array([[1, 0, 0], [0, 1, 1]], dtype=np.float32)
    np.testing.assert_array_equal(project([[1, 2, 3]], g), [[1, 5]])
    with pytest.raises(ValueError, match=r"descriptors have 2 dimensions but matrix expects 3"):
        project([[1, 2]], g)


def _jl_eps(dim_out: int, n_pairs: int, delta: float) -> float:
    """Smallest eps with n_pairs * 2 exp(-o (eps^2/2 - eps^3/3) / 2) <= delta.

    The per-pair tail bound is Dasgupta & Gupta (2003), lemma 2.2; the union over all
    pairs makes the test fail with probability at most ``delta``.
    """
    target = 2 * np.log(2 * n_pairs / delta) / dim_out
    grid = np.linspace(1e-4, 1.0, 100_000)
    return float(grid[np.argmax(grid**2 / 2 - grid**3 / 3 >= target)])


@given(seed=st.integers(0, 2**31 - 1), dim_out=st.sampled_from([256, 512, 1024]))
def test_projection_keeps_distances_within_jl_bound(seed, dim_out):
    """Johnson-Lindenstrauss on seeded random data: every squared pairwise distance
    (and every squared norm) is kept within a factor 1 +- eps."""
    rng = np.random.default_rng(seed)
    n_points, dim_in = 20, 2048
    x = rng.standard_normal((n_points, dim_in)).astype(np.float32)
    x = np.vstack([x, np.zeros((1, dim_in), np.float32)])  # the origin: norms too
    y = project(x, gaussian_projection(dim_in, dim_out, seed=seed + 1))
    y *= np.sqrt(dim_in / dim_out)  # entries N(0, 1/dim_in): rescale to keep norms
    off = ~np.eye(len(x), dtype=bool)
    dx = ((x[:, None] - x[None]) ** 2).sum(-1)[off]
    dy = ((y[:, None] - y[None]) ** 2).sum(-1)[off]
    eps = _jl_eps(dim_out, n_pairs=len(x) * (len(x) - 1) // 2, delta=1e-6)
    ratio = dy / dx
    assert ratio.min() > 1 - eps and ratio.max() < 1 + eps, (ratio.min(), ratio.max(), eps)


def test_random_hypervectors():
    from hopslite import random_hypervectors

    g = random_hypervectors(5, 100, seed=3)
    assert g.shape == (5, 100) and g.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(g, axis=1), 1, rtol=1e-6)
    np.testing.assert_array_equal(g, random_hypervectors(5, 100, seed=3))
    b = random_hypervectors(4, 1000, kind="bipolar", seed=1)
    assert set(np.unique(b)) == {-1.0, 1.0}
    with pytest.raises(ValueError, match="kind must be"):
        random_hypervectors(2, 3, kind="binary")


def test_normalize_rows_keeps_shape_and_dtype_and_rejects_zero_vectors():
    from hopslite.hdc import normalize_rows

    sets = np.random.default_rng(3).standard_normal((2, 4, 5)).astype(np.float32)
    unit = normalize_rows(sets, "sets")
    assert unit.shape == sets.shape and unit.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(unit, axis=-1), 1.0, rtol=1e-6)
    np.testing.assert_allclose(
        unit * np.linalg.norm(sets, axis=-1, keepdims=True), sets, rtol=1e-6
    )
    sets[1, 2] = 0
    with pytest.raises(ValueError, match=r"sets has all-zero rows; .* index \(1, 2\)"):
        normalize_rows(sets, "sets")


# -- behaviours pinned down by the surviving mutants of docs/mutation.md -------------------


def test_signature_overflow_is_caught_by_sign_and_exact_sums_near_the_limit_kept():
    big = np.full((2, 3), 3e38, dtype=np.float32)
    for sign in (1, -1):  # the bound must use the largest magnitude, of either sign
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(
                ValueError,
                match=re.escape(
                    "adding reference_sets[1] overflows the float32 signatures (entries up to 3e+38 on sums "
                    "up to 3e+38); rescale the descriptors (cosine matching ignores each row's scale)"
                ),
            ):
                bundle([sign * big, sign * big])
    # sums that pass the float32 limit only on the way: checked, then kept exactly
    sig = PlaceSignatures(2, 3).add(big).add(-big)
    np.testing.assert_array_equal(sig.signatures, 0)
    sig.add(big / 2).add(big / 2)  # the bound after the checked add is the true peak, 3e38
    np.testing.assert_array_equal(sig.signatures, big)
    with pytest.raises(
        ValueError,
        match=r"^adding descriptors overflows .*entries up to 3e\+38 on sums up to 3e\+38\)",
    ):
        sig.add(big)
    np.testing.assert_array_equal(sig.signatures, big)  # unchanged by the rejected add
    assert sig.n_traverses == 4


def test_projection_of_extreme_rows_is_exact_and_float32():
    rng = np.random.default_rng(3)
    g = gaussian_projection(4, 3, seed=2)
    x = rng.standard_normal((4, 4))
    scales = np.array([[1e30], [1e-30], [1.0], [-1e-20]])
    for desc, matrix in ((x * scales, g), (x, g * np.array([[1e30], [1.0], [1e-30]]))):
        with np.errstate(all="raise"):  # a caller's strict floating-point setting
            out = project(desc.astype(np.float32), matrix.astype(np.float32))
        expected = (
            desc.astype(np.float32).astype(np.float64)
            @ matrix.astype(np.float32).astype(np.float64).T
        )
        assert out.dtype == np.float32
        np.testing.assert_allclose(out, expected, rtol=1e-5)
    with np.errstate(all="raise"):  # a product below float32's smallest number is 0, silently
        np.testing.assert_array_equal(
            project([[1e-30, 0.0]], [[1e-30, 1.0], [1.0, 0.0]]),
            np.array([[0.0, 1e-30]], dtype=np.float32),
        )
    huge = np.full((1, 2), 3e38, dtype=np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(
            ValueError,
            match=re.escape(
                "projecting descriptors (values up to 3e+38) with matrix (values up to 1) gives values "
                "beyond the float32 range; rescale the descriptors"
            ),
        ):
            project(huge, np.ones((1, 2)))


def test_hdc_errors_name_their_argument():
    with pytest.raises(ValueError, match="^dim_in must be >= 1; got 0$"):
        gaussian_projection(0, 4)
    with pytest.raises(ValueError, match="^dim must be >= 1; got 0$"):
        PlaceSignatures(3, 0)
    with pytest.raises(
        ValueError,
        match=r"^x has all-zero rows; they cannot be L2-normalised \(the first at index \(1,\)\)$",
    ):
        normalize_rows(np.array([[1.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(ValueError, match="^descriptors contains 1 non-finite"):
        project([[np.nan, 1.0]], np.ones((2, 2)))
    with pytest.raises(ValueError, match="^matrix contains 1 non-finite"):
        project(np.ones((1, 2)), [[np.inf, 1.0]])
    np.testing.assert_array_equal(
        gaussian_projection(8, 4), gaussian_projection(8, 4, seed=0)
    )  # seed 0 by default


def test_bind_and_permute_reject_bad_hypervectors_by_name_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning on the way to the errors
        for a, b, message in (
            ([np.nan, 1.0], [1.0, 1.0], "^a holds NaN or inf$"),
            ([1.0, 1.0], [1.0, -np.inf], "^b holds NaN or inf$"),
            ([1e39, 1.0], [1.0, 1.0], "^a holds values beyond the float32 range$"),
            ([1.0, 1.0], [1.0, -1e39], "^b holds values beyond the float32 range$"),
        ):
            with pytest.raises(ValueError, match=message):
                bind(a, b)
        with pytest.raises(TypeError, match="^a must hold real numbers; got dtype <U1$"):
            bind(["a"], [1.0])
        with pytest.raises(TypeError, match="^b must hold real numbers; got dtype complex128$"):
            bind([1.0], [1j])
        with pytest.raises(
            ValueError,
            match=re.escape(
                "bind overflows float32 (entries of a up to 3e+20, of b up to 2e+20); "
                "rescale the inputs"
            ),
        ):
            bind([1.0, -3e20], [1.0, 2e20])
        with pytest.raises(ValueError, match="^x holds NaN or inf$"):
            permute([[1.0, np.inf]])
        with pytest.raises(ValueError, match="^x holds values beyond the float32 range$"):
            permute([[1.0, 1e39]])
    # a product near the float32 limit is not an overflow: 2**63 * 2**63 = 2**126
    np.testing.assert_array_equal(bind([2.0**63, 2.0], [-(2.0**63), 3.0]), [-(2.0**126), 6.0])


def test_permute_takes_only_integer_shifts():
    x = [[1.0, 2.0, 3.0]]
    for shifts in (np.int64(2), np.array(2), -1):
        np.testing.assert_array_equal(permute(x, shifts), [[2.0, 3.0, 1.0]])
    for shifts, shown in ((True, "True"), (np.True_, "np.True_"), (1.7, "1.7"), ("1", "'1'")):
        with pytest.raises(
            TypeError,
            match=f"^shifts must be an integer number of positions; got {re.escape(shown)}$",
        ):
            permute(x, shifts)
