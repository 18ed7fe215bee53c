"""Argument checks shared by every public function (one place, scikit-learn style).

Each helper turns its input into a validated NumPy array and names the argument in
every error, so that a caller sees what was expected and what came.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

__all__: list[str] = []  # private module


def _describe(value) -> str:
    shape = getattr(value, "shape", None)
    if shape is not None:
        return f"an array of shape {tuple(shape)} and dtype {getattr(value, 'dtype', '?')}"
    return f"a {type(value).__name__}"


def check_matrix(
    x,
    name: str,
    *,
    dtype=np.float32,
    n_cols: int | None = None,
    nonzero_rows: bool = False,
    allow_empty: bool = False,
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
        Reject rows of zero norm (cosine similarity is undefined for them).
    allow_empty : bool
        Accept N == 0 (D must still be positive).

    Raises
    ------
    TypeError
        ``x`` is not numeric (strings, objects, complex numbers).
    ValueError
        Wrong number of dimensions, empty, non-finite values, wrong column count,
        zero-norm rows.
    """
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
    arr = np.ascontiguousarray(arr, dtype=dtype)
    # A finite sum proves every entry finite (NaN and inf propagate); only when the
    # sum is not finite (bad entries, or an overflow) is the element-wise check run.
    with np.errstate(over="ignore", invalid="ignore"):
        total = np.add.reduce(arr, axis=None)
    if not np.isfinite(total) and not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))
        raise ValueError(
            f"{name} contains {len(bad)} non-finite values (NaN or inf), "
            f"the first at row {bad[0][0]}, column {bad[0][1]}"
        )
    if nonzero_rows:
        zero = np.flatnonzero(squared_norms(arr) == 0)
        if zero.size:
            raise ValueError(
                f"{name} has {zero.size} all-zero rows (or rows too small to square in "
                f"{arr.dtype}): cosine similarity is undefined; the first is row {zero[0]}"
            )
    return arr


def squared_norms(x: np.ndarray) -> np.ndarray:
    """Squared L2 norm of every row of a 2-D array, without an (N, D) temporary."""
    return np.einsum("ij,ij->i", x, x)


def check_nonzero_norms(norms: np.ndarray, name: str) -> None:
    """Raise ValueError when any of ``norms`` (any shape) is zero, naming the first index.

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
    if isinstance(reference_sets, np.ndarray):
        if reference_sets.ndim != 3:
            raise ValueError(
                f"{name} must be a sequence of (M, D) arrays or one (K, M, D) array; "
                f"got an array of shape {reference_sets.shape}"
            )
        sets: Sequence = list(reference_sets)
    elif isinstance(reference_sets, (str, bytes, dict)) or not hasattr(
        reference_sets, "__len__"
    ):
        raise TypeError(
            f"{name} must be a sequence of (M, D) arrays or one (K, M, D) array; "
            f"got {_describe(reference_sets)}"
        )
    else:
        sets = list(reference_sets)
    if len(sets) < min_sets:
        raise ValueError(f"{name} holds {len(sets)} sets; at least {min_sets} needed")
    first = check_matrix(sets[0], f"{name}[0]", dtype=dtype)
    out = np.empty((len(sets),) + first.shape, dtype=dtype)
    out[0] = first
    for k in range(1, len(sets)):
        arr = check_matrix(sets[k], f"{name}[{k}]", dtype=dtype)
        if arr.shape != first.shape:
            raise ValueError(
                f"{name}[{k}] has shape {arr.shape}; expected {first.shape} like {name}[0]"
            )
        out[k] = arr
    return out


def check_positive_int(value, name: str, *, maximum: int | None = None) -> int:
    """Return ``value`` as an int in [1, maximum], or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer; got {value!r}")
    value = int(value)
    if value < 1:
        raise ValueError(f"{name} must be >= 1; got {value}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{name} must be <= {maximum}; got {value}")
    return value


def check_labels(x, name: str, *, n: int | None = None) -> np.ndarray:
    """Return ``x`` as a 1-D int64 array (of length ``n`` if given), or raise."""
    arr = np.asarray(x)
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


def check_tolerance(tolerance) -> int:
    """Return a frame tolerance as a non-negative int, or raise naming ``tolerance``."""
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, np.integer)):
        raise TypeError(f"tolerance must be an integer number of frames; got {tolerance!r}")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0; got {tolerance}")
    return int(tolerance)
