"""Hyperdimensional computing operations: bundling (HOPS), binding, permutation and
Gaussian random projection.

The names follow torchhd's functional API (``bundle``, ``bind``, ``permute``) for
the MAP (multiply-add-permute) family of vector symbolic architectures, on NumPy
arrays of real-valued descriptors.
"""

from __future__ import annotations

import operator

import numpy as np

from ._validation import (
    check_matrix,
    check_positive_int,
    check_reference_list,
    check_seed,
    scale_rows,
    zero_rows,
)

__all__ = [
    "random_hypervectors",
    "bundle",
    "PlaceSignatures",
    "bind",
    "permute",
    "gaussian_projection",
    "project",
    "normalize_rows",
]


def normalize_rows(x: np.ndarray, name: str = "x") -> np.ndarray:
    """Divide every vector along the last axis of ``x`` by its L2 norm, keeping the dtype.

    Unlike :func:`hopslite.l2_normalize` (a checked (N, D) matrix, float32 out), this
    takes an already checked float array of any rank, such as a (K, M, D) stack of
    reference sets, and returns the same shape and dtype.

    Parameters
    ----------
    x : float array (..., D)
    name : str
        Name of ``x`` in the error message.

    Returns
    -------
    array like ``x`` whose vectors have unit norm. Zero vectors raise ValueError.

    Examples
    --------
    >>> import numpy as np
    >>> normalize_rows(np.array([[3.0, 4.0], [0.0, 2.0]]))
    array([[0.6, 0.8],
           [0. , 1. ]])
    """
    zero = np.argwhere(zero_rows(x))  # exact: a norm can underflow to 0
    if zero.size:
        raise ValueError(
            f"{name} has all-zero rows; they cannot be L2-normalised "
            f"(the first at index {tuple(int(i) for i in zero[0])})"
        )
    x = scale_rows(x)  # exact; only rows whose norm would overflow or underflow
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


def _hypervectors(x, name: str) -> np.ndarray:
    """``x`` as a float32 array of real, finite numbers (any shape), or raise naming ``name``."""
    arr = np.asarray(x)
    if arr.dtype.kind not in "biuf":
        raise TypeError(f"{name} must hold real numbers; got dtype {arr.dtype}")
    with np.errstate(over="ignore"):
        out = arr.astype(np.float32)
    if not np.isfinite(out).all():
        why = "NaN or inf" if not np.isfinite(arr).all() else "values beyond the float32 range"
        raise ValueError(f"{name} holds {why}")
    return out


def _peak(x: np.ndarray) -> float:
    """Largest magnitude in ``x`` (two reductions, no temporary)."""
    return float(max(x.max(), -x.min())) if x.size else 0.0


def random_hypervectors(
    num: int, dim: int, *, kind: str = "gaussian", seed: int = 0
) -> np.ndarray:
    """Independent random hypervectors (torchhd: ``torchhd.random``).

    Parameters
    ----------
    num : int
        How many vectors.
    dim : int
        n, their dimension.
    kind : {"gaussian", "bipolar"}
        ``"gaussian"``: uniform random directions (normalised Gaussian vectors, unit
        norm). ``"bipolar"``: entries +-1 with equal probability (the MAP family).
    seed : int
        Seed of the NumPy generator. The Gaussian draws use the same stream as
        :func:`gaussian_projection` with the same seed: give the two different seeds
        when hypervectors must be independent of a projection.

    Returns
    -------
    (num, dim) float32 array.

    Examples
    --------
    >>> import numpy as np
    >>> x = random_hypervectors(2, 10_000, seed=0)
    >>> x.shape, bool(np.allclose(np.linalg.norm(x, axis=1), 1.0))
    ((2, 10000), True)
    >>> bool(abs(x[0] @ x[1]) < 0.05)  # quasi-orthogonal: |cos| ~ 1 / sqrt(n)
    True
    >>> sorted(set(random_hypervectors(1, 8, kind="bipolar").ravel().tolist()))
    [-1.0, 1.0]
    """
    num = check_positive_int(num, "num")
    dim = check_positive_int(dim, "dim")
    rng = np.random.default_rng(check_seed(seed))
    if kind == "gaussian":
        x = rng.standard_normal((num, dim), dtype=np.float32)
        return x / np.linalg.norm(x, axis=1, keepdims=True)
    if kind == "bipolar":
        return rng.choice(np.array([-1.0, 1.0], dtype=np.float32), size=(num, dim))
    raise ValueError(f"kind must be 'gaussian' or 'bipolar'; got {kind!r}")


class PlaceSignatures:
    """One signature per place, stackable one traverse at a time (HOPS, eq. 2).

    The signature of place i is the running element-wise sum of the descriptors of
    place i from every traverse added so far. Adding a traverse costs O(M * D) time
    and no extra memory: the traverse itself is not kept.

    Parameters
    ----------
    n_places : int
        M, the number of places.
    dim : int
        D, the descriptor dimension.
    normalize_inputs : bool
        L2-normalise every descriptor before adding it (the authors' code sums raw
        descriptors; most VPR networks already output unit vectors).

    Examples
    --------
    >>> sig = PlaceSignatures(n_places=3, dim=2)
    >>> sig.add([[1, 0], [0, 1], [1, 1]]).add([[1, 0], [0, 1], [1, 1]])
    PlaceSignatures(n_places=3, dim=2, n_traverses=2)
    >>> sig.signatures[2].tolist()
    [2.0, 2.0]
    """

    def __init__(self, n_places: int, dim: int, *, normalize_inputs: bool = False):
        self._sum = np.zeros(
            (check_positive_int(n_places, "n_places"), check_positive_int(dim, "dim")),
            dtype=np.float32,
        )
        self.normalize_inputs = bool(normalize_inputs)
        self._n_traverses = 0
        self._bound = 0.0  # upper bound on the magnitude of any entry of the sums

    @classmethod
    def from_sets(cls, reference_sets, *, normalize_inputs: bool = False) -> PlaceSignatures:
        """Stack K aligned reference sets (a sequence of K (M, D) arrays or (K, M, D))."""
        sets = check_reference_list(reference_sets)
        sig = cls(*sets[0].shape, normalize_inputs=normalize_inputs)
        for k, descriptors in enumerate(sets):
            sig._add_checked(descriptors, f"reference_sets[{k}]")
        return sig

    def add(self, descriptors) -> PlaceSignatures:
        """Stack one more traverse: ``descriptors`` (M, D), row i = place i. Returns self."""
        m, d = self._sum.shape
        x = check_matrix(descriptors, "descriptors", n_cols=d)
        if x.shape[0] != m:
            raise ValueError(f"descriptors has {x.shape[0]} rows; expected one per place ({m})")
        return self._add_checked(x, "descriptors")

    def _add_checked(self, x: np.ndarray, name: str) -> PlaceSignatures:
        if self.normalize_inputs:
            x = normalize_rows(x, name)
        bound = self._bound + _peak(x)
        limit = float(np.finfo(self._sum.dtype).max) / 2
        if bound <= limit:  # |a + b| <= |a| + |b|: no entry can overflow
            self._sum += x
        else:
            with np.errstate(over="ignore"):
                total = self._sum + x
            if not np.isfinite(total).all():
                raise ValueError(
                    f"adding {name} overflows the float32 signatures (entries up to "
                    f"{_peak(x):.3g} on sums up to {_peak(self._sum):.3g}); rescale the "
                    "descriptors (cosine matching ignores each row's scale)"
                )
            self._sum[...] = total
            bound = _peak(total)
        self._bound = bound
        self._n_traverses += 1
        return self

    @property
    def signatures(self) -> np.ndarray:
        """(M, D) float32 read-only view of the current sums (not normalised)."""
        view = self._sum.view()
        view.flags.writeable = False
        return view

    @property
    def n_traverses(self) -> int:
        """How many traverses have been stacked."""
        return self._n_traverses

    @property
    def n_places(self) -> int:
        return self._sum.shape[0]

    @property
    def dim(self) -> int:
        return self._sum.shape[1]

    def __repr__(self) -> str:
        return (
            f"PlaceSignatures(n_places={self.n_places}, dim={self.dim}, "
            f"n_traverses={self.n_traverses})"
        )


def bundle(reference_sets, normalize_inputs: bool = False) -> np.ndarray:
    """Fuse K aligned reference sets into one signature per place (HOPS, eq. 2).

    Parameters
    ----------
    reference_sets : sequence of K arrays (M, D), or an array (K, M, D)
        Descriptors of the same M places under K conditions; row i of every set is
        place i.
    normalize_inputs : bool
        L2-normalise every descriptor before summing (the authors' code sums raw
        descriptors; most VPR networks already output unit vectors).

    Returns
    -------
    (M, D) float32 array: the element-wise sum (not normalised; cosine matching
    does not need it).

    Examples
    --------
    >>> summer = [[1.0, 0.0], [0.0, 1.0]]
    >>> winter = [[0.5, 0.5], [0.0, 2.0]]
    >>> bundle([summer, winter])
    array([[1.5, 0.5],
           [0. , 3. ]], dtype=float32)
    """
    signatures = PlaceSignatures.from_sets(reference_sets, normalize_inputs=normalize_inputs)
    return signatures.signatures.copy()


def bind(a, b) -> np.ndarray:
    """Bind two hypervectors by element-wise multiplication (MAP binding).

    Parameters
    ----------
    a, b : array-like (..., D) of the same shape

    Returns
    -------
    float32 array of the same shape. For random bipolar vectors the result is
    quasi-orthogonal to both inputs, and ``bind(bind(a, b), b) == a``. Non-finite
    inputs and a product beyond float32 raise ValueError.

    Examples
    --------
    >>> a, b = [1.0, -1.0, 1.0], [-1.0, -1.0, 1.0]
    >>> bind(a, b)
    array([-1.,  1.,  1.], dtype=float32)
    >>> bind(bind(a, b), b)  # bipolar binding is its own inverse
    array([ 1., -1.,  1.], dtype=float32)
    """
    a, b = _hypervectors(a, "a"), _hypervectors(b, "b")
    if a.shape != b.shape:
        raise ValueError(f"bind needs arrays of one shape; got {a.shape} and {b.shape}")
    with np.errstate(over="ignore"):
        out = a * b
    if not np.isfinite(out).all():
        raise ValueError(
            f"bind overflows float32 (entries of a up to {_peak(a):.3g}, of b up to {_peak(b):.3g}); "
            "rescale the inputs"
        )
    return out


def permute(x, shifts: int = 1) -> np.ndarray:
    """Cyclically shift the last axis of ``x`` by ``shifts`` positions (MAP permute).

    Parameters
    ----------
    x : array-like (..., D)
    shifts : int
        Positions to roll (an integer; a float such as 1.7 is refused, not truncated);
        ``permute(permute(x, s), -s) == x``.

    Returns
    -------
    float32 array of the same shape, quasi-orthogonal to ``x`` for random ``x``.

    Examples
    --------
    >>> permute([1, 2, 3, 4])
    array([4., 1., 2., 3.], dtype=float32)
    >>> permute(permute([1, 2, 3, 4], 3), -3)
    array([1., 2., 3., 4.], dtype=float32)
    """
    try:  # ints, NumPy integers and 0-d integer arrays; not floats such as 1.7
        count = None if isinstance(shifts, (bool, np.bool_)) else operator.index(shifts)
    except TypeError:
        count = None
    if count is None:
        raise TypeError(f"shifts must be an integer number of positions; got {shifts!r}")
    return np.roll(_hypervectors(x, "x"), count, axis=-1)


def gaussian_projection(dim_in: int, dim_out: int, seed: int = 0) -> np.ndarray:
    """A Gaussian random projection matrix G (paper eq. 3).

    Parameters
    ----------
    dim_in : int
        n, the descriptor dimension.
    dim_out : int
        o, the projected dimension (usually o << n, but any o >= 1 is allowed).
    seed : int
        Seed of the NumPy generator that draws the entries (the same stream as
        :func:`random_hypervectors` with that seed: use different seeds for the two).

    Returns
    -------
    (dim_out, dim_in) float32 array with entries drawn from N(0, 1/dim_in), as in
    the paper. (scikit-learn's ``GaussianRandomProjection`` draws N(0, 1/dim_out),
    which only rescales every projected vector and leaves cosines unchanged.)

    Examples
    --------
    >>> g = gaussian_projection(4096, 512, seed=1)
    >>> g.shape, g.dtype
    ((512, 4096), dtype('float32'))
    >>> round(float(g.var() * 4096), 1)  # entries ~ N(0, 1 / dim_in)
    1.0
    """
    dim_in = check_positive_int(dim_in, "dim_in")
    dim_out = check_positive_int(dim_out, "dim_out")
    rng = np.random.default_rng(check_seed(seed))
    g = rng.standard_normal((dim_out, dim_in), dtype=np.float32)
    g *= np.float32(1.0 / np.sqrt(dim_in))
    return g


def project(descriptors, matrix) -> np.ndarray:
    """Project descriptors with a projection matrix: x_hat = G x for every row x.

    Parameters
    ----------
    descriptors : array-like (N, n)
    matrix : array-like (o, n), e.g. from ``gaussian_projection(n, o)``

    Returns
    -------
    (N, o) float32 array.

    Raises
    ------
    ValueError
        Bad shapes or values, or a projected value beyond the float32 range. Rows of
        extreme magnitude are projected after an exact power-of-two rescaling, so no
        intermediate sum overflows when the result itself is representable.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.random.default_rng(0).standard_normal((3, 64))
    >>> project(x, gaussian_projection(64, 16)).shape
    (3, 16)
    """
    g = check_matrix(matrix, "matrix")
    x = check_matrix(descriptors, "descriptors")
    if x.shape[1] != g.shape[1]:
        raise ValueError(
            f"descriptors have {x.shape[1]} dimensions but matrix expects {g.shape[1]} "
            f"(matrix has shape {g.shape}: (dim_out, dim_in))"
        )
    g_scaled = scale_rows(g)
    x_scaled = scale_rows(x)
    if g_scaled is g and x_scaled is x:
        return x @ g.T
    # Undo the power-of-two scales on the result, in float64 to check the range.
    g_exp = _row_exponents(g, g_scaled)
    x_exp = _row_exponents(x, x_scaled)
    with np.errstate(over="ignore", under="ignore"):
        y = np.ldexp((x_scaled @ g_scaled.T).astype(np.float64), x_exp[:, None] + g_exp[None, :])
        out = y.astype(np.float32)
    if not np.isfinite(out).all():
        raise ValueError(
            f"projecting descriptors (values up to {_peak(x):.3g}) with matrix (values up to "
            f"{_peak(g):.3g}) gives values beyond the float32 range; rescale the descriptors"
        )
    return out


def _row_exponents(x: np.ndarray, scaled: np.ndarray) -> np.ndarray:
    """The power of two e per row with ``x = scaled * 2**e`` (0 for untouched rows)."""
    if scaled is x:
        return np.zeros(x.shape[0], dtype=np.int64)
    px = np.maximum(x.max(axis=1), -x.min(axis=1)).astype(np.float64)
    ps = np.maximum(scaled.max(axis=1), -scaled.min(axis=1)).astype(np.float64)
    e = np.zeros(x.shape[0], dtype=np.int64)
    ok = (px > 0) & (ps > 0)
    e[ok] = np.frexp(px[ok])[1] - np.frexp(ps[ok])[1]
    return e
