"""Reference maps: one class per way of matching queries against K reference sets.

Every map copies its reference descriptors (later edits of the caller's arrays do
not change it) and has the same interface:

- ``rank(queries, k=1) -> (Q, k)`` int64 array of distinct place indices, best first
  (equal computed scores go to the lower place index; scores equal only
  mathematically may differ by a float32 epsilon, see :mod:`hopslite.similarity`);
- ``n_places`` (M), ``n_stored_vectors``, ``memory_bytes`` (bytes of the stored
  float32 descriptors) and ``dot_products_per_query`` (D-dimensional dot products
  one query costs).

=========================  ===============  ==================  ====================
map                        stored vectors   dot products/query  paper
=========================  ===============  ==================  ====================
SingleReference            M                M                   one reference set
HOPS                       M                M                   eq. 2
Pooling                    K * M            K * M               eq. 4
DistanceMatrixAggregation  K * M            K * M               eqs. 5-6 (mean)
=========================  ===============  ==================  ====================
"""

from __future__ import annotations

import numpy as np

from ._validation import (
    assume_checked,
    check_matrix,
    check_nonzero_norms,
    check_positive_int,
    check_reference_sets,
    scale_rows,
    zero_rows,
)
from .hdc import PlaceSignatures
from .methods import (
    BEST_SINGLE,
    METHOD_LABELS,
    METHODS,
    SHARED_SCORE_ARGUMENTS,
    Method,
    method_key,
    method_label,
    register_method,
    unregister_method,
)
from .similarity import DEFAULT_BLOCK_BYTES, blocked_top_k, inverse_norms, top_k

__all__ = [
    "ReferenceMap",
    "SingleReference",
    "HOPS",
    "Pooling",
    "DistanceMatrixAggregation",
    "REDUCTIONS",
    "reduce_distances",
    "Method",
    "METHODS",
    "METHOD_LABELS",
    "SHARED_SCORE_ARGUMENTS",
    "register_method",
    "unregister_method",
    "BEST_SINGLE",
    "method_key",
    "method_label",
    "build_map",
    "vectors_per_place",
    "memory_bytes",
]


def _check_nonzero(x: np.ndarray, name: str) -> None:
    check_nonzero_norms(~zero_rows(x), name)  # exact, where a norm could underflow to 0


class ReferenceMap:
    """Common interface of the reference maps (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.random.default_rng(0).standard_normal((4, 100, 32))
    >>> [(m.n_stored_vectors, m.memory_bytes) for m in (HOPS(sets), Pooling(sets))]
    [(100, 12800), (400, 51200)]
    """

    #: Whether the map keeps all K reference sets (K vectors per place) or one
    #: vector per place; :func:`vectors_per_place` reads it.
    keeps_every_set = False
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
                f"queries have {q.shape[1]} dimensions but the map's references have {self._dim}"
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

    Examples
    --------
    >>> refs = [[1.0, 0.0], [0.0, 1.0], [0.7, 0.7]]
    >>> SingleReference(refs).rank([[0.1, 1.0], [1.0, 0.9]], k=2)
    array([[1, 2],
           [2, 0]])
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
        with assume_checked():  # q and the references passed check_matrix (rank, __init__)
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

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> places = rng.standard_normal((50, 64))  # M = 50 places
    >>> summer, winter = (places + 0.8 * rng.standard_normal((50, 64)) for _ in range(2))
    >>> hops = HOPS([summer, winter])
    >>> hops.n_stored_vectors, hops.n_traverses
    (50, 2)
    >>> spring = places + 0.8 * rng.standard_normal((50, 64))
    >>> hops.rank(spring, k=3).shape
    (50, 3)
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

    def add(self, descriptors) -> HOPS:
        """Stack one more traverse (M, D) into the signatures, in O(M * D). Returns self."""
        self._signatures.add(descriptors)
        self._set_references()
        return self

    @property
    def n_traverses(self) -> int:
        """K, the number of reference sets fused so far."""
        return self._signatures.n_traverses

    @staticmethod
    def scores_from_similarities(similarities, reference_norms, signature_norms) -> np.ndarray:
        """HOPS scores from the cosines to each reference set: no signature needed.

        The cosine to a place signature ``s_i = sum_k r_i^k`` follows from the cosines
        to its K descriptors, ``cos(q, s_i) = sum_k |r_i^k| cos(q, r_i^k) / |s_i|``, so a
        table that already holds every (Q, M) similarity matrix gets HOPS for the price
        of a weighted sum (``hopslite.experiments.tables`` does this).

        Parameters
        ----------
        similarities : (K, Q, M) float32 array
            ``similarities[k, j, i] = cos(query j, place i in reference set k)``.
        reference_norms : (K, M) float32 array
            ``|r_i^k|``, the L2 norms of the reference descriptors.
        signature_norms : (M,) float32 array
            ``|s_i|``, the norms of the signatures (nonzero).

        Returns
        -------
        (Q, M) float32 array: ``cos(query j, s_i)``, larger is better.

        Examples
        --------
        >>> import numpy as np
        >>> from hopslite import cosine_similarity
        >>> rng = np.random.default_rng(0)
        >>> sets = rng.standard_normal((3, 5, 8)).astype(np.float32)
        >>> q = rng.standard_normal((2, 8)).astype(np.float32)
        >>> sims = np.stack([cosine_similarity(q, r) for r in sets])
        >>> scores = HOPS.scores_from_similarities(
        ...     sims, np.linalg.norm(sets, axis=2), np.linalg.norm(sets.sum(0), axis=1))
        >>> bool(np.allclose(scores, cosine_similarity(q, sets.sum(0)), atol=1e-6))
        True
        >>> bool((scores.argmax(1) == HOPS(sets).rank(q)[:, 0]).all())
        True
        """
        weighted = np.einsum("kbm,km->bm", similarities, reference_norms)
        return weighted * (1.0 / signature_norms).astype(np.float32)[None, :]


class Pooling(ReferenceMap):
    """All K * M reference vectors in one set; a hit on any copy of place i is place i.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)

    block_bytes : int
        Bytes of one block of K similarity rows held at once while ranking.

    Notes
    -----
    A place's score is its best cosine over the K sets
    (:meth:`scores_from_similarities`); ties go to the lower place index, as
    everywhere else.

    Examples
    --------
    >>> day = [[1.0, 0.0], [0.0, 1.0]]
    >>> night = [[0.0, 1.0], [1.0, 0.0]]  # each place looks like the other at night
    >>> Pooling([day, night]).rank([[1.0, 0.1]], k=2)  # both places match a copy
    array([[0, 1]])
    """

    keeps_every_set = True

    def __init__(self, reference_sets, *, block_bytes: int = DEFAULT_BLOCK_BYTES):
        block_bytes = check_positive_int(block_bytes, "block_bytes")
        sets = check_reference_sets(reference_sets)
        _check_nonzero(sets, "reference_sets")
        n_sets, n_places, dim = sets.shape
        self._n_sets = n_sets
        self._vectors_per_place = n_sets
        # place-major: row i * K + k is place i under condition k
        pooled = np.ascontiguousarray(sets.transpose(1, 0, 2)).reshape(-1, dim)
        self._pooled = scale_rows(pooled)  # exact; only rows that would overflow or underflow
        self.inverse_norms = inverse_norms(self._pooled)
        self._block_bytes = block_bytes
        super().__init__(n_places, dim)

    @property
    def n_sets(self) -> int:
        """K, the number of reference sets pooled."""
        return self._n_sets

    @property
    def pooled_references(self) -> np.ndarray:
        """(K * M, D) float32 stored descriptors (read-only), place-major: row
        ``i * K + k`` is place i under condition k."""
        view = self._pooled.view()
        view.flags.writeable = False
        return view

    @staticmethod
    def scores_from_similarities(similarities) -> np.ndarray:
        """Pooling scores: a place scores its best match over the K reference sets.

        Parameters
        ----------
        similarities : (K, Q, M) float array
            ``similarities[k, j, i]``: query j against place i in reference set k
            (cosines; any positive scale per query gives the same ranking).

        Returns
        -------
        (Q, M) array, ``max_k similarities[k]``, larger is better.

        Examples
        --------
        >>> import numpy as np
        >>> sims = np.array([[[0.1, 0.9]], [[0.8, 0.2]]])  # K = 2 sets, Q = 1, M = 2
        >>> Pooling.scores_from_similarities(sims)
        array([[0.8, 0.9]])
        """
        return similarities.max(axis=0)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        n_sets, n_places = self._n_sets, self._n_places
        pooled_t = self._pooled.T  # a view: no copy of the references

        def score(block: slice) -> np.ndarray:
            sims = q[block] @ pooled_t  # (B, M * K), place-major columns
            sims *= self.inverse_norms[None, :]  # the query norm does not change the ranking
            stack = sims.reshape(sims.shape[0], n_places, n_sets).transpose(2, 0, 1)  # (K, B, M)
            return self.scores_from_similarities(stack)

        indices, _ = blocked_top_k(
            q.shape[0], n_places, score, k, block_bytes=self._block_bytes, itemsize=4 * n_sets
        )
        return indices


_REDUCERS = {
    "mean": lambda d: d.mean(axis=0),
    "min": lambda d: d.min(axis=0),
    "max": lambda d: d.max(axis=0),
    "median": lambda d: np.median(d, axis=0),
}

#: The reductions of :class:`DistanceMatrixAggregation`, in the paper's order.
REDUCTIONS = tuple(_REDUCERS)


def reduce_distances(distances, reduce: str = "mean") -> np.ndarray:
    """Reduce K distance matrices to one, as distance-matrix aggregation does.

    Parameters
    ----------
    distances : (K, Q, M) float array
    reduce : {"mean", "min", "max", "median"}
        ``"mean"`` is the paper's eq. 6; the others are its supplementary variants.

    Returns
    -------
    (Q, M) array of the dtype of ``distances``.

    Examples
    --------
    >>> import numpy as np
    >>> d = np.array([[[0.2, 0.4]], [[0.6, 0.0]]], dtype=np.float32)
    >>> reduce_distances(d, "mean")
    array([[0.4, 0.2]], dtype=float32)
    """
    if reduce not in _REDUCERS:
        raise ValueError(f"reduce must be one of {list(_REDUCERS)}; got {reduce!r}")
    return _REDUCERS[reduce](distances)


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

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.random.default_rng(1).standard_normal((3, 20, 16))
    >>> dma = DistanceMatrixAggregation(sets, reduce="mean")
    >>> dma.distances(sets[0][:2]).shape  # (Q, M) reduced cosine distances
    (2, 20)
    >>> dma.rank(sets[0][:2], k=1).ravel()
    array([0, 1])
    """

    keeps_every_set = True

    def __init__(
        self, reference_sets, reduce: str = "mean", *, block_bytes: int = DEFAULT_BLOCK_BYTES
    ):
        if reduce not in _REDUCERS:
            raise ValueError(f"reduce must be one of {sorted(_REDUCERS)}; got {reduce!r}")
        block_bytes = check_positive_int(block_bytes, "block_bytes")
        sets = check_reference_sets(reference_sets)
        _check_nonzero(sets, "reference_sets")
        self.reduce = reduce
        sets = scale_rows(sets)  # exact; only rows that would overflow or underflow
        self._sets = sets * inverse_norms(sets.reshape(-1, sets.shape[2])).reshape(
            sets.shape[:2] + (1,)
        )
        self._vectors_per_place = sets.shape[0]
        self._block_bytes = block_bytes
        super().__init__(sets.shape[1], sets.shape[2])

    def distances(self, queries) -> np.ndarray:
        """(Q, M) float32 reduced cosine distances (forms the full matrix: small Q only)."""
        q, _ = self._check_rank_args(queries, 1)
        return self._reduced_distances(q / np.linalg.norm(q, axis=1, keepdims=True))

    def _similarities(self, unit_queries: np.ndarray) -> np.ndarray:
        """(K, B, M) cosines of unit queries to every normalised reference set."""
        return np.einsum("bd,kmd->kbm", unit_queries, self._sets, optimize=True)

    def _reduced_distances(self, unit_queries: np.ndarray) -> np.ndarray:
        return reduce_distances(1.0 - self._similarities(unit_queries), self.reduce)

    @staticmethod
    def scores_from_similarities(similarities, reduce: str = "mean") -> np.ndarray:
        """Distance-matrix aggregation scores from the cosines to each reference set.

        The cosine distances ``1 - similarities`` are reduced over the K sets by
        ``reduce``; the score is minus the reduced distance, so larger is better.

        Parameters
        ----------
        similarities : (K, Q, M) float32 array of cosine similarities
        reduce : {"mean", "min", "max", "median"}

        Returns
        -------
        (Q, M) float32 array.

        Examples
        --------
        >>> import numpy as np
        >>> sims = np.array([[[0.5, 0.75]], [[1.0, 0.25]]], dtype=np.float32)
        >>> DistanceMatrixAggregation.scores_from_similarities(sims, "min")  # -(1 - best cos)
        array([[-0.  , -0.25]], dtype=float32)
        """
        return -reduce_distances(1.0 - similarities, reduce)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        q = q / np.linalg.norm(q, axis=1, keepdims=True)
        indices, _ = blocked_top_k(
            q.shape[0],
            self._n_places,
            lambda block: self.scores_from_similarities(self._similarities(q[block]), self.reduce),
            k,
            block_bytes=self._block_bytes,
            itemsize=4 * (self._sets.shape[0] + 1),
        )
        return indices

    def __repr__(self) -> str:
        return super().__repr__()[:-1] + f", reduce={self.reduce!r})"


# -- the built-in methods of the registry (hopslite.methods) ------------------------
# The book's colours: the paper's HOPS blue, and for the other methods the
# colour-blind-safe palette of Okabe and Ito (hopslite.report.plotting).
register_method("single", "single", SingleReference, color="#999999")  # grey
for _reduce, _color in zip(REDUCTIONS, ["#009e73", "#cc79a7", "#56b4e9", "#a08000"]):
    # bluish green, reddish purple, sky blue, dark yellow
    register_method(
        f"dmat {_reduce}",
        f"dMat {_reduce}",
        DistanceMatrixAggregation,
        color=_color,
        options={"reduce": _reduce},
    )
register_method("pooling", "Pooling", Pooling, color="#e69f00")  # orange
register_method("hops", "HOPS", HOPS, color="#1f77b4")  # RGB(31, 119, 180), matplotlib's tab:blue
del _reduce, _color


def build_map(method: str, reference_sets) -> ReferenceMap:
    """The reference map of a method over K reference sets (``"single"`` uses set 0).

    Parameters
    ----------
    method : str
        A name accepted by :func:`method_key`.
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)

    Returns
    -------
    ReferenceMap

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.random.default_rng(0).standard_normal((3, 10, 4))
    >>> build_map("dmat median", sets)
    DistanceMatrixAggregation(n_places=10, dim=4, n_stored_vectors=30, reduce='median')
    """
    return METHODS[method_key(method)].build(reference_sets)


def vectors_per_place(method: str, n_sets) -> np.ndarray:
    """Stored D-dimensional vectors per place: 1 for ``single`` and ``hops``, K for the
    methods that keep every set (``pooling``, ``dmat ...``); the maps' ``n_stored_vectors``
    over M.

    Examples
    --------
    >>> vectors_per_place("hops", 10), vectors_per_place("pooling", 10)
    (array(1.), array(10.))
    """
    cls = METHODS[method_key(method)].cls
    k = np.asarray(n_sets, dtype=np.float64)
    if np.any(k < 1):
        raise ValueError(f"n_sets must be >= 1; got {k}")
    return k if cls.keeps_every_set else np.ones_like(k)


def memory_bytes(n_places, n_sets, dim, method: str, bytes_per_value=4.0) -> np.ndarray:
    """Bytes of the stored descriptors of a map, M * (vectors per place) * D * bytes.

    Parameters
    ----------
    n_places, n_sets, dim : int or arrays (broadcast), M, K and D
    method : str, a name accepted by :func:`method_key`
    bytes_per_value : float or array; 4 for float32, 1/8 for 1-bit codes

    Returns
    -------
    float64 array (no integer overflow at planet scale). For float32 it equals the
    maps' ``memory_bytes``.

    Examples
    --------
    >>> float(memory_bytes(1000, 5, 512, "hops")), float(memory_bytes(1000, 5, 512, "pooling"))
    (2048000.0, 10240000.0)
    """
    m = np.asarray(n_places, dtype=np.float64)
    d = np.asarray(dim, dtype=np.float64)
    b = np.asarray(bytes_per_value, dtype=np.float64)
    if np.any(m < 1) or np.any(d < 1) or np.any(b <= 0):
        raise ValueError("n_places and dim must be >= 1 and bytes_per_value > 0")
    return m * vectors_per_place(method, n_sets) * d * b
