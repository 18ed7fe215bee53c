"""Pooling on standardised scores: the book's baseline, and which set wins the top match.

Pooling compares raw cosines across reference sets, so a set whose cosines run higher
for a query wins nearly every top match, right or wrong. :func:`standardize_scores`
puts every (set, query) row of scores on one scale (zero mean, unit variance over the
places), an affine change per row that leaves every single-reference result as it is;
:class:`StandardizedPooling` pools after it (the book's baseline, not a method of the
paper), and :func:`source_shares` counts which set supplies each query's top pooling
match, raw or standardised. :mod:`hopslite.experiments.identifiability` uses all three
in its variants.
"""

from __future__ import annotations

import numpy as np

from ..maps import Pooling

__all__ = ["StandardizedPooling", "standardize_scores", "source_shares"]


def standardize_scores(similarities) -> np.ndarray:
    """Standardise every (set, query) row of a (K, Q, M) score stack over the M places.

    Each row ``similarities[k, j]`` becomes ``(s - mean) / sd``; a constant row becomes
    zeros. The order of the places in every row, and so every single-reference result,
    is unchanged.

    Examples
    --------
    >>> import numpy as np
    >>> standardize_scores(np.array([[[1.0, 2.0, 3.0]]])).round(3)
    array([[[-1.225,  0.   ,  1.225]]])
    """
    s = np.asarray(similarities, dtype=np.float64)
    if s.ndim != 3:
        raise ValueError(f"similarities must be a (K, Q, M) array; got shape {s.shape}")
    centred = s - s.mean(axis=2, keepdims=True)
    sd = centred.std(axis=2, keepdims=True)
    return np.divide(centred, sd, out=np.zeros_like(centred), where=sd > 0)


class StandardizedPooling(Pooling):
    """Pooling after standardising each reference set's scores per query (the book's baseline).

    Pooling compares raw cosines across sets; when one set's cosines run higher for a
    query (a traverse under the query's own light), that set wins nearly every top match,
    right or wrong. Standardising each set's row of scores first (zero mean, unit
    variance over the places, :func:`standardize_scores`) puts the sets on one scale; a
    place then scores its best standardised match. This is not a method of the paper.

    Examples
    --------
    >>> import numpy as np
    >>> sims = np.array([[[0.9, 0.8, 0.7]],    # set 0: high cosines, little spread
    ...                  [[0.1, 0.6, 0.1]]])   # set 1: low cosines, one clear match
    >>> int(Pooling.scores_from_similarities(sims).argmax())   # raw: set 0 decides
    0
    >>> int(StandardizedPooling.scores_from_similarities(sims).argmax())
    1
    """

    @staticmethod
    def scores_from_similarities(similarities) -> np.ndarray:
        """(K, Q, M) cosines -> (Q, M) scores: the best standardised score over the K sets."""
        return standardize_scores(similarities).max(axis=0)


def source_shares(similarities, standardize: bool = False) -> np.ndarray:
    """Share of the queries whose top pooling match comes from each reference set.

    Parameters
    ----------
    similarities : (K, Q, M) array of cosines, as for ``Pooling.scores_from_similarities``
    standardize : bool
        Standardise each row first (:class:`StandardizedPooling`).

    Returns
    -------
    (K,) float array summing to 1.

    Examples
    --------
    >>> import numpy as np
    >>> sims = np.array([[[0.9, 0.1], [0.2, 0.3]], [[0.5, 0.5], [0.8, 0.1]]])
    >>> source_shares(sims)  # query 0's best is in set 0, query 1's in set 1
    array([0.5, 0.5])
    """
    s = standardize_scores(similarities) if standardize else np.asarray(similarities)
    if s.ndim != 3:
        raise ValueError(f"similarities must be a (K, Q, M) array; got shape {s.shape}")
    n_sets, n_queries, n_places = s.shape
    best = s.transpose(1, 0, 2).reshape(n_queries, -1).argmax(axis=1) // n_places
    return np.bincount(best, minlength=n_sets) / n_queries
