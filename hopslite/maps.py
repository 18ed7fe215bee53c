"""Reference maps: one class per way of matching queries against K reference sets.

Every map copies its reference descriptors (later edits of the caller's arrays do
not change it) and has the same interface:

- ``rank(queries, k=1) -> (Q, k)`` int64 array of distinct place indices, best first
  (ties go to the lower place index);
- ``n_places`` (M), ``n_stored_vectors``, ``memory_bytes`` (bytes of the stored
  float32 descriptors) and ``dot_products_per_query`` (D-dimensional dot products
  one query costs).

=========================  ===============  =================  ====================
map                        stored vectors   dot products/query  paper
=========================  ===============  =================  ====================
SingleReference            M                M                   one reference set
HOPS                       M                M                   eq. 2
Pooling                    K * M            K * M               eq. 4
DistanceMatrixAggregation  K * M            K * M               eqs. 5-6 (mean)
=========================  ===============  =================  ====================
"""

from __future__ import annotations

import numpy as np

from ._validation import (
    check_matrix,
    check_positive_int,
    check_reference_sets,
    scale_rows,
    zero_rows,
)
from .hdc import PlaceSignatures
from .similarity import (
    DEFAULT_BLOCK_BYTES,
    _inverse_norms,
    blocked_top_k,
    top_k,
)

__all__ = ["ReferenceMap", "SingleReference", "HOPS", "Pooling", "DistanceMatrixAggregation"]


def _check_nonzero(x: np.ndarray, name: str) -> None:
    zero = zero_rows(x)
    if np.any(zero):
        where = np.argwhere(zero)[0]
        raise ValueError(
            f"{name} has all-zero descriptors (cosine similarity is undefined), "
            f"the first at index {tuple(int(i) for i in where)}"
        )


class ReferenceMap:
    """Common interface of the reference maps (see the module docstring)."""

    #: Number of D-dimensional vectors kept per place.
    _vectors_per_place = 1

    def __init__(self, n_places: int, dim: int):
        self._n_places = n_places
        self._dim = dim

    @property
    def n_places(self) -> int:
        """M, the number of places."""
        return self._n_places

    @property
    def dim(self) -> int:
        """D, the descriptor dimension."""
        return self._dim

    @property
    def n_stored_vectors(self) -> int:
        """Number of D-dimensional descriptors the map keeps."""
        return self._vectors_per_place * self._n_places

    @property
    def memory_bytes(self) -> int:
        """Bytes of the stored float32 descriptors."""
        return self.n_stored_vectors * self._dim * 4

    @property
    def dot_products_per_query(self) -> int:
        """D-dimensional dot products needed to rank one query."""
        return self.n_stored_vectors

    def _check_rank_args(self, queries, k) -> tuple[np.ndarray, int]:
        q = check_matrix(queries, "queries", nonzero_rows=True, scaled=True)
        if q.shape[1] != self._dim:
            raise ValueError(
                f"queries have {q.shape[1]} dimensions but the map's references have "
                f"{self._dim}"
            )
        return q, check_positive_int(k, "k", maximum=self._n_places)

    def rank(self, queries, k: int = 1) -> np.ndarray:
        """The k best places for each query.

        Parameters
        ----------
        queries : array-like (Q, D), not necessarily normalised
        k : int, 1 <= k <= n_places

        Returns
        -------
        (Q, k) int64 array of distinct place indices, best first.
        """
        q, k = self._check_rank_args(queries, k)
        return self._rank(q, k)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        raise NotImplementedError

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(n_places={self.n_places}, dim={self.dim}, "
            f"n_stored_vectors={self.n_stored_vectors})"
        )


class SingleReference(ReferenceMap):
    """Match against one reference set: the usual VPR formulation (paper eq. 1).

    Parameters
    ----------
    references : array-like (M, D)
        One descriptor per place; row i is place i. Need not be normalised. Copied,
        like the inputs of every map: editing the caller's array later does not
        change the map. Rows whose norm would overflow or underflow float32 are
        stored multiplied by a power of two (their cosines are unchanged).
    """

    def __init__(self, references):
        refs = check_matrix(references, "references", nonzero_rows=True, scaled=True)
        if np.may_share_memory(refs, references):
            refs = refs.copy()
        refs.flags.writeable = False
        self._references = refs
        super().__init__(*self._references.shape)

    @property
    def references(self) -> np.ndarray:
        """(M, D) float32 stored descriptors (read-only)."""
        return self._references

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        return top_k(q, self._references, k)[0]


class HOPS(SingleReference):
    """One place signature per place: the sum of its K reference descriptors (eq. 2).

    Stores M vectors and costs M dot products per query, whatever K.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
    normalize_inputs : bool
        L2-normalise each descriptor before summing (default False, as the authors'
        code does).
    """

    def __init__(self, reference_sets, *, normalize_inputs: bool = False):
        self._signatures = PlaceSignatures.from_sets(
            reference_sets, normalize_inputs=normalize_inputs
        )
        self._set_references()

    def _set_references(self) -> None:
        sums = self._signatures.signatures
        _check_nonzero(sums, "the HOPS signatures (the reference sets cancel out)")
        self._references = sums
        ReferenceMap.__init__(self, *sums.shape)

    def add(self, descriptors) -> "HOPS":
        """Stack one more traverse (M, D) into the signatures, in O(M * D). Returns self."""
        self._signatures.add(descriptors)
        self._set_references()
        return self

    @property
    def n_traverses(self) -> int:
        """K, the number of reference sets fused so far."""
        return self._signatures.n_traverses


class Pooling(ReferenceMap):
    """All K * M reference vectors in one set; a hit on any copy of place i is place i.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)

    Notes
    -----
    The pooled vectors are stored place-major (row ``i * K + k`` is place i under
    condition k), so that ties go to the lower place index as everywhere else.
    """

    def __init__(self, reference_sets):
        sets = check_reference_sets(reference_sets)
        _check_nonzero(sets, "reference_sets")
        n_sets, n_places, dim = sets.shape
        self._n_sets = n_sets
        self._vectors_per_place = n_sets
        self._pooled = np.ascontiguousarray(sets.transpose(1, 0, 2)).reshape(-1, dim)
        super().__init__(n_places, dim)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        # Each place owns K rows, so the best K * k rows hold at least k places.
        rows = top_k(q, self._pooled, min(k * self._n_sets, self._pooled.shape[0]))[0]
        places = rows // self._n_sets
        return _first_distinct(places, k)


def _first_distinct(places: np.ndarray, k: int) -> np.ndarray:
    """The first k distinct values of every row of ``places`` (Q, L), in order."""
    order = np.argsort(places, axis=1, kind="stable")
    sorted_places = np.take_along_axis(places, order, axis=1)
    first_sorted = np.ones_like(sorted_places, dtype=bool)
    first_sorted[:, 1:] = sorted_places[:, 1:] != sorted_places[:, :-1]
    first = np.empty_like(first_sorted)
    np.put_along_axis(first, order, first_sorted, axis=1)
    positions = np.argsort(~first, axis=1, kind="stable")[:, :k]
    return np.take_along_axis(places, positions, axis=1)


_REDUCERS = {
    "mean": lambda d: d.mean(axis=0),
    "min": lambda d: d.min(axis=0),
    "max": lambda d: d.max(axis=0),
    "median": lambda d: np.median(d, axis=0),
}


class DistanceMatrixAggregation(ReferenceMap):
    """Match against each of K reference sets, then reduce the K distance matrices.

    The cosine distance ``1 - cos(q, r_i^k)`` is computed for every set k and reduced
    over k by ``reduce``; the place with the lowest reduced distance wins. ``"mean"``
    is the paper's distance matrix averaging (eq. 6, after Fischer & Milford 2020);
    ``"min"``, ``"max"`` and ``"median"`` are the supplementary variants.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
    reduce : {"mean", "min", "max", "median"}
    block_bytes : int
        Bytes of one block of K distance rows held at once while ranking.
    """

    def __init__(self, reference_sets, reduce: str = "mean", *, block_bytes: int = DEFAULT_BLOCK_BYTES):
        if reduce not in _REDUCERS:
            raise ValueError(f"reduce must be one of {sorted(_REDUCERS)}; got {reduce!r}")
        block_bytes = check_positive_int(block_bytes, "block_bytes")
        sets = check_reference_sets(reference_sets)
        _check_nonzero(sets, "reference_sets")
        self.reduce = reduce
        sets = scale_rows(sets)  # exact; only rows that would overflow or underflow
        self._sets = sets * _inverse_norms(sets.reshape(-1, sets.shape[2])).reshape(
            sets.shape[:2] + (1,)
        )
        self._vectors_per_place = sets.shape[0]
        self._block_bytes = block_bytes
        super().__init__(sets.shape[1], sets.shape[2])

    def distances(self, queries) -> np.ndarray:
        """(Q, M) float32 reduced cosine distances (forms the full matrix: small Q only)."""
        q, _ = self._check_rank_args(queries, 1)
        return self._reduced_distances(q / np.linalg.norm(q, axis=1, keepdims=True))

    def _reduced_distances(self, unit_queries: np.ndarray) -> np.ndarray:
        dists = 1.0 - np.einsum("bd,kmd->kbm", unit_queries, self._sets, optimize=True)
        return _REDUCERS[self.reduce](dists).astype(np.float32, copy=False)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        q = q / np.linalg.norm(q, axis=1, keepdims=True)
        indices, _ = blocked_top_k(
            q.shape[0],
            self._n_places,
            lambda block: -self._reduced_distances(q[block]),
            k,
            block_bytes=self._block_bytes,
            itemsize=4 * (self._sets.shape[0] + 1),
        )
        return indices

    def __repr__(self) -> str:
        return super().__repr__()[:-1] + f", reduce={self.reduce!r})"
