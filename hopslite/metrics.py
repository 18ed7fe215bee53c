"""Evaluation metrics: Recall@N with a frame tolerance, top-match frame errors, the
paired McNemar test between two methods answering the same queries, and Holm's
correction when several such tests make one verdict."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ._validation import check_index_array, check_positive_int, check_tolerance

__all__ = ["recall_at_n", "match_errors", "mcnemar", "McNemarResult", "holm"]


def _check_ranked(ranked_places, true_places) -> tuple[np.ndarray, np.ndarray]:
    try:
        ndim = np.ndim(ranked_places)
    except (ValueError, TypeError):
        ndim = 2  # ragged: check_index_array names it
    if ndim == 1:
        raise ValueError(
            f"ranked_places must be 2-D (Q, k); got 1-D shape {np.shape(ranked_places)} "
            "(use ranked[:, None] for a single prediction per query)"
        )
    ranked = check_index_array(ranked_places, "ranked_places", ndim=2)
    if ranked.shape[0] == 0 or ranked.shape[1] == 0:
        raise ValueError(
            f"ranked_places must be a non-empty (Q, k) array; got shape {ranked.shape}"
        )
    true = check_index_array(true_places, "true_places", ndim=1, allow_float=True)
    if true.shape[0] != ranked.shape[0]:
        raise ValueError(
            f"true_places has {true.shape[0]} entries; expected {ranked.shape[0]} "
            "(one per row of ranked_places)"
        )
    return ranked, true


def recall_at_n(ranked_places, true_places, n=(1, 5, 10), tolerance: int = 0) -> dict[int, float]:
    """Recall@N: the fraction of queries with a correct place among the first N.

    A prediction p for a query of place t is correct when ``|p - t| <= tolerance``
    (the paper: RobotCar 2, SFU-Mountain 1, Nordland 0 frames).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Place indices (>= 0) per query, best first (e.g. ``ReferenceMap.rank``).
    true_places : array-like (Q,) of int
        The true place (>= 0) of every query.
    n : int or sequence of int
        Each N must be between 1 and k.
    tolerance : int
        Frames of slack, >= 0.

    Returns
    -------
    dict {N: recall}, recall a float fraction in [0, 1] (not a percentage).

    Examples
    --------
    >>> ranked = [[3, 0], [1, 2], [7, 5]]  # two guesses per query, best first
    >>> recall_at_n(ranked, [0, 1, 2], n=(1, 2))
    {1: 0.3333333333333333, 2: 0.6666666666666666}
    >>> recall_at_n(ranked, [0, 1, 2], n=1, tolerance=3)  # |3 - 0| <= 3 counts
    {1: 0.6666666666666666}
    """
    ranked, true = _check_ranked(ranked_places, true_places)
    tolerance = check_tolerance(tolerance)
    if n is None or isinstance(n, (str, bytes, float)):
        raise TypeError(f"n must be an integer or a sequence of integers; got {n!r}")
    if np.ndim(n) == 0:
        ns = [n]
    else:
        try:
            ns = list(np.asarray(n).ravel()) if isinstance(n, np.ndarray) else list(n)
        except TypeError:
            raise TypeError(f"n must be an integer or a sequence of integers; got {n!r}") from None
    if not ns:
        raise ValueError("n is empty; give at least one N")
    ns = [check_positive_int(v, "n", maximum=ranked.shape[1]) for v in ns]
    correct = np.abs(ranked - true[:, None]) <= tolerance  # (Q, k)
    hit_by = np.logical_or.accumulate(correct, axis=1)  # correct within the first j+1
    return {v: float(hit_by[:, v - 1].mean()) for v in ns}


def match_errors(ranked_places, true_places) -> np.ndarray:
    """Signed frame error of the top match: ``ranked_places[:, 0] - true_places``.

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
    true_places : array-like (Q,) of int

    Returns
    -------
    (Q,) int64 array; 0 is an exact match, negative means a place before the truth.

    Examples
    --------
    >>> match_errors([[3, 0], [1, 2], [7, 5]], [0, 1, 9])
    array([ 3,  0, -2])
    """
    ranked, true = _check_ranked(ranked_places, true_places)
    return ranked[:, 0] - true


# -- paired significance --------------------------------------------------------------
class McNemarResult(NamedTuple):
    """The exact McNemar test of :func:`mcnemar`; unpacks as ``(discordant, pvalue)``.

    Examples
    --------
    >>> (only_a, only_b), p = mcnemar([1, 1, 0], [0, 1, 0])
    >>> only_a, only_b, p
    (1, 0, 1.0)
    """

    #: (only_a, only_b): queries that only ``hits_a`` gets right, and only ``hits_b``.
    discordant: tuple[int, int]
    #: Two-sided exact p-value in (0, 1].
    pvalue: float


def _check_hits(x, name: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.ndim != 1:
        raise ValueError(
            f"{name} must be a 1-D (Q,) vector of per-query hits; got shape {arr.shape}"
        )
    if arr.shape[0] == 0:
        raise ValueError(f"{name} is empty; give one hit (True/False) per query")
    if arr.dtype == bool:
        return arr
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{name} must be bool or 0/1 numbers; got dtype {arr.dtype}")
    bad = ~np.isin(arr, (0, 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name} must hold only 0/1 (or True/False); got {arr[i].item()!r} at index {i}"
        )
    return arr.astype(bool)


def mcnemar(hits_a, hits_b) -> McNemarResult:
    """Exact (binomial) McNemar test: do two methods differ on the same queries?

    Only the discordant queries count: ``b`` answered correctly by ``a`` alone and
    ``c`` by ``b`` alone. Under the null hypothesis (both methods equally good) each
    discordant query is a fair coin, ``b ~ Binomial(b + c, 1/2)``, and the two-sided
    p-value is ``min(1, 2 P[X <= min(b, c)])``, computed exactly with integer
    binomial coefficients (equal to ``scipy.stats.binomtest(b, b + c).pvalue``, which
    the tests check). With no discordant query the methods agree on every query and
    the p-value is 1.

    Parameters
    ----------
    hits_a, hits_b : array-like (Q,) of bool or 0/1
        Per-query correctness of the two methods on the same Q queries, in the same
        order (e.g. ``MultiReferenceTable.hits[row][query]``).

    Returns
    -------
    McNemarResult
        ``discordant = (b, c)`` and ``pvalue``; unpacks as ``(discordant, pvalue)``.

    Examples
    --------
    >>> a = [True] * 8 + [False] * 2
    >>> b = [True] * 2 + [False] * 8
    >>> mcnemar(a, b)  # 6 queries only a gets right, none only b: p = 2 / 2**6
    McNemarResult(discordant=(6, 0), pvalue=0.03125)
    """
    a = _check_hits(hits_a, "hits_a")
    b = _check_hits(hits_b, "hits_b")
    if a.shape != b.shape:
        raise ValueError(
            f"hits_b has {b.shape[0]} queries; expected {a.shape[0]} like hits_a "
            "(the two methods must answer the same queries)"
        )
    only_a = int(np.count_nonzero(a & ~b))
    only_b = int(np.count_nonzero(b & ~a))
    total = only_a + only_b
    low = min(only_a, only_b)
    if 2 * low == total:  # includes total == 0: the tail holds at least half the mass
        return McNemarResult((only_a, only_b), 1.0)
    tail = sum(math.comb(total, k) for k in range(low + 1))  # exact integers
    return McNemarResult((only_a, only_b), min(1.0, 2 * tail / 2**total))


def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjusted p-values (Holm 1979) for tests that make one verdict together.

    The i-th smallest of m p-values is multiplied by ``m - i + 1`` (i from 1), running
    maxima keep the order, and values are capped at 1. Rejecting every hypothesis with
    an adjusted p-value below ``alpha`` keeps the chance of any false rejection at most
    ``alpha``, whatever the dependence between the tests. NaN entries (no test) stay NaN
    and do not count in m.

    Parameters
    ----------
    pvalues : array-like of floats in [0, 1] (NaN allowed)

    Returns
    -------
    float array of the input's shape.

    Examples
    --------
    >>> holm([0.01, 0.04, 0.03])
    array([0.03, 0.06, 0.06])
    """
    p = np.asarray(pvalues, dtype=float)
    ok = ~np.isnan(p)
    if np.any((p[ok] < 0) | (p[ok] > 1)):
        raise ValueError(
            f"pvalues must lie in [0, 1]; got {p[ok][(p[ok] < 0) | (p[ok] > 1)][:3].tolist()}"
        )
    out = np.full(p.shape, np.nan)
    values = p[ok]
    order = np.argsort(values, kind="stable")
    factors = len(values) - np.arange(len(values))
    adjusted = np.minimum(1.0, np.maximum.accumulate(values[order] * factors))
    flat = np.empty_like(values)
    flat[order] = adjusted
    out[ok] = flat
    return out
