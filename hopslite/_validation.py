"""Argument checks shared by every public function (one place, scikit-learn style).

Each helper turns its input into a validated NumPy array and names the argument in
every error, so that a caller sees what was expected and what came.
"""

from __future__ import annotations

import contextlib
import contextvars
import numbers
from collections.abc import Iterator, Mapping, Sequence

import numpy as np

__all__: list[str] = []  # private module


def _describe(value) -> str:
    shape = getattr(value, "shape", None)
    if shape is not None:
        return f"an array of shape {tuple(shape)} and dtype {getattr(value, 'dtype', '?')}"
    return f"a {type(value).__name__}"


#: Floating dtypes a computation may run in (the ``dtype=`` arguments).
FLOAT_DTYPES = (np.float32, np.float64)


def check_float_dtype(dtype, name: str = "dtype") -> np.dtype:
    """Return ``dtype`` as a NumPy dtype if it is float32 or float64, else raise."""
    if dtype is None:  # np.dtype(None) would silently mean float64
        raise TypeError(f"{name} must be np.float32 or np.float64; got None")
    try:
        out = np.dtype(dtype)
    except TypeError:
        raise TypeError(f"{name} must be np.float32 or np.float64; got {dtype!r}") from None
    if out not in [np.dtype(t) for t in FLOAT_DTYPES]:
        raise TypeError(f"{name} must be np.float32 or np.float64; got {out}")
    return out


def _first_nonfinite(arr: np.ndarray) -> tuple | None:
    """Index of the first NaN or inf of ``arr``, or None when every entry is finite.

    A finite sum proves every entry finite (NaN and inf propagate); only when the sum
    is not finite (bad entries, or an overflow of the sum) is the element-wise check run.
    """
    if arr.dtype.kind not in "fc":
        return None
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.add.reduce(arr, axis=None)
    if np.isfinite(total):
        return None
    bad = np.argwhere(~np.isfinite(arr))
    return tuple(int(i) for i in bad[0]) if len(bad) else None


def zero_rows(x: np.ndarray) -> np.ndarray:
    """Boolean mask of the rows (last axis) whose entries are all exactly zero.

    Exact, unlike a test on the norm (which underflows to 0 for tiny rows and
    overflows to inf for huge ones), and without an (N, D) temporary.
    """
    return (x.max(axis=-1) == 0) & (x.min(axis=-1) == 0)


def _safe_norm_range(dtype: np.dtype) -> tuple[float, float]:
    """Squared row norms inside which cosine arithmetic in ``dtype`` is exact-safe.

    Above ``hi`` a dot product or squared norm could overflow (|q . r| <= |q| |r|);
    below ``lo`` the squares of the largest entries lose bits to subnormals.
    """
    info = np.finfo(dtype)
    return float(info.tiny) / float(info.eps), float(info.max) / 16


def scale_rows(x: np.ndarray, source: np.ndarray | None = None) -> np.ndarray:
    """Rescale by a power of two every row whose squared norm is outside the safe range.

    Cosine similarity does not depend on a row's positive scale, and multiplying by a
    power of two is exact, so the cosines computed from the result are the ones the
    ordinary-magnitude rows would give. Rows inside the range are untouched, and when
    every row is inside it ``x`` itself is returned: results on ordinary inputs are
    bit-identical to unscaled arithmetic.

    Parameters
    ----------
    x : float array (..., D)
        Rows along the last axis, in the dtype of the computation.
    source : array (..., D), optional
        The same values before conversion to ``x``'s dtype (wider, or integers); the
        out-of-range rows are rescaled from it, so that values that overflowed or
        underflowed in the conversion are recovered.

    Returns
    -------
    float array of ``x``'s dtype and shape; a new array when any row was rescaled.
    Every row that is not all zero then has its largest magnitude in [0.5, 1).
    """
    lo, hi = _safe_norm_range(x.dtype)
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        sq = np.einsum("...d,...d->...", x, x)
    bad = ~((sq >= lo) & (sq <= hi))
    if not bad.any():
        return x
    src = x if source is None else source
    rows = src[bad]
    wide = np.result_type(rows.dtype, np.float64)
    rows = rows.astype(wide)
    peak = np.maximum(rows.max(axis=-1), -rows.min(axis=-1))
    nonzero = peak > 0
    exponent = np.zeros(peak.shape, dtype=np.int64)
    exponent[nonzero] = np.frexp(peak[nonzero])[1]
    out = np.array(x, copy=True)
    with np.errstate(under="ignore"):
        out[bad] = np.ldexp(rows, -exponent[:, None]).astype(x.dtype)
    return out


_ASSUME_CHECKED = contextvars.ContextVar("hopslite_assume_checked", default=False)


@contextlib.contextmanager
def assume_checked() -> Iterator[None]:
    """Within the block, :func:`check_matrix` trusts the values of the arrays it gets.

    The checked-array path of the internal calls (scikit-learn's ``assume_finite``):
    a public function checks its arguments once, then calls other functions on arrays
    that have passed those checks (or that it made, with the same guarantees) inside
    this block, so that each array is scanned once. Inside, :func:`check_matrix` still
    converts the type, checks the shape and rescales rows (``scaled``), but skips the
    scans of the values: NaN and inf, values beyond the dtype's range, rows that
    underflow to zero and all-zero rows. Never wrap a call on a caller's unchecked
    array in it; the public functions check as before outside it.

    Examples
    --------
    >>> import numpy as np
    >>> bad = np.array([[np.nan, 1.0]])
    >>> with assume_checked():
    ...     check_matrix(bad, "x").shape  # trusted: the caller promised checked values
    (1, 2)
    >>> check_matrix(bad, "x")
    Traceback (most recent call last):
    ...
    ValueError: x contains 1 non-finite values (NaN or inf), the first at row 0, column 0
    """
    token = _ASSUME_CHECKED.set(True)
    try:
        yield
    finally:
        _ASSUME_CHECKED.reset(token)


def check_matrix(
    x,
    name: str,
    *,
    dtype=np.float32,
    n_cols: int | None = None,
    nonzero_rows: bool = False,
    allow_empty: bool = False,
    scaled: bool = False,
) -> np.ndarray:
    """Return ``x`` as a C-contiguous 2-D array of ``dtype``, or raise naming ``name``.

    Parameters
    ----------
    x : array-like (N, D)
        One row per item (image, place, query).
    name : str
        The argument's name, used in error messages.
    dtype : numpy dtype
        Floating dtype of the returned array (no copy when ``x`` already has it).
    n_cols : int, optional
        Required number of columns D.
    nonzero_rows : bool
        Reject all-zero rows (cosine similarity is undefined for them).
    allow_empty : bool
        Accept N == 0 (D must still be positive).
    scaled : bool
        For cosine similarity only: rows whose magnitude would overflow or underflow
        the arithmetic of ``dtype`` are rescaled by a power of two (see
        :func:`scale_rows`); ordinary rows are returned bit for bit.

    Raises
    ------
    TypeError
        ``x`` is not numeric (strings, objects, complex numbers).
    ValueError
        Wrong number of dimensions, empty, non-finite values, values beyond the
        range of ``dtype``, wrong column count, all-zero rows.
    """
    dtype = check_float_dtype(dtype)
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be a 2-D numeric array; got {_describe(x)}")
    try:
        arr = np.asarray(x)
    except Exception as exc:  # ragged nested lists, for example
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if arr.dtype == object:
        raise ValueError(
            f"{name} could not be read as a numeric array (ragged rows or mixed types?)"
        )
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must hold real numbers; got dtype {arr.dtype}")
    if arr.ndim != 2:
        raise ValueError(
            f"{name} must be 2-D (n_items, n_dims); got {arr.ndim}-D shape {arr.shape}"
        )
    if arr.shape[1] == 0 or (arr.shape[0] == 0 and not allow_empty):
        raise ValueError(f"{name} is empty: shape {arr.shape}")
    if n_cols is not None and arr.shape[1] != n_cols:
        raise ValueError(f"{name} has {arr.shape[1]} columns; expected {n_cols}")
    source = arr
    with np.errstate(over="ignore"):
        arr = np.ascontiguousarray(arr, dtype=dtype)
    if _ASSUME_CHECKED.get():  # the values were checked by the caller (assume_checked)
        return scale_rows(arr, source if arr is not source else None) if scaled else arr
    first = _first_nonfinite(source)
    if first is not None:
        n_bad = int(np.count_nonzero(~np.isfinite(source)))
        raise ValueError(
            f"{name} contains {n_bad} non-finite values (NaN or inf), "
            f"the first at row {first[0]}, column {first[1]}"
        )
    if arr is not source and _first_nonfinite(arr) is not None and not scaled:
        peak = float(np.max(np.abs(source)))
        raise ValueError(
            f"{name} holds values up to {peak:.3g}, beyond the range of {dtype} "
            f"(the dtype of the computation, max {float(np.finfo(dtype).max):.3g})"
        )
    if scaled:
        arr = scale_rows(arr, source if arr is not source else None)
    elif arr is not source and arr.size and source.dtype.kind == "f":
        lost = np.flatnonzero(zero_rows(arr) & ~zero_rows(source))
        if lost.size:
            raise ValueError(
                f"{name} has {lost.size} rows that underflow to zero in {dtype} "
                f"(the first is row {lost[0]}); rescale them"
            )
    if nonzero_rows:
        zero = np.flatnonzero(zero_rows(arr))
        if zero.size:
            raise ValueError(
                f"{name} has {zero.size} all-zero rows (cosine similarity is undefined); "
                f"the first is row {zero[0]}"
            )
    return arr


def squared_norms(x: np.ndarray) -> np.ndarray:
    """Squared L2 norm of every row of a 2-D array, without an (N, D) temporary."""
    return np.einsum("ij,ij->i", x, x)


def check_nonzero_norms(norms: np.ndarray, name: str) -> None:
    """Raise ValueError when any of ``norms`` (any shape) is zero, naming the first index.

    ``norms`` are the vectors' norms, or any array whose zeros mark the zero vectors,
    such as ``~zero_rows(x)`` (exact where a tiny vector's norm would underflow to 0).

    The one zero-norm check of the maps and the tables: a zero vector has no cosine
    similarity (a HOPS signature is zero when its place's descriptors cancel out).
    """
    zero = np.argwhere(np.asarray(norms) == 0)
    if zero.size:
        raise ValueError(
            f"{name} has all-zero descriptors (cosine similarity is undefined), "
            f"the first at index {tuple(int(i) for i in zero[0])}"
        )


def check_reference_sets(
    reference_sets, name: str = "reference_sets", *, dtype=np.float32, min_sets: int = 1
) -> np.ndarray:
    """Return K aligned reference sets as one (K, M, D) array of ``dtype``.

    ``reference_sets`` is a sequence of K arrays (M, D) or one array (K, M, D). Every
    set must describe the same M places in the same D dimensions.
    """
    sets = check_reference_list(reference_sets, name, dtype=dtype, min_sets=min_sets)
    out = np.empty((len(sets),) + sets[0].shape, dtype=dtype)
    for k, arr in enumerate(sets):
        out[k] = arr
    return out


def check_reference_list(
    reference_sets, name: str = "reference_sets", *, dtype=np.float32, min_sets: int = 1
) -> list[np.ndarray]:
    """The checks of :func:`check_reference_sets`, returning the K (M, D) arrays as a list.

    For the callers that use one set at a time (the HOPS sums): no (K, M, D) copy.
    """
    if isinstance(reference_sets, np.ndarray):
        if reference_sets.ndim != 3:
            raise ValueError(
                f"{name} must be a sequence of (M, D) arrays or one (K, M, D) array; "
                f"got an array of shape {reference_sets.shape}"
            )
        sets: Sequence = list(reference_sets)
    elif isinstance(reference_sets, (str, bytes, dict)) or not hasattr(reference_sets, "__len__"):
        raise TypeError(
            f"{name} must be a sequence of (M, D) arrays or one (K, M, D) array; "
            f"got {_describe(reference_sets)}"
        )
    else:
        sets = list(reference_sets)
    if len(sets) < min_sets:
        raise ValueError(f"{name} holds {len(sets)} sets; at least {min_sets} needed")
    out = [check_matrix(sets[0], f"{name}[0]", dtype=dtype)]
    for k in range(1, len(sets)):
        arr = check_matrix(sets[k], f"{name}[{k}]", dtype=dtype)
        if arr.shape != out[0].shape:
            raise ValueError(
                f"{name}[{k}] has shape {arr.shape}; expected {out[0].shape} like {name}[0]"
            )
        out.append(arr)
    return out


def _as_int_scalar(value):
    """A 0-d integer array becomes its integer; anything else is returned as is."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iu":
        return value[()]
    return value


def check_int(value, name: str, *, minimum: int | None = None, maximum: int | None = None) -> int:
    """Return ``value`` as an int in [minimum, maximum] (either bound optional), or raise naming ``name``.

    Booleans and floats are not integers (a TypeError); a 0-d integer array is.

    Examples
    --------
    >>> check_int(3, "n_wrong", minimum=0)
    3
    >>> check_int(-1, "n_wrong", minimum=0)
    Traceback (most recent call last):
    ...
    ValueError: n_wrong must be >= 0; got -1
    """
    value = _as_int_scalar(value)
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer; got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise ValueError(f"{name} must be >= {minimum}; got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum}; got {value}")
    return value


def check_positive_int(value, name: str, *, maximum: int | None = None) -> int:
    """Return ``value`` as an int in [1, maximum], or raise naming ``name``."""
    return check_int(value, name, minimum=1, maximum=maximum)


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    """How :func:`check_real` names its interval: "a number in [0, 1]", "a finite number > 0"."""
    if low is not None and high is not None:
        return (
            f"a number in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
        )
    if low is not None:
        return f"a finite number {'>' if low_open else '>='} {low:g}"
    if high is not None:
        return f"a finite number {'<' if high_open else '<='} {high:g}"
    return "a finite number"


def check_real(
    value,
    name: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Return ``value`` as a finite float in the interval from ``low`` to ``high``, or raise naming ``name``.

    The one check of a real-valued argument (scikit-learn's ``Interval``): either
    bound may be None, and ``low_open`` / ``high_open`` exclude it. A non-number
    (a string, a bool, an array of more than one value) is a TypeError; NaN, inf and
    values outside the interval are ValueErrors. Both say what was expected:

    Examples
    --------
    >>> check_real(0.25, "rho", low=0, high=1)
    0.25
    >>> check_real(-1, "noise_spread", low=0)
    Traceback (most recent call last):
    ...
    ValueError: noise_spread must be a finite number >= 0; got -1
    >>> check_real(True, "alpha", low=0, high=1, low_open=True, high_open=True)
    Traceback (most recent call last):
    ...
    TypeError: alpha must be a number in (0, 1); got True
    """
    what = _interval(low, high, low_open, high_open)
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (numbers.Real, np.integer, np.floating)
    ):
        raise TypeError(f"{name} must be {what}; got {value!r}")
    number = float(value)
    if (
        not np.isfinite(number)
        or (low is not None and (number < low or (low_open and number == low)))
        or (high is not None and (number > high or (high_open and number == high)))
    ):
        raise ValueError(f"{name} must be {what}; got {value}")
    return number


def check_seed(seed, name: str = "seed", *, allow_sequence: bool = True):
    """Return a random seed as a non-negative int, or raise naming ``name``.

    A ``numpy.random.SeedSequence`` is returned as it is when ``allow_sequence``, and
    rejected otherwise (where the seed is part of a cache key or a file name).
    """
    if isinstance(seed, np.random.SeedSequence):
        if allow_sequence:
            return seed
        raise TypeError(f"{name} must be a non-negative integer; got {seed!r}")
    seed = _as_int_scalar(seed)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name} must be a non-negative integer; got {seed!r}")
    if seed < 0:
        raise ValueError(f"{name} must be a non-negative integer; got {seed}")
    return int(seed)


def check_index_array(x, name: str, *, ndim: int, allow_float: bool = False) -> np.ndarray:
    """Return ``x`` as a non-empty int64 array of ``ndim`` dimensions of indices >= 0.

    Raises a ValueError for ragged lists, negative indices and unsigned values beyond
    int64 (which would wrap to negative numbers), a TypeError for non-integers
    (floats with integral values pass when ``allow_float``).
    """
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array (ragged rows?): {exc}") from None
    if arr.dtype == object:
        raise ValueError(
            f"{name} could not be read as an integer array (ragged rows or mixed types?)"
        )
    if arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D; got {arr.ndim}-D shape {arr.shape}")
    if arr.size and arr.dtype.kind not in "iu":
        if (
            allow_float
            and arr.dtype.kind == "f"
            and np.all(np.isfinite(arr))
            and np.all(arr == np.round(arr))
        ):
            if np.any(np.abs(arr) >= 2.0**63):
                raise ValueError(f"{name} holds values beyond the int64 range")
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"{name} must hold integer place indices; got dtype {arr.dtype}")
    if arr.size and arr.dtype.kind == "u" and arr.max() > np.iinfo(np.int64).max:
        raise ValueError(f"{name} holds {arr.max()}, beyond the int64 range of place indices")
    arr = arr.astype(np.int64, copy=False)
    if arr.size and arr.min() < 0:
        where = tuple(int(i) for i in np.argwhere(arr < 0)[0])
        raise ValueError(
            f"{name} holds negative place indices (the first, {arr[where]}, at {where}); "
            "indices must be >= 0"
        )
    return arr


def check_labels(x, name: str, *, n: int | None = None) -> np.ndarray:
    """Return ``x`` as a 1-D int64 array (of length ``n`` if given), or raise."""
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array (ragged?): {exc}") from None
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D; got shape {arr.shape}")
    if arr.size and arr.dtype.kind not in "iu":
        if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            raise TypeError(f"{name} must hold integers; got dtype {arr.dtype}")
    if n is not None and arr.shape[0] != n:
        raise ValueError(f"{name} has {arr.shape[0]} entries; expected {n}")
    return arr.astype(np.int64, copy=False)


def check_condition_sets(descriptors, name: str = "descriptors") -> dict[str, np.ndarray]:
    """Return ``{condition: (M, D) float32}`` with at least 2 aligned conditions."""
    if not isinstance(descriptors, Mapping):
        raise TypeError(
            f"{name} must be a mapping {{condition name: (M, D) array}}; "
            f"got a {type(descriptors).__name__}"
        )
    if len(descriptors) < 2:
        raise ValueError(
            f"{name} holds {len(descriptors)} condition(s) {list(descriptors)}; at least 2 "
            "are needed (one as the query, the others as references)"
        )
    out: dict[str, np.ndarray] = {}
    first = None
    for cond, x in descriptors.items():
        if not isinstance(cond, str) or not cond:
            raise TypeError(f"{name} keys must be non-empty condition names; got {cond!r}")
        arr = check_matrix(x, f"{name}[{cond!r}]", nonzero_rows=True)
        if first is None:
            first = cond
        else:
            m, d = out[first].shape
            if arr.shape[0] != m:
                raise ValueError(
                    f"{name}[{cond!r}] has {arr.shape[0]} places (rows); expected {m} like "
                    f"{name}[{first!r}] (row i must be place i in every condition)"
                )
            if arr.shape[1] != d:
                raise ValueError(
                    f"{name}[{cond!r}] has {arr.shape[1]} dimensions; expected {d} like "
                    f"{name}[{first!r}] (every condition needs the same descriptor)"
                )
        out[cond] = arr
    return out


def check_condition_names(names, known, name: str) -> list[str]:
    """Return ``names`` (one name or a sequence) as a list of distinct conditions of ``known``.

    Raises a ValueError naming the argument ``name`` when the list is empty, names a
    condition not in ``known`` or lists one twice.

    Examples
    --------
    >>> check_condition_names("dusk", ["sunny", "dusk"], "queries")
    ['dusk']
    >>> check_condition_names(["fog"], ["sunny", "dusk"], "queries")
    Traceback (most recent call last):
    ...
    ValueError: queries must name conditions of ['sunny', 'dusk']; got unknown condition(s) ['fog']
    """
    names = [names] if isinstance(names, str) else list(names)
    if not names:
        raise ValueError(f"{name} is empty; give at least one condition of {list(known)}")
    unknown = [c for c in names if c not in known]
    if unknown:
        raise ValueError(
            f"{name} must name conditions of {list(known)}; got unknown condition(s) {unknown}"
        )
    if len(set(names)) != len(names):
        raise ValueError(f"{name} lists a condition twice: {names}")
    return names


def check_tolerance(tolerance) -> int:
    """Return a frame tolerance as a non-negative int, or raise naming ``tolerance``."""
    tolerance = _as_int_scalar(tolerance)
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, np.integer)):
        raise TypeError(f"tolerance must be an integer number of frames; got {tolerance!r}")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0; got {tolerance}")
    return int(tolerance)


def check_descriptors_labels(descriptors, labels, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Return (descriptors, labels) checked: a matrix without zero rows and one int label per row."""
    x = check_matrix(descriptors, name, nonzero_rows=True)
    y = check_labels(labels, f"labels of {name}", n=x.shape[0])
    return x, y
