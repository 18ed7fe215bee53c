"""Top-match frame errors: how far off the best match is, and how fusion moves it (Fig. 3).

:func:`hopslite.metrics.match_errors` gives the signed frame error of every query's top
match (0 is the true place). This module sorts those errors into three classes,

=========  ===========================  ========================================
class      frame error e                meaning
=========  ===========================  ========================================
exact      e == 0                       the true place itself
near       1 <= abs(e) <= near          a near miss: a neighbouring frame
far        abs(e) > near                a wrong place elsewhere on the route
=========  ===========================  ========================================

and compares two maps query by query (:func:`error_transitions`): does fusing the
reference sets mostly tighten near misses into exact matches (what the paper's Fig. 3
finds for SALAD) or pull far errors back near the truth (what it finds for NetVLAD)?
``near`` is a number of frames chosen by the reader, typically a few times the
dataset's tolerance; it is an argument everywhere, never a hidden constant.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .._optional import optional_import
from .._validation import check_labels, check_positive_int, check_tolerance

__all__ = [
    "ERROR_CLASSES",
    "classify_errors",
    "error_transitions",
    "error_summary",
    "error_histogram",
]

#: The three error classes, in order of increasing error.
ERROR_CLASSES = ("exact", "near", "far")


def _check_errors(errors, name: str) -> np.ndarray:
    arr = check_labels(errors, name)
    if arr.size == 0:
        raise ValueError(f"{name} is empty; give one frame error per query")
    return arr


def _class_codes(errors: np.ndarray, near: int) -> np.ndarray:
    """(Q,) int codes into ERROR_CLASSES: 0 exact, 1 near, 2 far."""
    size = np.abs(errors)
    return np.where(size == 0, 0, np.where(size <= near, 1, 2))


def classify_errors(errors, near: int) -> np.ndarray:
    """The class of every frame error: ``"exact"``, ``"near"`` or ``"far"``.

    Parameters
    ----------
    errors : array-like (Q,) of int
        Signed top-match frame errors, e.g. from :func:`hopslite.match_errors`.
    near : int, >= 1
        Largest ``abs(error)``, in frames, that still counts as a near miss.

    Returns
    -------
    (Q,) array of str (dtype ``<U5``).

    Examples
    --------
    >>> classify_errors([0, -1, 3, 40], near=3).tolist()
    ['exact', 'near', 'near', 'far']
    """
    errors = _check_errors(errors, "errors")
    near = check_positive_int(near, "near")
    return np.asarray(ERROR_CLASSES)[_class_codes(errors, near)]


def error_transitions(before, after, near: int, *, percent: bool = True):
    """How the error class of every query changes from one map to another.

    Parameters
    ----------
    before, after : array-like (Q,) of int
        Top-match frame errors of the same Q queries under two maps (say, the best
        single reference set and HOPS).
    near : int, >= 1
        Largest ``abs(error)`` of a near miss, in frames.
    percent : bool
        Entries in percent of all Q queries (default) rather than query counts.

    Returns
    -------
    pandas.DataFrame (3, 3): rows ``before`` class, columns ``after`` class, both
    ordered exact, near, far. Entry ["near", "exact"] is the share of queries that
    were near misses before and exact matches after; the diagonal is the share whose
    class did not change. Row sums are the class shares of ``before``, column sums
    those of ``after``.
    """
    pd = optional_import("pandas")

    before = _check_errors(before, "before")
    after = _check_errors(after, "after")
    if before.shape != after.shape:
        raise ValueError(
            f"before has {before.size} errors and after has {after.size}; expected one per "
            "query, for the same queries"
        )
    near = check_positive_int(near, "near")
    k = len(ERROR_CLASSES)
    counts = np.zeros((k, k), dtype=np.int64)
    np.add.at(counts, (_class_codes(before, near), _class_codes(after, near)), 1)
    values = 100.0 * counts / before.size if percent else counts
    return pd.DataFrame(
        values,
        index=pd.Index(ERROR_CLASSES, name="before"),
        columns=pd.Index(ERROR_CLASSES, name="after"),
    )


def error_summary(errors: Mapping[str, object], near: int, tolerance: int = 0):
    """One row per map: the shares of exact, near and far top matches, and more.

    Parameters
    ----------
    errors : mapping {map name: array-like (Q,) of int}
        Top-match frame errors of each map (any Q, not necessarily equal).
    near : int, >= 1
        Largest ``abs(error)`` of a near miss, in frames.
    tolerance : int, >= 0
        The dataset's tolerance: ``abs(error) <= tolerance`` counts as correct, so the
        column ``"within tolerance (%)"`` is the Recall@1 of the map.

    Returns
    -------
    pandas.DataFrame indexed by map name with columns ``"exact (%)"``,
    ``"near (%)"``, ``"far (%)"`` (summing to 100), ``"within tolerance (%)"`` and
    ``"median |error| (frames)"``.
    """
    pd = optional_import("pandas")

    if not isinstance(errors, Mapping) or not errors:
        raise TypeError(
            "errors must be a non-empty mapping {map name: (Q,) frame errors}; "
            f"got {type(errors).__name__}"
        )
    near = check_positive_int(near, "near")
    tolerance = check_tolerance(tolerance)
    rows = {}
    for name, values in errors.items():
        e = _check_errors(values, f"errors[{name!r}]")
        shares = np.bincount(_class_codes(e, near), minlength=3) / e.size
        rows[name] = {
            "exact (%)": 100.0 * shares[0],
            "near (%)": 100.0 * shares[1],
            "far (%)": 100.0 * shares[2],
            "within tolerance (%)": 100.0 * np.mean(np.abs(e) <= tolerance),
            "median |error| (frames)": float(np.median(np.abs(e))),
        }
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.name = "map"
    return frame


def error_histogram(errors, limit: int):
    """Density of the integer frame errors in [-limit, limit], and what lies outside.

    Parameters
    ----------
    errors : array-like (Q,) of int
    limit : int, >= 1
        Half-width of the window, in frames.

    Returns
    -------
    offsets : (2 * limit + 1,) int64 array
        -limit, ..., limit.
    density : (2 * limit + 1,) float64 array
        Fraction of all Q queries whose error equals each offset (the errors outside
        the window are not spread over it, so ``density.sum() <= 1``).
    outside : float
        Fraction of the queries with ``abs(error) > limit``; ``density.sum() +
        outside == 1``.
    """
    errors = _check_errors(errors, "errors")
    limit = check_positive_int(limit, "limit")
    offsets = np.arange(-limit, limit + 1, dtype=np.int64)
    inside = np.abs(errors) <= limit
    density = np.bincount(errors[inside] + limit, minlength=offsets.size) / errors.size
    return offsets, density.astype(np.float64), float(1.0 - inside.mean())
