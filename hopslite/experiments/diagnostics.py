"""Diagnostics of reference sets and rankings, shared by several chapters.

Measures that say *why* a multi-reference method wins or loses on a set of
descriptors, rather than how often:

- :func:`margins`: per query, the true place's score over the best wrong place's;
- :func:`margin_correlation`: how alike two reference sets' margins are (sets that fail
  on the same queries leave pooling's max little to exploit);
- :func:`duplicate_level`: how alike the references of one place are;
- :func:`participation_ratio`: the effective dimension of a set of descriptors.
"""

from __future__ import annotations

import itertools

import numpy as np

from .._validation import check_matrix, check_tolerance
from ..similarity import paired_cosine

__all__ = ["margins", "margin_correlation", "duplicate_level", "participation_ratio"]


def _true_window(n_queries: int, n_places: int, tolerance: int) -> np.ndarray:
    rows, cols = np.arange(n_queries)[:, None], np.arange(n_places)[None, :]
    return np.abs(rows - cols) <= tolerance


def margins(similarities, tolerance: int = 0) -> np.ndarray:
    """Per-query margin of the true place over the best wrong place.

    Parameters
    ----------
    similarities : array (Q, M)
        Scores of query i (place i) against the M places, larger is better.
    tolerance : int
        Places ``|j - i| <= tolerance`` count as the true place.

    Returns
    -------
    (Q,) float64 array: best true score minus best wrong score; > 0 where the query is
    answered correctly at Recall@1 (up to ties).
    """
    s = check_matrix(similarities, "similarities")
    tol = check_tolerance(tolerance)
    q, m = s.shape
    if q > m:
        raise ValueError(f"similarities has {q} queries for {m} places; query i must be place i")
    window = _true_window(q, m, tol)
    if window.all(axis=1).any():
        raise ValueError(f"tolerance {tol} leaves no wrong place among the {m} places")
    true = np.where(window, s, -np.inf).max(axis=1)
    wrong = np.where(window, -np.inf, s).max(axis=1)
    return (true - wrong).astype(np.float64)


def margin_correlation(margin_sets) -> float:
    """Mean Pearson correlation of per-query margins between pairs of reference sets.

    Parameters
    ----------
    margin_sets : array (K, Q), K >= 2
        :func:`margins` of the same Q queries against each of K reference sets.

    Returns
    -------
    float in [-1, 1]: the mean over the K(K-1)/2 pairs. High means the sets fail on
    the same queries (little for pooling's max to exploit).
    """
    x = np.asarray(margin_sets, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2 or x.shape[1] < 2:
        raise ValueError(f"margin_sets must have shape (K >= 2, Q >= 2); got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("margin_sets contains NaN or inf")
    if np.any(x.std(axis=1) == 0):
        raise ValueError("margin_sets has a constant row; its correlation is undefined")
    c = np.corrcoef(x)
    return float(c[np.triu_indices(x.shape[0], k=1)].mean())


def duplicate_level(reference_sets) -> float:
    """How alike the references of one place are: the largest mean same-place cosine.

    Parameters
    ----------
    reference_sets : sequence of K >= 2 arrays (M, D)

    Returns
    -------
    float: ``max over pairs (k, l) of mean_i cos(x_ik, x_il)``; 1 for two identical sets.
    """
    sets = [
        check_matrix(x, f"reference_sets[{i}]", nonzero_rows=True)
        for i, x in enumerate(reference_sets)
    ]
    if len(sets) < 2:
        raise ValueError(f"reference_sets must hold >= 2 sets; got {len(sets)}")
    for i, x in enumerate(sets[1:], 1):
        if x.shape != sets[0].shape:
            raise ValueError(
                f"reference_sets[{i}] has shape {x.shape}; expected {sets[0].shape} "
                "like reference_sets[0]"
            )
    return float(max(paired_cosine(a, b).mean() for a, b in itertools.combinations(sets, 2)))


def participation_ratio(x) -> float:
    """Effective dimension of a set of descriptors: ``(sum lambda)^2 / sum lambda^2``.

    Parameters
    ----------
    x : array (N, D), N >= 2
        The eigenvalues lambda are those of the covariance of the rows (centred).

    Returns
    -------
    float in [1, min(N - 1, D)]: D for isotropic data, 1 for data on one line.
    """
    x = check_matrix(x, "x")
    if x.shape[0] < 2:
        raise ValueError(f"x must have >= 2 rows; got {x.shape[0]}")
    c = x - x.mean(axis=0, dtype=np.float64).astype(np.float32)
    gram = c @ c.T if c.shape[0] <= c.shape[1] else c.T @ c  # same non-zero eigenvalues
    total = np.trace(gram, dtype=np.float64)
    if total == 0:
        raise ValueError("x has identical rows; its participation ratio is undefined")
    return float(total**2 / np.sum(np.square(gram, dtype=np.float64)))
