"""Place recognition as retrieval: curves and examples built on the ranking and Recall@N.

The paper (section 3.1) matches a query descriptor against M reference descriptors and
returns the most similar ones; section 4.1 scores the ranked lists with Recall@N and a
frame tolerance. Ranking lives in :mod:`hopslite.maps` and Recall@N in
:mod:`hopslite.metrics`; this module adds what a chapter needs around them:

- :func:`recall_curve` - Recall@N for many N at once (a curve against N);
- :func:`recall_vs_tolerance` - Recall@N as the frame tolerance grows;
- :func:`offset_profile` - mean similarity between a query and the references a
  given number of frames away (the band around the diagonal of a similarity matrix);
- :func:`pick_examples` - seeded choice of correctly and wrongly matched queries for
  a qualitative figure.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_int, check_matrix, check_positive_int, check_seed
from ..metrics import match_errors, recall_at_n

__all__ = ["recall_curve", "recall_vs_tolerance", "offset_profile", "pick_examples"]


def _int_list(values, name: str, *, minimum: int) -> list[int]:
    """``values`` (int or sequence of ints) as a non-empty list of ints >= minimum."""
    if isinstance(values, (str, bytes)):
        raise TypeError(f"{name} must be an integer or a sequence of integers; got {values!r}")
    if np.isscalar(values):
        vals = [values]
    elif isinstance(values, np.ndarray):
        if values.ndim != 1:
            raise ValueError(f"{name} must be an integer or a 1-D sequence; got shape {values.shape}")
        vals = list(values)
    elif not hasattr(values, "__iter__"):
        raise TypeError(f"{name} must be an integer or a sequence of integers; got {values!r}")
    else:
        vals = list(values)
    if not vals:
        raise ValueError(f"{name} is empty; give at least one value")
    out = []
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must hold integers; got {v!r}")
        if v < minimum:
            raise ValueError(f"{name} must hold values >= {minimum}; got {int(v)}")
        out.append(int(v))
    return out


def recall_curve(ranked_places, true_places, ns, tolerance: int = 0) -> np.ndarray:
    """Recall@N for every N in ``ns``, as an array (a thin wrapper of ``recall_at_n``).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Place indices per query, best first (``ReferenceMap.rank(queries, k)``).
    true_places : array-like (Q,) of int
    ns : int or sequence of int
        Each N between 1 and k.
    tolerance : int
        Frames of slack, >= 0.

    Returns
    -------
    (len(ns),) float64 array of fractions in [0, 1], in the order of ``ns``.
    """
    ns = _int_list(ns, "ns", minimum=1)
    recall = recall_at_n(ranked_places, true_places, n=ns, tolerance=tolerance)
    return np.array([recall[v] for v in ns], dtype=np.float64)


def recall_vs_tolerance(ranked_places, true_places, tolerances, n: int = 1) -> np.ndarray:
    """Recall@n for every frame tolerance in ``tolerances``.

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int, k >= n
    true_places : array-like (Q,) of int
    tolerances : int or sequence of int, each >= 0
    n : int
        The N of Recall@N.

    Returns
    -------
    (len(tolerances),) float64 array of fractions in [0, 1], non-decreasing in the
    tolerance.
    """
    tolerances = _int_list(tolerances, "tolerances", minimum=0)
    n = check_positive_int(n, "n")
    return np.array(
        [recall_at_n(ranked_places, true_places, n=n, tolerance=t)[n] for t in tolerances],
        dtype=np.float64,
    )


def offset_profile(similarity, offsets) -> np.ndarray:
    """Mean similarity between query i and reference i + o, for every offset o.

    For aligned sequences (query i and reference i show the same place) the profile
    peaks at o = 0; its width is the band around the diagonal of the similarity
    matrix that neighbouring, overlapping frames produce.

    Parameters
    ----------
    similarity : array-like (Q, M)
        ``similarity[i, j]`` compares query i with reference j (e.g.
        ``cosine_similarity(queries, references)``).
    offsets : int or sequence of int
        Frame offsets o (negative: references before the query's place), each with
        ``-Q < o < M``.

    Returns
    -------
    (len(offsets),) float64 array: the mean of ``similarity[i, i + o]`` over every i
    where both indices exist.
    """
    s = check_matrix(similarity, "similarity", dtype=np.float64)
    q, m = s.shape
    offsets = _int_list(offsets, "offsets", minimum=-(q - 1))
    too_far = [o for o in offsets if o >= m]
    if too_far:
        raise ValueError(f"offsets must be < {m} (the number of references); got {too_far[0]}")
    return np.array([np.diagonal(s, offset=o).mean() for o in offsets], dtype=np.float64)



def pick_examples(
    ranked_places, true_places, tolerance: int, n_correct: int, n_wrong: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Choose, at random but reproducibly, queries whose best match is right or wrong.

    A query is correct when its top-ranked place is within ``tolerance`` frames of its
    true place (the Recall@1 criterion of :func:`hopslite.recall_at_n`).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Only the first column (the best match) is used.
    true_places : array-like (Q,) of int
    tolerance : int
        Frames of slack, >= 0.
    n_correct, n_wrong : int
        How many correct and wrong queries to draw (>= 0, not both 0), without
        replacement.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    indices : (n_correct + n_wrong,) int64 array
        Query indices: the correct ones first, then the wrong ones, each group in
        increasing order.
    correct : (n_correct + n_wrong,) bool array
        Whether each chosen query is correct.

    Raises
    ------
    ValueError
        Fewer correct (or wrong) queries exist than requested.
    """
    errors = match_errors(ranked_places, true_places)  # validates both arguments
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, np.integer)):
        raise TypeError(f"tolerance must be an integer number of frames; got {tolerance!r}")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0; got {tolerance}")
    n_correct = check_int(n_correct, "n_correct", minimum=0)
    n_wrong = check_int(n_wrong, "n_wrong", minimum=0)
    if n_correct + n_wrong == 0:
        raise ValueError("n_correct and n_wrong are both 0; ask for at least one example")
    is_correct = np.abs(errors) <= tolerance
    rng = np.random.default_rng(check_seed(seed))
    chosen = []
    for want, pool, what in ((n_correct, np.flatnonzero(is_correct), "correct"),
                             (n_wrong, np.flatnonzero(~is_correct), "wrong")):
        if want > pool.size:
            raise ValueError(
                f"asked for {want} {what} queries but only {pool.size} of {errors.size} are {what} "
                f"(tolerance {tolerance})"
            )
        chosen.append(np.sort(rng.choice(pool, size=want, replace=False)).astype(np.int64))
    indices = np.concatenate(chosen)
    return indices, is_correct[indices]
