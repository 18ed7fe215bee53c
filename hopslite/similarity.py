"""Cosine similarity and blocked exact nearest-neighbour search.

All similarities are computed in float32 unless a ``dtype`` (float32 or float64) is
given. Inputs need not be normalised: each row is divided by its L2 norm, so all-zero
rows are rejected (cosine similarity is undefined for them). Rows of any finite
magnitude are accepted: a row whose squared norm would overflow or underflow is first
rescaled by a power of two, which is exact and does not change its cosines (ordinary
rows are never touched, see ``_validation.scale_rows``).

Ties: when several references have the same similarity to a query *as computed* (the
same float), the one with the lower index ranks first. Every ranking function in
hopslite follows this policy. Similarities that are equal mathematically but computed
from different columns of a matrix product (a duplicated reference row, a row and its
positive multiple) may differ in the last bit: BLAS rounds column blocks differently,
so even two identical rows can score one float32 epsilon (1.2e-7) apart. Such a pair
is ordered by the computed values, not by index; no tolerance is applied, because one
would also merge genuinely different scores and change established rankings.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from ._validation import check_float_dtype, check_matrix, check_positive_int, squared_norms

__all__ = [
    "l2_normalize",
    "cosine_similarity",
    "paired_cosine",
    "top_k",
    "select_top_k",
    "blocked_top_k",
    "inverse_norms",
    "block_rows",
    "iter_blocks",
    "DEFAULT_BLOCK_BYTES",
]

#: Upper bound on the bytes of one block of scores held at once by ``top_k``.
DEFAULT_BLOCK_BYTES = 128 * 2**20


def l2_normalize(x, *, name: str = "x", dtype=np.float32) -> np.ndarray:
    """Divide every row of ``x`` by its L2 norm.

    Parameters
    ----------
    x : array-like (N, D)
    dtype : floating dtype of the result.

    Returns
    -------
    (N, D) array of ``dtype`` whose rows have unit norm. Zero rows raise ValueError.

    Examples
    --------
    >>> l2_normalize([[3.0, 4.0], [0.0, 2.0]])
    array([[0.6, 0.8],
           [0. , 1. ]], dtype=float32)
    """
    x = check_matrix(x, name, dtype=dtype, nonzero_rows=True, scaled=True)
    return x / np.linalg.norm(x, axis=1, keepdims=True)


def inverse_norms(x: np.ndarray) -> np.ndarray:
    """1 / ||row|| for every row of a 2-D float array, in its dtype.

    Shared by every cosine in the package (similarities are scaled by these rather
    than computed on normalised copies). Rows must be nonzero (checked by the
    callers, e.g. ``check_matrix(..., nonzero_rows=True)``).

    Examples
    --------
    >>> import numpy as np
    >>> inverse_norms(np.array([[3.0, 4.0], [0.0, 0.5]]))
    array([0.2, 2. ])
    """
    return (1.0 / np.sqrt(squared_norms(x))).astype(x.dtype, copy=False)


def cosine_similarity(queries, references, *, dtype=np.float32) -> np.ndarray:
    """Cosine similarity between every query and every reference.

    Parameters
    ----------
    queries : array-like (Q, D)
    references : array-like (M, D)
        Neither needs to be normalised; zero-norm rows raise ValueError.
    dtype : floating dtype of the computation and the result (float32 by default).

    Returns
    -------
    (Q, M) array of ``dtype`` with values in [-1, 1].

    Examples
    --------
    >>> cosine_similarity([[1.0, 0.0]], [[2.0, 0.0], [1.0, 1.0], [0.0, -3.0]])
    array([[1.        , 0.70710677, 0.        ]], dtype=float32)
    """
    q = check_matrix(queries, "queries", dtype=dtype, nonzero_rows=True, scaled=True)
    r = check_matrix(references, "references", dtype=dtype, nonzero_rows=True, scaled=True)
    _check_same_dim(q, r)
    sims = q @ r.T
    sims *= inverse_norms(q)[:, None]
    sims *= inverse_norms(r)[None, :]
    return np.clip(sims, -1.0, 1.0, out=sims)


def paired_cosine(a, b, *, dtype=np.float32) -> np.ndarray:
    """Cosine similarity of corresponding rows: ``cos(a[i], b[i])`` for every i.

    Parameters
    ----------
    a, b : array-like (N, D), same shape, nonzero rows

    Returns
    -------
    (N,) array of ``dtype``.

    Examples
    --------
    >>> paired_cosine([[1.0, 0.0], [3.0, 4.0]], [[5.0, 0.0], [0.0, -2.0]])
    array([ 1. , -0.8], dtype=float32)
    """
    a = check_matrix(a, "a", dtype=dtype, nonzero_rows=True, scaled=True)
    b = check_matrix(b, "b", dtype=dtype, nonzero_rows=True, scaled=True)
    if a.shape != b.shape:
        raise ValueError(f"a has shape {a.shape} but b has shape {b.shape}; expected equal shapes")
    dots = np.einsum("nd,nd->n", a, b)
    return np.clip(dots * inverse_norms(a) * inverse_norms(b), -1.0, 1.0)


def _check_same_dim(q: np.ndarray, r: np.ndarray, names=("queries", "references")) -> None:
    if q.shape[1] != r.shape[1]:
        raise ValueError(
            f"{names[0]} have {q.shape[1]} dimensions but {names[1]} have {r.shape[1]}"
        )


def block_rows(n_cols: int, itemsize: int, block_bytes: int) -> int:
    """Rows of an (rows, n_cols) score block that fit in ``block_bytes`` (at least 1).

    The blocking rule of :func:`top_k`, the maps and the tables: memory stays about
    ``block_bytes`` whatever the number of queries.

    Examples
    --------
    >>> block_rows(n_cols=1000, itemsize=4, block_bytes=40_000)
    10
    """
    return max(1, block_bytes // max(1, n_cols * itemsize))


def iter_blocks(n: int, rows: int) -> Iterator[slice]:
    """Consecutive slices of at most ``rows`` rows that cover ``range(n)``.

    Examples
    --------
    >>> list(iter_blocks(5, 2))
    [slice(0, 2, None), slice(2, 4, None), slice(4, 5, None)]
    """
    for start in range(0, n, rows):
        yield slice(start, min(n, start + rows))


def select_top_k(scores: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices and values of the k largest entries of each row, best first.

    Ties (entries with the same value) go to the lower column index, whatever the row
    length or k; values that differ in the last bit are not ties.

    Parameters
    ----------
    scores : (B, M) float array
    k : int, 1 <= k <= M

    Returns
    -------
    indices : (B, k) int64
    values : (B, k), dtype of ``scores``

    Examples
    --------
    >>> import numpy as np
    >>> idx, vals = select_top_k(np.array([[0.2, 0.9, 0.9, 0.1]]), 3)
    >>> idx, vals  # the tie at 0.9 goes to the lower index
    (array([[1, 2, 0]]), array([[0.9, 0.9, 0.2]]))
    """
    b, m = scores.shape
    if k == 1:  # argmax returns the first (lowest-index) maximum
        idx = np.argmax(scores, axis=1)[:, None]
        return idx.astype(np.int64), np.take_along_axis(scores, idx, axis=1)
    if k < m:
        cand = np.argpartition(-scores, k - 1, axis=1)[:, :k]
        vals = np.take_along_axis(scores, cand, axis=1)
        kth = vals.min(axis=1)
        # argpartition may pick any of several entries equal to the k-th value;
        # redo those rows exactly so that ties always go to the lower index.
        n_at_kth = (scores == kth[:, None]).sum(axis=1)
        n_taken = (vals == kth[:, None]).sum(axis=1)
        for row in np.flatnonzero(n_at_kth != n_taken):
            cand[row] = np.argsort(-scores[row], kind="stable")[:k]
    else:
        cand = np.broadcast_to(np.arange(m), (b, m)).copy()
    vals = np.take_along_axis(scores, cand, axis=1)
    order = np.lexsort((cand, -vals), axis=1)  # by value descending, then index
    idx = np.take_along_axis(cand, order, axis=1).astype(np.int64)
    return idx, np.take_along_axis(vals, order, axis=1)


def blocked_top_k(
    n_queries: int,
    n_candidates: int,
    score_block: Callable[[slice], np.ndarray],
    k: int,
    *,
    block_bytes: int = DEFAULT_BLOCK_BYTES,
    itemsize: int = 4,
    dtype=np.float32,
) -> tuple[np.ndarray, np.ndarray]:
    """Run ``select_top_k`` over query blocks scored by ``score_block(rows)``.

    ``score_block`` returns the (rows, n_candidates) scores (larger is better) of the
    queries in the slice; only one block is alive at a time, so memory stays at
    about ``block_bytes`` whatever the number of queries.

    Examples
    --------
    >>> import numpy as np
    >>> scores = np.array([[0.1, 0.5], [0.7, 0.3], [0.2, 0.4]], dtype=np.float32)
    >>> idx, _ = blocked_top_k(3, 2, lambda rows: scores[rows], 1, block_bytes=8)
    >>> idx.ravel()  # one query per block of 8 bytes, same answer as in one block
    array([1, 0, 1])
    """
    rows = block_rows(n_candidates, itemsize, block_bytes)
    indices = np.empty((n_queries, k), dtype=np.int64)
    values = np.empty((n_queries, k), dtype=dtype)
    for block in iter_blocks(n_queries, rows):
        indices[block], values[block] = select_top_k(score_block(block), k)
    return indices, values


def top_k(
    queries, references, k: int = 1, *, dtype=np.float32, block_bytes: int = DEFAULT_BLOCK_BYTES
) -> tuple[np.ndarray, np.ndarray]:
    """The k references most similar (cosine) to each query, best first.

    Exact search, computed in blocks of queries so that the extra memory stays about
    ``block_bytes`` whatever Q and M (no Q x M matrix is ever formed). Ties between
    equal computed similarities go to the lower reference index (duplicated or
    proportional references may score a float32 epsilon apart, see the module notes).

    Parameters
    ----------
    queries : array-like (Q, D)
    references : array-like (M, D)
        Not necessarily normalised; zero-norm rows raise ValueError.
    k : int
        Number of neighbours, 1 <= k <= M.
    dtype : floating dtype of the computation (float32 by default).
    block_bytes : int
        Size of one block of scores, in bytes.

    Returns
    -------
    indices : (Q, k) int64 array of reference rows, most similar first.
    similarities : (Q, k) array of ``dtype``: their cosine similarities.

    Examples
    --------
    >>> refs = [[1.0, 0.0], [0.0, 1.0], [0.7, 0.7]]
    >>> idx, sims = top_k([[1.0, 0.1], [0.0, 2.0]], refs, k=2)
    >>> idx
    array([[0, 2],
           [1, 2]])
    """
    dtype = check_float_dtype(dtype)
    block_bytes = check_positive_int(block_bytes, "block_bytes")
    q = check_matrix(queries, "queries", dtype=dtype, nonzero_rows=True, scaled=True)
    r = check_matrix(references, "references", dtype=dtype, nonzero_rows=True, scaled=True)
    _check_same_dim(q, r)
    k = check_positive_int(k, "k", maximum=r.shape[0])
    inv_r = inverse_norms(r)
    r_t = r.T  # a view: no copy of the references

    def score(block: slice) -> np.ndarray:
        sims = q[block] @ r_t
        sims *= inv_r[None, :]  # scaling columns keeps the reference copy-free
        return sims

    indices, sims = blocked_top_k(
        q.shape[0],
        r.shape[0],
        score,
        k,
        block_bytes=block_bytes,
        itemsize=np.dtype(dtype).itemsize,
        dtype=dtype,
    )
    sims *= inverse_norms(q)[:, None]  # query norms do not change the ranking
    return indices, np.clip(sims, -1.0, 1.0, out=sims)
