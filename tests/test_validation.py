import re
import warnings

import numpy as np
import pytest

import hopslite as hl
from hopslite import cosine_similarity
from hopslite._validation import (
    check_descriptors_labels,
    check_index_array,
    check_labels,
    check_matrix,
    check_positive_int,
    check_reference_sets,
    check_seed,
    check_tolerance,
)
from hopslite.metrics import recall_at_n


def test_check_matrix_converts_to_contiguous_float32():
    out = check_matrix([[1, 2], [3, 4]], "x")
    assert out.dtype == np.float32 and out.flags.c_contiguous
    np.testing.assert_array_equal(out, [[1, 2], [3, 4]])


def test_check_matrix_no_copy_when_already_float32():
    x = np.ones((3, 2), dtype=np.float32)
    assert check_matrix(x, "x") is x


@pytest.mark.parametrize(
    "value, message",
    [
        (np.ones(3), r"x must be 2-D .* got 1-D shape \(3,\)"),
        (np.ones((2, 2, 2)), r"got 3-D"),
        (np.ones((0, 4)), r"x is empty: shape \(0, 4\)"),
        (np.ones((4, 0)), r"x is empty"),
        (np.array([[1.0, np.nan]]), r"x contains 1 non-finite .* row 0, column 1"),
        (np.array([[1.0, 2.0], [np.inf, 0]]), r"row 1, column 0"),
        ([[1, 2], [3]], r"x could not be read"),
    ],
)
def test_check_matrix_rejects(value, message):
    with pytest.raises(ValueError, match=message):
        check_matrix(value, "x")


@pytest.mark.parametrize("value", ["abc", None, np.array([["a", "b"]]), np.ones((2, 2)) * 1j])
def test_check_matrix_type_errors(value):
    with pytest.raises(TypeError, match="x"):
        check_matrix(value, "x")


def test_check_matrix_zero_rows_and_columns():
    with pytest.raises(ValueError, match=r"x has 1 all-zero rows .* row 1"):
        check_matrix([[1, 0], [0, 0]], "x", nonzero_rows=True)
    with pytest.raises(ValueError, match="x has 2 columns; expected 3"):
        check_matrix([[1, 0]], "x", n_cols=3)


def test_check_reference_sets_shapes():
    sets = check_reference_sets([np.ones((3, 2)), np.zeros((3, 2))])
    assert sets.shape == (2, 3, 2) and sets.dtype == np.float32
    with pytest.raises(
        ValueError,
        match=r"reference_sets\[1\] has shape \(4, 2\); expected \(3, 2\) like reference_sets\[0\]",
    ):
        check_reference_sets([np.ones((3, 2)), np.ones((4, 2))])
    with pytest.raises(ValueError, match="holds 0 sets"):
        check_reference_sets([])
    with pytest.raises(ValueError, match=r"got an array of shape \(3, 2\)"):
        check_reference_sets(np.ones((3, 2)))
    with pytest.raises(TypeError, match=r"reference_sets must be a sequence .* got a int"):
        check_reference_sets(5)
    with pytest.raises(ValueError, match=r"reference_sets\[1\] contains 1 non-finite"):
        check_reference_sets([np.ones((2, 2)), [[1, np.nan], [1, 1]]])


def test_check_positive_int_and_labels():
    assert check_positive_int(np.int64(3), "k", maximum=3) == 3
    with pytest.raises(ValueError, match="k must be <= 2; got 3"):
        check_positive_int(3, "k", maximum=2)
    with pytest.raises(ValueError, match="k must be >= 1; got 0"):
        check_positive_int(0, "k")
    with pytest.raises(TypeError, match="k must be an integer; got 1.5"):
        check_positive_int(1.5, "k")
    with pytest.raises(TypeError, match="k must be an integer; got True"):
        check_positive_int(True, "k")
    assert check_labels([1.0, 2.0], "t").dtype == np.int64
    with pytest.raises(TypeError, match="t must hold integers; got dtype float64"):
        check_labels([1.5], "t")
    with pytest.raises(ValueError, match="t has 2 entries; expected 3"):
        check_labels([1, 2], "t", n=3)


def test_finite_fast_path_still_locates_bad_values_and_survives_overflow():
    x = np.full((3, 4), 3e38, dtype=np.float32)  # the sum overflows; entries are finite
    assert check_matrix(x, "x") is x
    x[2, 1] = np.nan
    with pytest.raises(ValueError, match="row 2, column 1"):
        check_matrix(x, "x")


def test_rows_too_small_to_square_are_rescaled_not_rejected():
    # a tiny row is not a zero row: cosine arithmetic rescales it exactly
    x = check_matrix([[1e-30, 0.0], [1, 1]], "x", nonzero_rows=True, scaled=True)
    np.testing.assert_array_equal(x[1], [1, 1])
    assert 0.5 <= x[0, 0] < 1 and x[0, 1] == 0
    with pytest.raises(ValueError, match="all-zero rows"):
        check_matrix([[0.0, -0.0], [1, 1]], "x", nonzero_rows=True)


def test_type_errors_describe_what_came():
    from hopslite._validation import check_condition_sets

    with pytest.raises(TypeError, match=r"^x must be a 2-D numeric array; got a NoneType$"):
        check_matrix(None, "x")
    with pytest.raises(TypeError, match=r"^x must be a 2-D numeric array; got a str$"):
        check_matrix("abc", "x")
    with pytest.raises(TypeError, match=r"^x must hold real numbers; got dtype complex128$"):
        check_matrix(np.ones((2, 2)) * 1j, "x")
    with pytest.raises(
        ValueError,
        match=r"^x could not be read as a numeric array \(ragged rows or mixed types\?\)$",
    ):
        check_matrix(np.array([[1], "a"], dtype=object), "x")
    with pytest.raises(
        TypeError,
        match=r"^s must be a sequence of \(M, D\) arrays or one \(K, M, D\) array; got a dict$",
    ):
        check_reference_sets({"a": np.ones((2, 2))}, "s")
    with pytest.raises(
        TypeError, match=r"^d must be a mapping \{condition name: \(M, D\) array\}; got a list$"
    ):
        check_condition_sets([np.ones((2, 2))], "d")


def test_check_reference_sets_converts_every_set():
    sets = check_reference_sets([[[1, 2]], np.array([[3, 4]], dtype=np.float64)], dtype=np.float64)
    assert sets.dtype == np.float64 and sets.tolist() == [[[1.0, 2.0]], [[3.0, 4.0]]]
    sets = check_reference_sets(np.arange(12).reshape(3, 2, 2))
    assert sets.dtype == np.float32 and sets.shape == (3, 2, 2) and sets[2, 1, 1] == 11
    with pytest.raises(ValueError, match=r"^reference_sets\[0\] contains 1 non-finite"):
        check_reference_sets([[[np.inf, 1.0]], [[1.0, 1.0]]])
    with pytest.raises(ValueError, match=r"^reference_sets holds 1 sets; at least 2 needed$"):
        check_reference_sets([np.ones((2, 2))], min_sets=2)


def test_check_labels_shapes_and_values():
    out = check_labels(np.array([3, 1], dtype=np.int32), "t")
    assert out.dtype == np.int64 and out.tolist() == [3, 1]
    x = np.array([4, 5], dtype=np.int64)
    assert check_labels(x, "t") is x  # no copy when already int64
    assert check_labels([2.0, -1.0], "t").tolist() == [2, -1]
    assert check_labels([], "t").shape == (0,)
    with pytest.raises(ValueError, match=r"^t must be 1-D; got shape \(1, 2\)$"):
        check_labels([[1, 2]], "t")
    with pytest.raises(TypeError, match=r"^t must hold integers; got dtype float64$"):
        check_labels([np.nan], "t")
    with pytest.raises(TypeError, match=r"^t must hold integers; got dtype <U1$"):
        check_labels(["a"], "t")


def test_check_condition_sets():
    from hopslite._validation import check_condition_sets

    out = check_condition_sets({"day": [[1, 0], [0, 2]], "night": np.ones((2, 2), np.float64)})
    assert list(out) == ["day", "night"]
    assert all(v.dtype == np.float32 and v.shape == (2, 2) for v in out.values())
    np.testing.assert_array_equal(out["day"], [[1, 0], [0, 2]])
    with pytest.raises(
        ValueError, match=r"^descriptors holds 1 condition\(s\) \['day'\]; at least 2 are needed"
    ):
        check_condition_sets({"day": np.ones((2, 2))})
    with pytest.raises(
        TypeError, match=r"^descriptors keys must be non-empty condition names; got ''$"
    ):
        check_condition_sets({"day": np.ones((2, 2)), "": np.ones((2, 2))})
    with pytest.raises(
        TypeError, match=r"^descriptors keys must be non-empty condition names; got 3$"
    ):
        check_condition_sets({"day": np.ones((2, 2)), 3: np.ones((2, 2))})
    with pytest.raises(
        ValueError,
        match=r"^d\['night'\] has 3 places \(rows\); expected 2 like d\['day'\] \(row i must be place i",
    ):
        check_condition_sets({"day": np.ones((2, 2)), "night": np.ones((3, 2))}, "d")
    with pytest.raises(
        ValueError,
        match=r"^d\['dusk'\] has 3 dimensions; expected 2 like d\['day'\] \(every condition needs the same",
    ):
        check_condition_sets(
            {"day": np.ones((2, 2)), "night": np.ones((2, 2)), "dusk": np.ones((2, 3))}, "d"
        )
    with pytest.raises(ValueError, match=r"^descriptors\['night'\] has 1 all-zero rows"):
        check_condition_sets({"day": np.ones((2, 2)), "night": [[1, 1], [0, 0]]})


def test_check_condition_names():
    from hopslite._validation import check_condition_names

    known = {"sunny": 0, "dusk": 1}  # any container of names: the keys of a dict of sets
    assert check_condition_names("dusk", known, "queries") == ["dusk"]  # one name, not letters
    assert check_condition_names(("dusk", "sunny"), known, "queries") == ["dusk", "sunny"]
    with pytest.raises(
        ValueError, match=r"^queries is empty; give at least one condition of \['sunny', 'dusk'\]$"
    ):
        check_condition_names([], known, "queries")
    with pytest.raises(
        ValueError,
        match=r"^order must name conditions of \['sunny', 'dusk'\]; "
        r"got unknown condition\(s\) \['fog', 'rain'\]$",
    ):
        check_condition_names(["sunny", "fog", "rain"], known, "order")
    with pytest.raises(
        ValueError, match=r"^queries lists a condition twice: \['dusk', 'sunny', 'dusk'\]$"
    ):
        check_condition_names(["dusk", "sunny", "dusk"], known, "queries")


def test_check_tolerance():
    from hopslite._validation import check_tolerance

    assert check_tolerance(np.int64(2)) == 2 and type(check_tolerance(np.int64(2))) is int
    assert check_tolerance(0) == 0
    with pytest.raises(
        TypeError, match=r"^tolerance must be an integer number of frames; got True$"
    ):
        check_tolerance(True)
    with pytest.raises(ValueError, match=r"^tolerance must be >= 0; got -1$"):
        check_tolerance(-1)


# -- behaviours pinned down by the surviving mutants of docs/mutation.md -------------------


def _cos64(q, r):
    q, r = np.asarray(q, dtype=np.float64), np.asarray(r, dtype=np.float64)
    return (q @ r.T) / np.outer(np.linalg.norm(q, axis=1), np.linalg.norm(r, axis=1))


def test_zero_dimensional_integer_arrays_count_as_integers():
    for value in (np.array(3), np.array(3, dtype=np.uint8)):
        assert check_positive_int(value, "k") == 3 and type(check_positive_int(value, "k")) is int
        assert check_seed(value) == 3 and check_tolerance(value) == 3
    for value in (np.array(3.0), np.array([3])):  # a float, a 1-D array: not integers
        with pytest.raises(TypeError, match="^k must be an integer; got"):
            check_positive_int(value, "k")


def test_check_seed_rejects_non_integers_by_name():
    for bad in (1.5, "3", None, True):
        with pytest.raises(
            TypeError, match=f"^seed must be a non-negative integer; got {re.escape(repr(bad))}$"
        ):
            check_seed(bad)
    with pytest.raises(ValueError, match="^seed must be a non-negative integer; got -1$"):
        check_seed(-1)
    with pytest.raises(TypeError, match="^s must be a non-negative integer"):
        check_seed(2.0, "s")


def test_dtype_errors_name_the_argument_and_what_came():
    q = np.ones((1, 2))
    with pytest.raises(TypeError, match="^dtype must be np.float32 or np.float64; got None$"):
        cosine_similarity(q, q, dtype=None)
    with pytest.raises(TypeError, match="^dtype must be np.float32 or np.float64; got int64$"):
        cosine_similarity(q, q, dtype=np.int64)
    with pytest.raises(
        TypeError, match="^dtype must be np.float32 or np.float64; got 'no such dtype'$"
    ):
        cosine_similarity(q, q, dtype="no such dtype")


def test_describe_an_object_with_a_shape_but_no_dtype():
    class Shaped:
        shape = (2, 3)

    with pytest.raises(TypeError, match=r"got an array of shape \(2, 3\) and dtype \?$"):
        check_reference_sets(Shaped())


def test_values_beyond_float32_are_rejected_or_rescaled_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning on the way to the ValueError
        with pytest.raises(
            ValueError,
            match=re.escape(
                "x holds values up to 1e+300, beyond the range of float32 "
                "(the dtype of the computation, max 3.4e+38)"
            ),
        ):
            check_matrix(np.array([[1e300, 1.0], [1.0, 1.0]]), "x")
        with pytest.raises(
            ValueError,
            match=r"^x contains 2 non-finite values \(NaN or inf\), the first at row 0, column 0$",
        ):
            check_matrix([[np.inf, -np.inf]], "x")
        # float64 rows beyond float32 (or below its smallest number) are rescaled from
        # the float64 values, so their cosines are the exact ones
        q = np.array([[1e300, 2e300], [3e-300, 1e-300], [-3e300, -4e300]])
        r = np.array([[1.0, 2.0], [1.0, 0.0], [3.0, 4.0]])
        np.testing.assert_allclose(
            cosine_similarity(q, r), _cos64(q / [[1e300], [1e-300], [1e300]], r), atol=1e-6
        )


def test_rows_underflowing_in_the_conversion_are_reported():
    with pytest.raises(
        ValueError,
        match=re.escape(
            "x has 2 rows that underflow to zero in float32 (the first is row 1); rescale them"
        ),
    ):
        check_matrix([[1.0, 1.0], [1e-50, 0.0], [2e-46, 1e-60]], "x")
    assert check_matrix(np.zeros((0, 2)), "x", allow_empty=True).shape == (0, 2)


def test_extreme_float32_rows_keep_exact_cosines_and_the_callers_array():
    # rows whose squares overflow, or fall into float32's subnormals, of both signs and
    # very different magnitudes in one matrix
    x = np.array(
        [[3e30, 4e30], [-3e30, -4e30], [3e-22, 4e-22], [-4e-25, 3e-25], [1e30, 1e-30]],
        dtype=np.float32,
    )
    before = x.copy()
    r = np.array([[3.0, 4.0], [1.0, 0.0], [-4.0, 3.0]], dtype=np.float32)
    with np.errstate(all="raise"):  # a caller's strict floating-point setting
        sims = cosine_similarity(x, r)
    np.testing.assert_allclose(sims, _cos64(x, r), atol=1e-6)
    np.testing.assert_array_equal(x, before)  # rescaled in a copy, never in place
    scaled = check_matrix(x, "x", scaled=True)
    peaks = np.abs(scaled).max(axis=1)
    assert np.all((peaks >= 0.5) & (peaks < 1)), peaks  # each row by its own power of two
    ratio = scaled[:, 0] / x[:, 0]  # column 0 never underflows here
    assert np.all(np.frexp(ratio)[0] == 0.5), ratio  # exact powers of two


@pytest.mark.skipif(
    np.finfo(np.longdouble).max <= np.finfo(np.float64).max,
    reason="long double is float64 on this platform",
)
def test_long_double_rows_beyond_float64_are_rescaled_from_their_own_values():
    q = np.array([[1, 2]], dtype=np.longdouble) * np.longdouble(10) ** 400
    np.testing.assert_allclose(
        cosine_similarity(q, [[1.0, 2.0], [2.0, -1.0]]), [[1.0, 0.0]], atol=1e-6
    )


def test_check_reference_sets_keeps_float64_values():
    third = np.full((2, 2), 1 / 3)  # not a float32 number
    sets = check_reference_sets([third, 2 * third], dtype=np.float64)
    np.testing.assert_array_equal(sets, [third, 2 * third])


def test_index_arrays_through_recall():
    # integral floats are accepted as true places
    assert recall_at_n([[0], [2]], [0.0, 2.0], n=1) == {1: 1.0}
    assert recall_at_n([[200], [1]], np.array([200.0, 3.0]), n=1) == {1: 0.5}
    for big in (2.0**63, 1e19):
        with pytest.raises(ValueError, match=r"^true_places holds values beyond the int64 range$"):
            recall_at_n([[0]], [big], n=1)
    # unsigned indices: int64's maximum is a place index, one more is not
    top = np.iinfo(np.int64).max
    assert recall_at_n(
        np.array([[top]], dtype=np.uint64), np.array([top], dtype=np.uint64), n=1
    ) == {1: 1.0}
    with pytest.raises(
        ValueError,
        match=r"^true_places holds 9223372036854775808, beyond the int64 range of place indices$",
    ):
        recall_at_n([[0]], np.array([2**63], dtype=np.uint64), n=1)
    with pytest.raises(
        ValueError,
        match=re.escape(
            "ranked_places holds negative place indices (the first, -2, at (1, 1)); indices must be >= 0"
        ),
    ):
        recall_at_n([[0, 1], [1, -2], [-3, 0]], [0, 1, 2], n=1)
    with pytest.raises(
        ValueError, match=r"^ranked_places could not be read as an array \(ragged rows\?\)"
    ):
        recall_at_n([[1, 2], [3]], [0, 1], n=1)
    with pytest.raises(
        ValueError,
        match=r"^ranked_places could not be read as an integer array \(ragged rows or mixed types\?\)$",
    ):
        recall_at_n([[1, None]], [0], n=1)
    with pytest.raises(ValueError, match=r"^true_places must be 1-D; got 2-D shape \(1, 1\)$"):
        recall_at_n([[1]], [[0]], n=1)
    with pytest.raises(
        TypeError, match=r"^true_places must hold integer place indices; got dtype float64$"
    ):
        recall_at_n([[1]], [0.5], n=1)
    assert check_index_array([3], "x", ndim=1).dtype == np.int64


def test_check_labels_ragged_input_names_the_argument():
    with pytest.raises(ValueError, match=r"^t could not be read as an array \(ragged\?\)"):
        check_labels([[1], [1, 2]], "t")


def test_check_descriptors_labels_pairs_a_matrix_with_one_label_per_row():
    x, y = check_descriptors_labels([[1, 0], [0, 2], [3, 3]], np.array([2.0, 0.0, 2.0]), "refs")
    assert (
        x.dtype == np.float32
        and x.shape == (3, 2)
        and y.dtype == np.int64
        and y.tolist() == [2, 0, 2]
    )
    with pytest.raises(ValueError, match=r"^refs has 1 all-zero rows .* row 1$"):
        check_descriptors_labels([[1, 0], [0, 0]], [0, 1], "refs")
    with pytest.raises(ValueError, match=r"^labels of refs has 1 entries; expected 2$"):
        check_descriptors_labels([[1, 0], [0, 1]], [0], "refs")
    with pytest.raises(TypeError, match="labels of refs must hold integers"):
        check_descriptors_labels([[1, 0]], [0.5], "refs")


# -- the shared checks of scalar arguments ----------------------------------------------
@pytest.mark.parametrize(
    "kwargs, good, bad, message",
    [
        (dict(low=0), 0, -1, "x must be a finite number >= 0; got -1"),
        (dict(low=0, low_open=True), 1e-9, 0, "x must be a finite number > 0; got 0"),
        (dict(high=2), 2, 2.5, "x must be a finite number <= 2; got 2.5"),
        (dict(high=2, high_open=True), 1.5, 2, "x must be a finite number < 2; got 2"),
        (dict(low=0, high=1), 1, 1.5, "x must be a number in [0, 1]; got 1.5"),
        (
            dict(low=0, high=1, low_open=True, high_open=True),
            0.5,
            1,
            "x must be a number in (0, 1); got 1",
        ),
        (dict(), -1e300, np.inf, "x must be a finite number; got inf"),
        (dict(low=0), np.float32(2), np.nan, "x must be a finite number >= 0; got nan"),
    ],
)
def test_check_real_bounds_and_messages(kwargs, good, bad, message):
    from hopslite._validation import check_real

    assert (
        check_real(good, "x", **kwargs) == float(good)
        and type(check_real(good, "x", **kwargs)) is float
    )
    with pytest.raises(ValueError, match=f"^{re.escape(message)}$"):
        check_real(bad, "x", **kwargs)


@pytest.mark.parametrize(
    "bad", [True, np.bool_(False), "1", None, [1.0], np.array([1.0, 2.0]), 1j]
)
def test_check_real_type_errors_name_the_argument(bad):
    from hopslite._validation import check_real

    with pytest.raises(TypeError, match=r"^rho must be a number in \[0, 1\]; got "):
        check_real(bad, "rho", low=0, high=1)
    assert check_real(np.array(0.5), "rho", low=0, high=1) == 0.5  # a 0-d array is a number


def test_check_int_bounds_and_check_seed_sequences():
    from hopslite._validation import check_int, check_seed

    assert check_int(0, "n", minimum=0) == 0 and check_int(np.int8(5), "n", maximum=5) == 5
    with pytest.raises(ValueError, match="^n must be <= 5; got 6$"):
        check_int(6, "n", maximum=5)
    with pytest.raises(TypeError, match="^n must be an integer; got 1.0$"):
        check_int(1.0, "n")
    seq = np.random.SeedSequence(3)
    assert check_seed(seq) is seq
    with pytest.raises(TypeError, match="^seed must be a non-negative integer; got SeedSequence"):
        check_seed(seq, allow_sequence=False)


# -- the checked-array path ---------------------------------------------------------------
def test_assume_checked_skips_the_value_scans_only_inside_the_block():
    from hopslite._validation import assume_checked, check_matrix

    bad = np.array([[np.nan, 1.0], [0.0, 0.0]])
    with assume_checked():
        out = check_matrix(bad, "x", nonzero_rows=True)
        assert out.dtype == np.float32 and out.flags.c_contiguous
        with pytest.raises(ValueError, match="must be 2-D"):  # shapes are still checked
            check_matrix(np.ones(3), "x")
        with pytest.raises(TypeError, match="must hold real numbers"):
            check_matrix(np.array([["a"]]), "x")
    with pytest.raises(ValueError, match="non-finite"):
        check_matrix(bad, "x")
    with pytest.raises(ValueError, match="all-zero rows"):
        check_matrix(bad[1:], "x", nonzero_rows=True)


def test_assume_checked_is_reset_after_an_error():
    from hopslite._validation import assume_checked, check_matrix

    with pytest.raises(RuntimeError):
        with assume_checked():
            raise RuntimeError
    with pytest.raises(ValueError, match="non-finite"):
        check_matrix([[np.inf]], "x")


def test_assume_checked_still_rescales_extreme_rows():
    from hopslite._validation import assume_checked, check_matrix

    huge = np.full((1, 4), 1e30, dtype=np.float32)
    with assume_checked():
        scaled = check_matrix(huge, "x", scaled=True)
    np.testing.assert_array_equal(scaled, check_matrix(huge, "x", scaled=True))
    assert float(scaled.max()) < 1
    # float64 rows beyond float32 are rescaled from their float64 values, as outside:
    # the largest magnitude 2**201 = 0.5 * 2**202, so the row is divided by 2**202
    wide = np.array([[2.0**200, -(2.0**201)], [1.0, 2.0]])
    with assume_checked():
        scaled = check_matrix(wide, "x", scaled=True)
    np.testing.assert_array_equal(scaled, [[0.25, -0.5], [1.0, 2.0]])
    np.testing.assert_array_equal(scaled, check_matrix(wide, "x", scaled=True))
    # without scaled=True the rows keep their values, as outside the block
    tiny = np.full((2, 2), 1e-30, dtype=np.float32)
    with assume_checked():
        same = check_matrix(tiny, "x")
    np.testing.assert_array_equal(same, tiny)
    np.testing.assert_array_equal(same, check_matrix(tiny, "x"))


def test_the_maps_and_the_sweeps_reject_bad_input_after_using_the_checked_path():
    from hopslite.experiments.reduction import best_single_reference, projection_sweep

    rng = np.random.default_rng(0)
    sets = rng.standard_normal((3, 20, 8)).astype(np.float32)
    hops = hl.HOPS(sets)
    hops.rank(sets[0])  # the checked path runs inside rank
    single = hl.SingleReference(sets[1])
    single.rank(sets[0])
    for ref_map in (hops, single):
        bad = sets[0].copy()
        bad[3, 2] = np.nan
        with pytest.raises(ValueError, match="^queries contains 1 non-finite values"):
            ref_map.rank(bad)
        bad[3] = 0
        with pytest.raises(ValueError, match="^queries has 1 all-zero rows"):
            ref_map.rank(bad)
    descs = {c: x for c, x in zip("abc", sets)}
    assert projection_sweep(descs, ["a"], dims=[4, 8], seeds=[0]).shape[0] == 4
    for value, message in ((np.nan, "non-finite"), (0.0, "all-zero")):
        bad = {**descs, "b": descs["b"].copy()}
        bad["b"][5] = value
        with pytest.raises(ValueError, match=message):
            projection_sweep(bad, ["a"], dims=[4], seeds=[0])
        with pytest.raises(ValueError, match=message):
            best_single_reference(bad, "a")
    with pytest.raises(ValueError, match="non-finite"):
        hl.top_k([[np.nan, 1.0]], [[1.0, 0.0]])


def test_a_projected_zero_row_is_named_not_ranked(monkeypatch):
    from hopslite.experiments import reduction

    def project_with_a_zero_row(x, g):
        out = hl.project(x, g)
        if x[0, 0] == descs["b"][0, 0]:
            out[2] = 0  # as if place 2 of b fell into the null space of the projection
        return out

    descs = {
        c: np.random.default_rng(i).standard_normal((6, 8)).astype(np.float32)
        for i, c in enumerate("ab")
    }
    monkeypatch.setattr(reduction, "project", project_with_a_zero_row)
    with pytest.raises(ValueError, match=r"^'b' projected to 2 dimensions has 1 all-zero rows"):
        reduction.projection_sweep(descs, ["a"], dims=[2, 8], seeds=[0], methods=["HOPS"])


def test_check_reference_list_checks_like_check_reference_sets():
    from hopslite._validation import check_reference_list

    sets = [np.ones((3, 2)), np.ones((3, 2), dtype=np.float32)]
    out = check_reference_list(sets)
    assert [a.dtype for a in out] == [np.float32, np.float32] and out[1] is sets[1]
    np.testing.assert_array_equal(np.stack(out), check_reference_sets(sets))
    with pytest.raises(
        ValueError, match=r"reference_sets\[1\] has shape \(2, 2\); expected \(3, 2\)"
    ):
        check_reference_list([np.ones((3, 2)), np.ones((2, 2))])
