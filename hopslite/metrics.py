"""Evaluation metrics: Recall@N with a frame tolerance, and top-match frame errors."""

from __future__ import annotations

import numpy as np

from ._validation import check_labels, check_positive_int, check_tolerance

__all__ = ["recall_at_n", "match_errors"]


def _check_ranked(ranked_places, true_places) -> tuple[np.ndarray, np.ndarray]:
    ranked = np.asarray(ranked_places)
    if ranked.ndim == 1:
        raise ValueError(
            f"ranked_places must be 2-D (Q, k); got 1-D shape {ranked.shape} "
            "(use ranked[:, None] for a single prediction per query)"
        )
    if ranked.ndim != 2 or ranked.shape[0] == 0 or ranked.shape[1] == 0:
        raise ValueError(f"ranked_places must be a non-empty (Q, k) array; got shape {ranked.shape}")
    if ranked.dtype.kind not in "iu":
        raise TypeError(f"ranked_places must hold integer place indices; got dtype {ranked.dtype}")
    true = check_labels(true_places, "true_places", n=ranked.shape[0])
    return ranked.astype(np.int64, copy=False), true


def recall_at_n(ranked_places, true_places, n=(1, 5, 10), tolerance: int = 0) -> dict[int, float]:
    """Recall@N: the fraction of queries with a correct place among the first N.

    A prediction p for a query of place t is correct when ``|p - t| <= tolerance``
    (the paper: RobotCar 2, SFU-Mountain 1, Nordland 0 frames).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Place indices per query, best first (e.g. ``ReferenceMap.rank``).
    true_places : array-like (Q,) of int
        The true place of every query.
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
    ns = [n] if np.isscalar(n) else list(n)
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
