"""Variants of HOPS beyond the paper: weighting, centring, forgetting, quantisation,
binary signatures and the superposition of several maps.

Everything here is a small change to the bundle of :func:`hopslite.hdc.bundle`:

- **weights**: ``weighted_bundle`` (``sum_k w_k r_i^k``), with two label-free or
  reference-only rules to choose ``w`` (``reference_quality``, ``consensus_weights``);
- **centring**: ``center_sets`` subtracts each reference set's mean descriptor;
- **forgetting**: ``decayed_bundle`` and ``ForgettingSignatures``, the running
  signature ``S <- decay * S + x``;
- **compression**: ``quantize_int8`` / ``dequantize_int8`` (one byte per dimension),
  ``binarize`` (one sign bit per dimension, packed with ``np.packbits``),
  ``hamming_distance`` / ``hamming_similarity`` / ``hamming_top_k`` (popcount of the
  XOR), ``majority_bundle`` (the classic binary HDC bundle) and the ``BinaryHOPS`` map;
- **several maps in one**: ``superpose_maps`` sums the place signatures of several
  datasets row by row, optionally bound to a random key per dataset first.
"""

from __future__ import annotations

import numpy as np

from .._validation import (
    check_matrix,
    check_positive_int,
    check_real,
    check_reference_sets,
    check_seed,
)
from ..hdc import PlaceSignatures, bind, bundle, normalize_rows
from ..maps import ReferenceMap
from ..similarity import DEFAULT_BLOCK_BYTES, blocked_top_k
from .tables import multi_reference_table

__all__ = [
    "weighted_bundle",
    "reference_quality",
    "consensus_weights",
    "center_sets",
    "decayed_bundle",
    "ForgettingSignatures",
    "quantize_int8",
    "dequantize_int8",
    "binarize",
    "hamming_distance",
    "hamming_similarity",
    "hamming_top_k",
    "majority_bundle",
    "BinaryHOPS",
    "superpose_maps",
]


# -- weights, centring, forgetting -------------------------------------------------------
def _check_weights(weights, n_sets: int, name: str = "weights") -> np.ndarray:
    w = np.asarray(weights, dtype=np.float64)
    if w.ndim != 1 or w.shape[0] != n_sets:
        raise ValueError(
            f"{name} must be 1-D with one entry per reference set ({n_sets}); got shape {w.shape}"
        )
    if not np.all(np.isfinite(w)):
        raise ValueError(f"{name} must be finite; got {w.tolist()}")
    if np.any(w < 0):
        raise ValueError(f"{name} must be >= 0; got {w.tolist()}")
    if not np.any(w > 0):
        raise ValueError(f"{name} are all zero: the bundle would be empty")
    return w


def weighted_bundle(reference_sets, weights, *, normalize_inputs: bool = False) -> np.ndarray:
    """Weighted HOPS bundle: ``sum_k weights[k] * r_i^k`` for every place i.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
    weights : array-like (K,) of float >= 0, not all zero
        Weight of each reference set. Equal weights give the plain bundle (up to a
        scale, which cosine matching ignores).
    normalize_inputs : bool
        L2-normalise every descriptor before weighting.

    Returns
    -------
    (M, D) float32 array.
    """
    sets = check_reference_sets(reference_sets)
    w = _check_weights(weights, sets.shape[0])
    if normalize_inputs:
        sets = normalize_rows(sets, "reference_sets")
    return bundle(sets * w.astype(np.float32)[:, None, None])


def reference_quality(reference_sets, tolerance: int = 0) -> np.ndarray:
    """How well each reference set stands for the others: mean single-reference Recall@1.

    Set k is used as a single reference map and the other K - 1 sets as queries (row
    i is place i in every set); the result is the mean Recall@1 over those K - 1
    query sets (the single-reference rows of :func:`hopslite.experiments.tables.multi_reference_table`). Only the reference sets are used, never the test queries, so the
    numbers can weight a bundle (``weighted_bundle``) without touching the test data.

    Parameters
    ----------
    reference_sets : sequence of K >= 2 arrays (M, D), or an array (K, M, D)
    tolerance : int
        Frames of slack, as in :func:`hopslite.metrics.recall_at_n`.

    Returns
    -------
    (K,) float64 array of fractions in [0, 1].
    """
    sets = check_reference_sets(reference_sets, min_sets=2)
    names = [f"set {k}" for k in range(sets.shape[0])]
    table = multi_reference_table(dict(zip(names, sets)), tolerance, methods=("single",))
    return table.recall.loc[names, names].mean(axis=1, skipna=True).to_numpy() / 100.0


def consensus_weights(reference_sets) -> np.ndarray:
    """Inverse-variance weights: 1 / mean squared distance of a set to the place means.

    Every descriptor is L2-normalised; for every place the mean over the K sets is
    formed, and set k's variance is the mean over places of ``|r_i^k - mean_i|^2``.
    A set unlike the others (night among daytime sets) gets a small weight. Uses no
    labels beyond the alignment of the reference sets.

    Parameters
    ----------
    reference_sets : sequence of K >= 2 arrays (M, D), or an array (K, M, D)

    Returns
    -------
    (K,) float64 array of weights, normalised to sum to K.
    """
    sets = check_reference_sets(reference_sets, min_sets=2)
    unit = normalize_rows(sets, "reference_sets")
    var = ((unit - unit.mean(axis=0)) ** 2).sum(axis=2).mean(axis=1).astype(np.float64)
    if np.any(var == 0):
        return np.ones(sets.shape[0])
    w = 1.0 / var
    return w * (len(w) / w.sum())


def center_sets(reference_sets) -> tuple[np.ndarray, np.ndarray]:
    """Subtract from every reference set its own mean descriptor (over places).

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)

    Returns
    -------
    centred : (K, M, D) float32 array, ``r_i^k - mean_j r_j^k``
    means : (K, D) float32 array, the subtracted means. Centre a query with
        ``means.mean(axis=0)`` (known when the map is built), not with statistics
        of the queries.
    """
    sets = check_reference_sets(reference_sets)
    means = sets.mean(axis=1)
    return sets - means[:, None, :], means


def decayed_bundle(reference_sets, decay: float, *, normalize_inputs: bool = False) -> np.ndarray:
    """HOPS with exponential forgetting: ``sum_k decay**(K-1-k) r_i^k``.

    The sets are in the order they were recorded, the last the most recent; this is
    the result of the running update ``S <- decay * S + x`` over the sequence
    (:class:`ForgettingSignatures`). ``decay = 1`` is plain HOPS; ``decay = 0`` keeps
    only the most recent set.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D), oldest first
    decay : float in [0, 1]
    normalize_inputs : bool
        L2-normalise every descriptor before weighting.

    Returns
    -------
    (M, D) float32 array.
    """
    decay = check_real(decay, "decay", low=0, high=1)
    sets = check_reference_sets(reference_sets)
    powers = np.arange(sets.shape[0] - 1, -1, -1)
    return weighted_bundle(sets, decay**powers, normalize_inputs=normalize_inputs)


class ForgettingSignatures(PlaceSignatures):
    """Running place signatures with forgetting: ``S <- decay * S + x`` per traverse.

    A :class:`~hopslite.hdc.PlaceSignatures` whose old traverses fade by ``decay``
    every time a new one is added; ``decay = 1`` is the plain running sum.

    Parameters
    ----------
    n_places, dim : int
        M and D.
    decay : float in [0, 1]
    normalize_inputs : bool
        L2-normalise every descriptor before adding it.

    Examples
    --------
    >>> sig = ForgettingSignatures(1, 2, decay=0.5)
    >>> sig.add([[4, 0]]).add([[0, 2]]).signatures.tolist()
    [[2.0, 2.0]]
    """

    def __init__(self, n_places: int, dim: int, *, decay: float, normalize_inputs: bool = False):
        super().__init__(n_places, dim, normalize_inputs=normalize_inputs)
        self.decay = check_real(decay, "decay", low=0, high=1)

    @classmethod
    def from_sets(cls, reference_sets, *, decay: float, normalize_inputs: bool = False):
        """Stack K aligned reference sets, oldest first."""
        sets = check_reference_sets(reference_sets)
        sig = cls(sets.shape[1], sets.shape[2], decay=decay, normalize_inputs=normalize_inputs)
        for k, descriptors in enumerate(sets):
            sig._add_checked(descriptors, f"reference_sets[{k}]")
        return sig

    def _add_checked(self, x: np.ndarray, name: str) -> ForgettingSignatures:
        self._sum *= np.float32(self.decay)
        return super()._add_checked(x, name)

    def __repr__(self) -> str:
        return super().__repr__()[:-1] + f", decay={self.decay})"


# -- int8 quantisation --------------------------------------------------------------------
def quantize_int8(x, scale=None) -> tuple[np.ndarray, np.ndarray]:
    """Symmetric per-dimension int8 quantisation: ``codes = round(x / scale)``.

    Parameters
    ----------
    x : array-like (N, D)
    scale : array-like (D,), optional
        Step of every dimension. Default: ``max_n |x[n, d]| / 127`` (1 for an
        all-zero column), calibrated on ``x`` itself.

    Returns
    -------
    codes : (N, D) int8 array in [-127, 127]
    scale : (D,) float32 array; ``codes * scale`` approximates ``x``
        (:func:`dequantize_int8`), with an error of at most ``scale / 2`` inside the
        calibrated range.
    """
    x = check_matrix(x, "x")
    if scale is None:
        scale = np.abs(x).max(axis=0) / 127.0
        scale[scale == 0] = 1.0
    else:
        scale = np.asarray(scale, dtype=np.float32)
        if scale.shape != (x.shape[1],) or not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ValueError(
                f"scale must be ({x.shape[1]},) positive and finite; got shape {scale.shape}"
            )
    codes = np.clip(np.rint(x / scale), -127, 127).astype(np.int8)
    return codes, scale.astype(np.float32)


def dequantize_int8(codes, scale) -> np.ndarray:
    """``codes * scale``: (N, D) int8 codes and (D,) steps back to (N, D) float32."""
    codes = np.asarray(codes)
    if codes.ndim != 2 or codes.dtype != np.int8:
        raise ValueError(f"codes must be a 2-D int8 array; got {codes.ndim}-D {codes.dtype}")
    scale = np.asarray(scale, dtype=np.float32)
    if scale.shape != (codes.shape[1],):
        raise ValueError(f"scale has shape {scale.shape}; expected ({codes.shape[1]},)")
    return codes.astype(np.float32) * scale


# -- binary signatures --------------------------------------------------------------------
#: Number of set bits of every byte value, for the lookup-table popcount.
_POPCOUNT_LUT = np.array([bin(v).count("1") for v in range(256)], dtype=np.uint8)


def binarize(x) -> np.ndarray:
    """Sign bits of every descriptor, packed 8 per byte (``np.packbits``).

    Bit d of row n is 1 when ``x[n, d] > 0`` and 0 otherwise; rows are padded with
    zero bits to a whole number of bytes, which leaves Hamming distances unchanged.

    Parameters
    ----------
    x : array-like (N, D)

    Returns
    -------
    (N, ceil(D / 8)) uint8 array: D bits per row, D / 8 bytes (32x less than float32).
    """
    x = check_matrix(x, "x")
    return np.packbits(x > 0, axis=1)


def _check_packed(x, name: str) -> np.ndarray:
    arr = np.asarray(x)
    if arr.ndim != 2 or arr.dtype != np.uint8 or arr.shape[1] == 0:
        raise ValueError(
            f"{name} must be a 2-D uint8 array of packed bits (from binarize); got "
            f"{arr.ndim}-D {arr.dtype} of shape {arr.shape}"
        )
    return np.ascontiguousarray(arr)


def _as_words(packed: np.ndarray) -> np.ndarray:
    """View packed bytes as uint64 words (zero-padded to a multiple of 8 bytes)."""
    pad = (-packed.shape[1]) % 8
    if pad:
        packed = np.pad(packed, ((0, 0), (0, pad)))
    return np.ascontiguousarray(packed).view(np.uint64)


def _popcount_xor(a: np.ndarray, b: np.ndarray, lut: bool) -> np.ndarray:
    """(Na, Nb) int32 Hamming distances between rows of packed arrays ``a``, ``b``."""
    if lut:
        return _POPCOUNT_LUT[a[:, None, :] ^ b[None, :, :]].sum(axis=2, dtype=np.int32)
    x = _as_words(a)[:, None, :] ^ _as_words(b)[None, :, :]
    return np.bitwise_count(x).sum(axis=2, dtype=np.int32)


def _check_pair(a, b) -> tuple[np.ndarray, np.ndarray]:
    a = _check_packed(a, "a")
    b = _check_packed(b, "b")
    if a.shape[1] != b.shape[1]:
        raise ValueError(f"a has {a.shape[1]} bytes per row but b has {b.shape[1]}")
    return a, b


def hamming_distance(a, b, *, lookup_table: bool = False) -> np.ndarray:
    """Hamming distance between every row of ``a`` and every row of ``b``.

    The distance is the popcount (number of set bits) of ``a XOR b``. By default it
    is counted on 64-bit words with ``np.bitwise_count`` (NumPy >= 2.0); with
    ``lookup_table=True`` (or on older NumPy) a 256-entry table of the popcount of
    every byte value is indexed by the XOR-ed bytes and summed.

    Parameters
    ----------
    a : (Na, B) uint8 packed bits, from :func:`binarize`
    b : (Nb, B) uint8 packed bits

    Returns
    -------
    (Na, Nb) int32 array of distances in [0, 8 B].
    """
    a, b = _check_pair(a, b)
    return _popcount_xor(a, b, lookup_table or not hasattr(np, "bitwise_count"))


def hamming_similarity(a, b, dim: int) -> np.ndarray:
    """Cosine of the +-1 vectors that the bits stand for: ``1 - 2 H / dim``.

    With bit 1 read as +1 and bit 0 as -1, two D-bit vectors at Hamming distance H
    agree on D - H entries, so their dot product is D - 2H and their cosine
    ``1 - 2 H / D``; it ranks exactly as ``-H``.

    Parameters
    ----------
    a : (Na, B) uint8, b : (Nb, B) uint8 packed bits
    dim : int
        D, the number of meaningful bits per row (8 (B - 1) < D <= 8 B).

    Returns
    -------
    (Na, Nb) float32 array in [-1, 1].
    """
    a, b = _check_pair(a, b)
    dim = check_positive_int(dim, "dim", maximum=8 * a.shape[1])
    if dim <= 8 * (a.shape[1] - 1):
        raise ValueError(f"dim = {dim} does not match {a.shape[1]} bytes per row")
    return (1.0 - 2.0 * hamming_distance(a, b) / dim).astype(np.float32)


def hamming_top_k(queries, references, k: int = 1, *, block_bytes: int = DEFAULT_BLOCK_BYTES):
    """The k references at the smallest Hamming distance from each query, best first.

    Computed in blocks of queries (no Q x M array beyond ``block_bytes``) by a matrix
    product of the bits as signs +-1: the dot product of two sign rows is
    ``8 B - 2 * Hamming``, exact in float32 (the references are unpacked once, as an
    (M, 8 B) float32 array). Ties go to the lower reference index, as everywhere in
    hopslite.

    Parameters
    ----------
    queries : (Q, B) uint8 packed bits
    references : (M, B) uint8 packed bits
    k : int, 1 <= k <= M

    Returns
    -------
    indices : (Q, k) int64 reference rows
    distances : (Q, k) int32 Hamming distances
    """
    q, r = _check_pair(queries, references)
    k = check_positive_int(k, "k", maximum=r.shape[0])
    n_bits = 8 * r.shape[1]
    if n_bits > 2**24:  # beyond the integers float32 holds exactly: count the bits
        use_lut = not hasattr(np, "bitwise_count")
        idx, neg = blocked_top_k(
            q.shape[0],
            r.shape[0],
            lambda rows: -_popcount_xor(q[rows], r, use_lut),
            k,
            block_bytes=block_bytes,
            itemsize=8 * (r.shape[1] // 8 + 1),
            dtype=np.int32,
        )
        return idx, -neg
    # The same distances from one matrix product: with bits as signs +-1, the dot product
    # of two rows is n_bits - 2 * Hamming, an integer float32 computes exactly.
    r_signs = _signs(r)

    def score(rows: slice) -> np.ndarray:
        dots = _signs(q[rows]) @ r_signs.T
        return -((n_bits - dots) * 0.5).astype(np.int32)

    idx, neg = blocked_top_k(
        q.shape[0], r.shape[0], score, k, block_bytes=block_bytes, itemsize=8, dtype=np.int32
    )
    return idx, -neg


def _signs(packed: np.ndarray) -> np.ndarray:
    """(N, 8 B) float32 array of +1 (bit set) and -1 (bit clear) from packed bits (N, B)."""
    signs = np.unpackbits(packed, axis=1).astype(np.float32)
    signs *= 2
    signs -= 1
    return signs


def majority_bundle(reference_sets, *, seed: int = 0) -> np.ndarray:
    """Classic binary HDC bundle: binarise each set, then a bit-wise majority vote.

    Bit d of place i is 1 when more than half of the K sign bits ``r_i^k[d] > 0`` are
    1. With K even, ties (exactly K / 2 ones) are broken by a random bit drawn with
    ``seed`` (one bit per place and dimension), as usual in binary HDC.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
    seed : int

    Returns
    -------
    (M, ceil(D / 8)) uint8 packed bits.
    """
    sets = check_reference_sets(reference_sets)
    n_sets = sets.shape[0]
    ones = (sets > 0).sum(axis=0)
    bits = 2 * ones > n_sets
    ties = 2 * ones == n_sets
    if np.any(ties):
        coin = np.random.default_rng(check_seed(seed)).random(bits.shape) < 0.5
        bits = np.where(ties, coin, bits)
    return np.packbits(bits, axis=1)


class BinaryHOPS(ReferenceMap):
    """HOPS with 1-bit signatures matched by Hamming distance.

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
        K = 1 gives a binary single-reference map.
    bundling : {"sum", "majority"}
        ``"sum"``: bundle the real descriptors (HOPS), then keep the sign bits.
        ``"majority"``: keep the sign bits of each set, then a majority vote
        (:func:`majority_bundle`). Identical when K = 1; otherwise they differ where
        the signs disagree (the sum follows the larger magnitudes, the vote the count).
    seed : int
        Tie-breaking seed of the majority vote.

    Notes
    -----
    ``memory_bytes`` counts the packed bits: M * ceil(D / 8) bytes. Queries are
    binarised with :func:`binarize` and ranked with :func:`hamming_top_k`.
    """

    def __init__(self, reference_sets, *, bundling: str = "sum", seed: int = 0):
        sets = check_reference_sets(reference_sets)
        if bundling == "sum":
            self._codes = binarize(bundle(sets))
        elif bundling == "majority":
            self._codes = majority_bundle(sets, seed=seed)
        else:
            raise ValueError(f"bundling must be 'sum' or 'majority'; got {bundling!r}")
        self.bundling = bundling
        super().__init__(sets.shape[1], sets.shape[2])

    @property
    def codes(self) -> np.ndarray:
        """(M, ceil(D / 8)) uint8 packed signature bits."""
        return self._codes

    @property
    def memory_bytes(self) -> int:
        """Bytes of the packed bits."""
        return int(self._codes.nbytes)

    def _check_rank_args(self, queries, k):
        q = check_matrix(queries, "queries")
        if q.shape[1] != self._dim:
            raise ValueError(
                f"queries have {q.shape[1]} dimensions but the map's references have {self._dim}"
            )
        return q, check_positive_int(k, "k", maximum=self._n_places)

    def _rank(self, q: np.ndarray, k: int) -> np.ndarray:
        return hamming_top_k(binarize(q), self._codes, k)[0]


# -- several maps in one ------------------------------------------------------------------
def superpose_maps(signatures, keys=None, *, normalize: bool = True) -> np.ndarray:
    """Superpose the place signatures of W maps row by row: ``S_i = sum_w S_w,i``.

    Row i of the result holds place i of every map. With ``keys`` each map is first
    bound to its own random key hypervector, ``S_i = sum_w key_w * S_w,i``
    (:func:`hopslite.hdc.bind`); a query of map w is then unbound with the same key
    (``key_w * q``, binding is its own inverse for +-1 keys) before matching.

    Parameters
    ----------
    signatures : sequence of W arrays (M, D)
        Place signatures of each map (e.g. HOPS bundles), the same M and D.
    keys : array-like (W, D), optional
        One key per map, e.g. ``random_hypervectors(W, D, kind="bipolar")``.
    normalize : bool
        L2-normalise every row of every map first, so that each map weighs the same
        whatever its number of fused reference sets.

    Returns
    -------
    (M, D) float32 array.
    """
    sets = check_reference_sets(signatures, "signatures")
    if normalize:
        sets = normalize_rows(sets, "signatures")
    if keys is not None:
        k = check_matrix(keys, "keys", n_cols=sets.shape[2])
        if k.shape[0] != sets.shape[0]:
            raise ValueError(f"keys has {k.shape[0]} rows; expected one per map ({sets.shape[0]})")
        sets = bind(sets, np.broadcast_to(k[:, None, :], sets.shape))
    return bundle(sets)
