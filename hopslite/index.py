"""Reference maps in a faiss vector index: the same rankings, searched exactly or approximately.

A map's stored vectors (one reference set, the HOPS signatures, or the K sets of
pooling) go into a faiss index on L2-normalised float32 rows with the inner-product
metric, so that exact search ranks by cosine similarity as the maps do.
:class:`IndexedMap` ranks queries like :meth:`hopslite.maps.ReferenceMap.rank`: a
(Q, k) int64 array of distinct place indices, best first, that
:func:`hopslite.recall_at_n` and the tables take unchanged.

The kinds of index (:data:`INDEX_KINDS`), by their faiss factory strings:

==========  ===========================  =====================================================
kind        factory string               what it stores and searches
==========  ===========================  =====================================================
flat        ``Flat``                     float32 vectors, every one compared: exact
ivf-flat    ``IVF{nlist},Flat``          float32 vectors in nlist k-means cells; nprobe cells
                                         searched
ivf-pq      ``IVF{nlist},PQ{code_bytes}``  code_bytes bytes per vector (product quantisation,
                                         8 bits per sub-vector, of the residual to the cell)
sq8         ``SQ8``                      one byte per dimension (8-bit scalar quantisation),
                                         every vector compared
hnsw        ``HNSW{hnsw_m},Flat``        float32 vectors in a navigable small-world graph
                                         of hnsw_m links per vector; ef_search candidates
==========  ===========================  =====================================================

Any other faiss factory string can be given instead of a kind (``factory=``).

Ties: hopslite's own rankings break ties towards the lower place index. faiss's
flat search (measured with faiss-cpu 1.16) keeps the lowest ids among vectors tied at
the k-th score but lists tied results in decreasing id order; :meth:`IndexedMap.rank`
re-sorts every row of faiss's results by score, then id, so ties go to the lower
index here too (for pooling the vectors are numbered place-major, place i's rows
before place i + 1's). faiss computes its scores with its own matrix products, which
can differ from NumPy's in the last bits, so two places whose cosines differ by about
1e-7 may still come out in either order: compare rankings on data without near-ties.

faiss is imported on first use (``pip install "hopslite[index]"``), so ``import
hopslite`` keeps needing numpy and scipy only.
"""

from __future__ import annotations

import numpy as np

from ._optional import optional_import
from ._validation import check_positive_int, check_seed
from .maps import Pooling, ReferenceMap, SingleReference

__all__ = ["INDEX_KINDS", "factory_string", "map_vectors", "IndexedMap", "default_nlist"]

#: Named kinds of index -> their faiss factory string (placeholders filled by
#: :func:`factory_string`).
INDEX_KINDS = {
    "flat": "Flat",
    "ivf-flat": "IVF{nlist},Flat",
    "ivf-pq": "IVF{nlist},PQ{code_bytes}",
    "sq8": "SQ8",
    "hnsw": "HNSW{hnsw_m},Flat",
}

#: Fewest training vectors per k-means centroid that faiss trains on without warning.
MIN_POINTS_PER_CENTROID = 39
#: Centroids of one product-quantiser sub-space (8-bit codes).
PQ_CENTROIDS = 256


def _faiss():
    return optional_import("faiss")


def default_nlist(n_vectors: int) -> int:
    """Cells of an inverted file for ``n_vectors`` vectors: about sqrt(N), and at most
    N / 39 so that every k-means centroid has 39 training vectors (faiss's minimum).

    Examples
    --------
    >>> default_nlist(10_000), default_nlist(1_000_000), default_nlist(100)
    (100, 1000, 2)
    """
    n = check_positive_int(n_vectors, "n_vectors")
    return max(1, min(int(round(np.sqrt(n))), n // MIN_POINTS_PER_CENTROID))


def factory_string(
    kind: str,
    dim: int,
    n_vectors: int,
    *,
    nlist: int | None = None,
    code_bytes: int = 16,
    hnsw_m: int = 32,
) -> str:
    """The faiss factory string of a named kind, with its parameters checked.

    Parameters
    ----------
    kind : str, a key of :data:`INDEX_KINDS`
    dim : int, D, the vectors' dimension
    n_vectors : int, vectors that will be trained on and added
    nlist : int, optional
        Inverted-file cells (``ivf-*``); default :func:`default_nlist`.
    code_bytes : int
        Bytes per vector of ``ivf-pq`` (its number of 8-bit sub-quantisers); must
        divide ``dim``.
    hnsw_m : int
        Graph links per vector of ``hnsw``.

    Examples
    --------
    >>> factory_string("ivf-pq", 128, 10_000, code_bytes=16)
    'IVF100,PQ16'
    >>> factory_string("hnsw", 128, 10_000)
    'HNSW32,Flat'
    """
    if kind not in INDEX_KINDS:
        raise ValueError(
            f"unknown index kind {kind!r}; choose from {list(INDEX_KINDS)} "
            "or pass a faiss factory string as factory="
        )
    dim = check_positive_int(dim, "dim")
    n = check_positive_int(n_vectors, "n_vectors")
    if kind.startswith("ivf"):
        nlist = default_nlist(n) if nlist is None else check_positive_int(nlist, "nlist")
        if n < nlist:
            raise ValueError(
                f"an IVF index of nlist={nlist} cells cannot be trained on {n} vectors; "
                f"it needs at least nlist vectors (lower nlist or add vectors)"
            )
    if kind == "ivf-pq":
        code_bytes = check_positive_int(code_bytes, "code_bytes")
        if dim % code_bytes:
            raise ValueError(
                f"code_bytes={code_bytes} must divide the dimension {dim} "
                "(one 8-bit code per sub-vector of dim / code_bytes values)"
            )
        if n < PQ_CENTROIDS:
            raise ValueError(
                f"an IVF-PQ index cannot be trained on {n} vectors: its 8-bit "
                f"quantisers need at least {PQ_CENTROIDS}"
            )
    if kind == "hnsw":
        hnsw_m = check_positive_int(hnsw_m, "hnsw_m")
    return INDEX_KINDS[kind].format(nlist=nlist, code_bytes=code_bytes, hnsw_m=hnsw_m)


def map_vectors(reference_map: ReferenceMap) -> tuple[np.ndarray, int]:
    """The vectors a map compares a query with, and how many rows each place has.

    Parameters
    ----------
    reference_map : SingleReference, HOPS or Pooling

    Returns
    -------
    vectors : (M * K, D) float32 array, read-only; for pooling row ``i * K + k`` is place
        i under condition k (place-major), for the others row i is place i.
    rows_per_place : int, K for pooling, else 1.

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.random.default_rng(0).standard_normal((3, 10, 4))
    >>> [map_vectors(m)[0].shape for m in (HOPS(sets), Pooling(sets))]
    [(10, 4), (30, 4)]
    """
    if isinstance(reference_map, Pooling):
        return reference_map.pooled_references, reference_map.n_sets
    if isinstance(reference_map, SingleReference):  # HOPS too: its references are the signatures
        return reference_map.references, 1
    raise TypeError(
        f"a {type(reference_map).__name__} cannot be searched in a vector index: only maps that "
        "rank by the best cosine to stored vectors can (SingleReference, HOPS, Pooling); "
        "distance-matrix aggregation needs every set's cosine to every place"
    )


def _unit_rows(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x / np.linalg.norm(x, axis=1, keepdims=True), dtype=np.float32)


class IndexedMap(ReferenceMap):
    """A reference map's vectors in a faiss index, ranked like the map.

    A :class:`~hopslite.maps.ReferenceMap` itself: ``rank``, ``n_places``, ``dim`` and
    ``n_stored_vectors`` as for the maps; ``memory_bytes`` is the serialised index.

    Parameters
    ----------
    reference_map : SingleReference, HOPS or Pooling
    kind : str
        A key of :data:`INDEX_KINDS` (ignored when ``factory`` is given).
    factory : str, optional
        Any faiss factory string (``"IVF256,PQ32x8"``, ``"OPQ16,IVF100,PQ16"``, ...).
    nlist, code_bytes, hnsw_m : int
        Parameters of the named kinds (:func:`factory_string`).
    nprobe : int
        Inverted-file cells searched per query (IVF kinds).
    ef_search : int
        Candidates kept while walking the graph (HNSW).
    training_per_centroid : int
        faiss's k-means (IVF cells, PQ sub-quantisers) trains on a random sample of at
        most this many vectors per centroid (faiss's default is 256; 64 trains four
        times faster for nearly the same codes).
    seed : int
        Seed of faiss's k-means (IVF, PQ); the same seed and data give the same index.
        faiss's warning for fewer than 39 training vectors per centroid is silenced: a
        small map (a few hundred places) trains on what it has, and its measured recall
        shows the cost.

    Attributes
    ----------
    kind : str or None, the named kind (None when built from ``factory``).
    factory : str, the factory string built.
    n_places, n_stored_vectors, dim : int

    Examples
    --------
    >>> import numpy as np, hopslite as hl
    >>> rng = np.random.default_rng(0)
    >>> places = rng.standard_normal((500, 32))
    >>> sets = places + 0.5 * rng.standard_normal((3, 500, 32))
    >>> exact = IndexedMap(hl.HOPS(sets), "flat")
    >>> bool((exact.rank(places, k=3) == hl.HOPS(sets).rank(places, k=3)).all())
    True
    >>> pooled = IndexedMap(hl.Pooling(sets), "ivf-flat", nprobe=4)
    >>> pooled.factory, pooled.n_stored_vectors
    ('IVF38,Flat', 1500)
    """

    def __init__(
        self,
        reference_map: ReferenceMap,
        kind: str = "flat",
        *,
        factory: str | None = None,
        nlist: int | None = None,
        code_bytes: int = 16,
        hnsw_m: int = 32,
        nprobe: int = 16,
        ef_search: int = 64,
        training_per_centroid: int = 64,
        seed: int = 0,
    ):
        faiss = _faiss()
        vectors, self._rows_per_place = map_vectors(reference_map)
        super().__init__(reference_map.n_places, reference_map.dim)
        n = vectors.shape[0]
        if factory is None:
            factory = factory_string(
                kind, self._dim, n, nlist=nlist, code_bytes=code_bytes, hnsw_m=hnsw_m
            )
        elif not isinstance(factory, str) or not factory.strip():
            raise ValueError(f"factory must be a non-empty faiss factory string; got {factory!r}")
        else:
            kind = None
        #: The named kind, or None when built from a factory string.
        self.kind = kind
        self.factory = factory
        try:
            index = faiss.index_factory(self._dim, factory, faiss.METRIC_INNER_PRODUCT)
        except RuntimeError as exc:
            raise ValueError(
                f"faiss cannot build the factory string {factory!r}: "
                f"{str(exc).strip().splitlines()[-1]}"
            ) from None
        unit = _unit_rows(vectors)
        self._configure_training(
            faiss,
            index,
            check_seed(seed),
            check_positive_int(training_per_centroid, "training_per_centroid"),
        )
        if not index.is_trained:
            try:
                index.train(unit)
            except RuntimeError as exc:
                raise ValueError(
                    f"faiss could not train {factory!r} on {n} vectors: "
                    f"{str(exc).strip().splitlines()[-1]}"
                ) from None
        index.add(unit)
        params = faiss.ParameterSpace()
        if faiss.try_extract_index_ivf(index) is not None:
            params.set_index_parameter(index, "nprobe", check_positive_int(nprobe, "nprobe"))
        if "HNSW" in factory:
            params.set_index_parameter(
                index, "efSearch", check_positive_int(ef_search, "ef_search")
            )
        self._index = index

    @staticmethod
    def _configure_training(faiss, index, seed: int, per_centroid: int) -> None:
        """Seed faiss's k-means and cap its training sample; skip the polysemous training
        of product quantisers (a reordering of the codes for Hamming pre-filtering, which
        this adapter does not use and which takes minutes)."""
        ivf = faiss.try_extract_index_ivf(index)
        parameters = [] if ivf is None else [ivf.cp]
        coded = faiss.downcast_index(index if ivf is None else ivf)  # IndexPQ, IndexIVFPQ, ...
        if getattr(coded, "pq", None) is not None:
            parameters.append(coded.pq.cp)
        for cp in parameters:
            cp.seed = seed
            cp.max_points_per_centroid = per_centroid
            # faiss prints a warning on stderr below 39 vectors per centroid; the hard
            # minimum is checked by factory_string, and a small map trains on what it has
            cp.min_points_per_centroid = 1
        if getattr(coded, "do_polysemous_training", False):
            coded.do_polysemous_training = False

    @property
    def index(self):
        """The faiss index (for its own search parameters and tools)."""
        return self._index

    @property
    def n_stored_vectors(self) -> int:
        """Vectors in the index: M, or K * M for pooling."""
        return int(self._index.ntotal)

    @property
    def dot_products_per_query(self) -> int:
        """Vectors stored (an upper bound: an approximate index compares fewer)."""
        return self.n_stored_vectors

    @property
    def memory_bytes(self) -> int:
        """Bytes of the serialised index: codes or vectors, ids, centroids, graph links."""
        return int(_faiss().serialize_index(self._index).size)

    @property
    def code_bytes(self) -> int:
        """Bytes of one stored vector's code (float32 vector, PQ or SQ code), without
        ids, centroids or graph links."""
        faiss = _faiss()
        ivf = faiss.try_extract_index_ivf(self._index)
        if ivf is not None:
            return int(ivf.code_size)
        index = faiss.downcast_index(self._index)
        storage = getattr(index, "storage", None)  # HNSW keeps its vectors in a flat index
        return int((index if storage is None else storage).sa_code_size())

    @property
    def bytes_per_place(self) -> float:
        """:attr:`memory_bytes` / M."""
        return self.memory_bytes / self._n_places

    def rank(self, queries, k: int = 1) -> np.ndarray:
        """The k best places for each query, as :meth:`ReferenceMap.rank` returns them.

        Parameters
        ----------
        queries : array-like (Q, D), not necessarily normalised
        k : int, 1 <= k <= n_places

        Returns
        -------
        (Q, k) int64 array of distinct place indices, best first. Pooling asks the
        index for k * K vectors (more where vectors tie) and keeps each place's first
        (best) hit.

        Raises
        ------
        RuntimeError
            An approximate index found fewer than k distinct places for a query (too
            few vectors in the probed cells): raise ``nprobe`` or ``ef_search``.
        """
        return super().rank(queries, k)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        unit = _unit_rows(q)
        places = np.full((len(q), k), -1, dtype=np.int64)
        todo = np.arange(len(q))
        width = min(k * self._rows_per_place + 1, self.n_stored_vectors)
        while len(todo):
            scores, ids = self._index.search(unit[todo], width)
            done = self._select(
                scores, ids, k, places, todo, complete=width == self.n_stored_vectors
            )
            todo = todo[~done]
            width = min(2 * width, self.n_stored_vectors)
        found = (places >= 0).sum(axis=1)
        if np.any(found < k):
            worst = int(np.argmin(found))
            raise RuntimeError(
                f"the {self.factory} index found {int(found[worst])} of the k={k} places asked for "
                f"query {worst}: too few vectors in the searched part; raise nprobe or ef_search"
            )
        return places

    def _select(self, scores, ids, k, places, rows, complete) -> np.ndarray:
        """Fill ``places[rows]`` from faiss's results; return which rows are settled.

        A row is settled when its k-th place's score is above the last score faiss
        returned (no vector tied with it was left out), when faiss returned -1 (it found
        no more), or when every vector was returned.
        """
        order = np.lexsort((ids, -scores), axis=-1)  # by score, then the lower id (see Ties)
        ids = np.take_along_axis(ids, order, axis=1)
        scores = np.take_along_axis(scores, order, axis=1)
        per = self._rows_per_place
        done = np.ones(len(rows), dtype=bool)
        for j, (row_ids, row_scores) in enumerate(zip(ids, scores)):
            valid = row_ids >= 0
            row_places = np.where(valid, row_ids // per, -1)
            _, first = np.unique(row_places, return_index=True)
            first = np.sort(first[row_places[first] >= 0])[:k]
            places[rows[j], : len(first)] = row_places[first]
            exhausted = complete or not valid.all()
            done[j] = exhausted or (len(first) == k and row_scores[first[-1]] > row_scores[-1])
        return done

    def __repr__(self) -> str:
        return (
            f"IndexedMap(factory={self.factory!r}, n_places={self.n_places}, dim={self.dim}, "
            f"n_stored_vectors={self.n_stored_vectors})"
        )
