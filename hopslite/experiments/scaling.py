"""Why HOPS scales: a descriptor model to simulate, timings to measure, costs to extrapolate.

- :func:`sample_descriptor_model` draws references and queries from the generative
  model of the scaling chapter (place signal + condition shift + noise), and
  :func:`simulated_recall_at_1` ranks them with the book's maps, to check the
  closed forms of :mod:`hopslite.experiments.theory`;
- :func:`time_maps` times the query of each map on random data as K and M grow, and
  :func:`scaling_exponent` fits the log-log slope of the result;
- :func:`measure_matmul_rate` measures the float32 matrix-multiply (batched queries)
  and matrix-vector (one query) rates of this machine;
- :func:`memory_bytes`, :func:`query_flops` and :func:`extrapolate` put the cost of
  each method at city and planet scale on paper;
- :func:`paper_hops_gains` reads, from the paper's Tables 1-3, HOPS's mean gain over
  the best single reference per descriptor and dataset, beside that baseline.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .. import maps
from .._optional import optional_import
from .._validation import check_matrix, check_positive_int, check_real, check_seed
from ..maps import (
    DistanceMatrixAggregation,
    build_map,
    memory_bytes,
    method_key,
    vectors_per_place,
)
from ..metrics import recall_at_n
from ..similarity import cosine_similarity

if TYPE_CHECKING:  # annotations only; pandas is imported when a table is made
    import pandas as pd

__all__ = [
    "METHODS",
    "noise_scales",
    "sample_regime_model",
    "sample_descriptor_model",
    "simulated_recall_at_1",
    "empirical_snr",
    "time_maps",
    "scaling_exponent",
    "measure_matmul_rate",
    "vectors_per_place",
    "memory_bytes",
    "query_flops",
    "extrapolate",
    "paper_hops_gains",
]

#: The maps compared, by their keys in :data:`hopslite.maps.METHOD_LABELS`: a function
#: of the (K, M, D) sets (:func:`hopslite.maps.build_map`; ``"single"`` uses set 0).
METHODS = {m: functools.partial(build_map, m) for m in ("single", "hops", "pooling", "dmat mean")}


def _check_methods(methods) -> list[str]:
    if isinstance(methods, str):
        methods = [methods]
    methods = list(methods)
    if not methods:
        raise ValueError(f"methods is empty; choose from {list(METHODS)}")
    for m in methods:
        if m not in METHODS:
            raise ValueError(f"unknown method {m!r}; choose from {list(METHODS)}")
    return methods


def noise_scales(n_sets: int, noise_spread: float) -> np.ndarray:
    """Relative noise scales w_k of K reference sets (sigma_k = sigma_noise * w_k).

    ``log w_k`` is evenly spaced over ``[-noise_spread, +noise_spread]`` (set 0 the
    least noisy), then w is rescaled so that ``mean(w_k^2) = 1``: the total noise
    energy of the K sets stays that of the base model.

    Returns
    -------
    (K,) float64 array; all ones when ``noise_spread = 0`` or K = 1.
    """
    k = check_positive_int(n_sets, "n_sets")
    spread = check_real(noise_spread, "noise_spread", low=0)
    w = np.exp(np.linspace(-spread, spread, k)) if k > 1 else np.ones(1)
    return w / np.sqrt(np.mean(w**2))


def sample_regime_model(
    n_places: int,
    n_sets: int,
    dim: int,
    *,
    sigma_place: float = 1.0,
    sigma_shift: float = 0.0,
    sigma_noise: float = 1.0,
    query_shift: bool = True,
    duplicate: float = 0.0,
    n_duplicates: int = 2,
    difficulty: float = 0.0,
    rho: float = 0.0,
    d_eff: int | None = None,
    noise_spread: float = 0.0,
    query_rho: float = 0.0,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Draw K reference sets and one query set from the extended descriptor model.

    Place i under reference condition k is

    ``x_ik = a_i p_i + s_k + sigma_k e_ik``,

    every part with per-coordinate variance sigma^2 / n, in float32. With every factor
    at its neutral value this is the descriptor model of the scaling chapter
    (:func:`sample_descriptor_model` calls this function); the regimes chapter varies
    the factors (:mod:`hopslite.experiments.chapters.hops_regimes`).
    The factors:

    - ``d_eff``: ``p_i`` lives in the first d_eff coordinates, with variance
      ``sigma_place^2 / d_eff`` there (same energy, fewer dimensions);
    - ``difficulty`` h: ``a_i = exp(h z_i - h^2)``, z_i ~ N(0, 1), so E[a_i^2] = 1;
      a hard place is hard under every condition and for the query too;
    - ``rho``: ``e_ik = sqrt(rho) c_i + sqrt(1 - rho) u_ik`` with c_i common to all K
      reference sets (the query's noise stays independent);
    - ``duplicate`` delta: the first ``n_duplicates`` sets also share
      ``sqrt(delta) g_i`` of their ``u_ik`` (``sqrt(1 - delta)`` stays their own):
      near-duplicate traverses;
    - ``noise_spread``: ``sigma_k = sigma_noise w_k`` with w from :func:`noise_scales`
      (set 0 the cleanest, mean w^2 = 1);
    - ``query_rho``: the query's noise is ``sqrt(query_rho) e_i0 + sqrt(1 - query_rho)
      u_iq``: the query condition resembles reference condition 0.

    Parameters
    ----------
    n_places, n_sets, dim : int
        M, K and n.
    sigma_place, sigma_shift, sigma_noise : float >= 0
    query_shift : bool
        Give the query condition its own shift s_q (True), or none (False).
    duplicate, rho, query_rho : float in [0, 1]
    n_duplicates : int in [2, K] when ``duplicate > 0``
    difficulty, noise_spread : float >= 0
    d_eff : int in [1, n], optional
    seed : int

    Returns
    -------
    references : (K, M, n) float32 array; ``references[k, i]`` is place i under k.
    queries : (M, n) float32 array; row i is place i.
    """
    m = check_positive_int(n_places, "n_places")
    k = check_positive_int(n_sets, "n_sets")
    n = check_positive_int(dim, "dim")
    delta = check_real(duplicate, "duplicate", low=0, high=1)
    rho = check_real(rho, "rho", low=0, high=1)
    query_rho = check_real(query_rho, "query_rho", low=0, high=1)
    h = check_real(difficulty, "difficulty", low=0)
    w = noise_scales(k, noise_spread)
    if delta > 0:
        n_dup = check_positive_int(n_duplicates, "n_duplicates", maximum=k)
        if n_dup < 2:
            raise ValueError(f"n_duplicates must be >= 2 when duplicate > 0; got {n_dup}")
    d_eff = n if d_eff is None else check_positive_int(d_eff, "d_eff", maximum=n)
    sp = check_real(sigma_place, "sigma_place", low=0)
    ss = check_real(sigma_shift, "sigma_shift", low=0)
    se = check_real(sigma_noise, "sigma_noise", low=0)
    rng = np.random.default_rng(check_seed(seed))
    scale = np.float32(1 / np.sqrt(n))

    def gauss(shape, sigma):
        return rng.standard_normal(shape, dtype=np.float32) * np.float32(sigma) * scale

    places = gauss((m, n), sp)
    shifts = gauss((k + 1, 1, n), ss)
    noise = gauss((k, m, n), se)
    query_noise = gauss((m, n), se)
    # the factors' own draws come after, so that neutral factors leave the base arrays;
    # each is drawn only when a factor needs it or a later draw (same stream order)
    common = gauss((m, n), se) if rho > 0 or delta > 0 or h > 0 else None
    group = gauss((m, n), se) if delta > 0 or h > 0 else None
    z = rng.standard_normal(m) if h > 0 else None
    if d_eff < n:
        places[:, d_eff:] = 0
        places *= np.float32(np.sqrt(n / d_eff))
    if h > 0:
        places *= np.exp(h * z - h * h).astype(np.float32)[:, None]
    if delta > 0:
        noise[:n_dup] = (
            np.float32(np.sqrt(delta)) * group + np.float32(np.sqrt(1 - delta)) * noise[:n_dup]
        )
    if rho > 0:
        noise = np.float32(np.sqrt(rho)) * common + np.float32(np.sqrt(1 - rho)) * noise
    if np.any(w != 1):
        noise *= w.astype(np.float32)[:, None, None]
    if query_rho > 0:
        query_noise = (
            np.float32(np.sqrt(query_rho)) * noise[0] / np.float32(w[0])
            + np.float32(np.sqrt(1 - query_rho)) * query_noise
        )
    references = places[None] + shifts[:k] + noise
    queries = places + query_noise
    if query_shift:
        queries += shifts[k]
    return references, queries


# -- one query set against K references -------------------------------------------------


def sample_descriptor_model(
    n_places: int,
    n_sets: int,
    dim: int,
    *,
    sigma_place: float = 1.0,
    sigma_shift: float = 0.0,
    sigma_noise: float = 1.0,
    query_shift: bool = True,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Draw K reference sets and one query set from the descriptor model.

    Place i under condition k is ``x_ik = p_i + s_k + e_ik`` with independent
    ``p_i ~ N(0, sigma_place^2 / n I)`` (the place), ``s_k ~ N(0, sigma_shift^2 / n I)``
    (the condition, shared by all places) and ``e_ik ~ N(0, sigma_noise^2 / n I)``
    (what changes for this place under this condition). The queries are the same M
    places under one more condition q.

    Parameters
    ----------
    n_places, n_sets, dim : int
        M, K and n.
    sigma_place, sigma_shift, sigma_noise : float >= 0
    query_shift : bool
        Give the query condition its own shift s_q (True), or none (False).
    seed : int

    Returns
    -------
    references : (K, M, n) float32 array; ``references[k, i]`` is place i under k.
    queries : (M, n) float32 array; row i is place i.
    """
    return sample_regime_model(
        n_places,
        n_sets,
        dim,
        sigma_place=sigma_place,
        sigma_shift=sigma_shift,
        sigma_noise=sigma_noise,
        query_shift=query_shift,
        seed=seed,
    )


def simulated_recall_at_1(
    n_places: int,
    n_sets: int,
    dim: int,
    *,
    methods: Sequence[str] = ("single", "hops"),
    center_queries: bool = False,
    n_queries: int | None = None,
    seed: int = 0,
    **model,
) -> dict[str, float]:
    """Recall@1 of each map on data drawn by :func:`sample_descriptor_model`.

    Parameters
    ----------
    n_places, n_sets, dim : int
        M, K and n.
    methods : names from :data:`METHODS`; ``"single"`` uses reference set 0.
    center_queries : bool
        Subtract the mean query descriptor before ranking (removes the query
        condition's shift s_q, up to an error of order 1/sqrt(M)).
    n_queries : int, optional
        Rank only the queries of the first ``n_queries`` places (all M by default;
        the search is still over all M places).
    seed : int
    **model : sigma_place, sigma_shift, sigma_noise, query_shift of the model.

    Returns
    -------
    dict method -> Recall@1 as a fraction in [0, 1].
    """
    methods = _check_methods(methods)
    refs, queries = sample_descriptor_model(n_places, n_sets, dim, seed=seed, **model)
    if center_queries:
        queries = queries - queries.mean(axis=0, keepdims=True)
    if n_queries is not None:
        queries = queries[: check_positive_int(n_queries, "n_queries", maximum=refs.shape[1])]
    truth = np.arange(queries.shape[0])
    return {m: recall_at_n(METHODS[m](refs).rank(queries, 1), truth, n=(1,))[1] for m in methods}


def empirical_snr(queries, signatures) -> float:
    """Measured signal-to-noise ratio of cosine scores: query i belongs to place i.

    For every query, the gap between its cosine to its own signature and the mean
    of its cosines to the other signatures, over the standard deviation of the
    latter (within the query's row, so that an offset common to a query's scores,
    such as the condition shift, does not count as noise); both averaged over the
    queries (the gap by its mean, the spread by its root mean square).

    Parameters
    ----------
    queries : array-like (M, D); row i is a view of place i
    signatures : array-like (M, D); row i is place i's signature

    Returns
    -------
    float, comparable to :func:`hopslite.experiments.theory.signature_snr`.
    """
    q = check_matrix(queries, "queries", nonzero_rows=True)
    r = check_matrix(signatures, "signatures", nonzero_rows=True, n_cols=q.shape[1])
    if q.shape[0] != r.shape[0] or q.shape[0] < 3:
        raise ValueError(
            f"queries and signatures must have the same number (>= 3) of rows; got "
            f"{q.shape[0]} and {r.shape[0]}"
        )
    sims = cosine_similarity(q, r).astype(np.float64)
    own = np.diag(sims).copy()
    np.fill_diagonal(sims, np.nan)
    gap = own - np.nanmean(sims, axis=1)
    spread = np.sqrt(np.mean(np.nanvar(sims, axis=1)))
    return float(gap.mean() / spread)


def _best_time(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def time_maps(
    n_places: Sequence[int] = (2000,),
    n_sets: Sequence[int] = (1, 2, 4, 8),
    dim: int = 2560,
    n_queries: int = 500,
    *,
    methods: Sequence[str] = ("hops", "pooling", "dmat mean"),
    repeats: int = 3,
    seed: int = 0,
) -> pd.DataFrame:
    """Time the query of each map on random data, for every (M, K) combination.

    The reference sets and queries are independent standard Gaussian vectors (the
    cost of exact search does not depend on the values). For each combination every
    map is built once and ``rank(queries, k=1)`` is timed with
    ``time.perf_counter``, best of ``repeats`` runs, in this process. Building a map
    (HOPS: the sum) is not timed.

    Parameters
    ----------
    n_places, n_sets : sequences of int
        The values of M and K to combine.
    dim, n_queries : int
        D and Q.
    methods : names from :data:`METHODS`
    repeats : int
    seed : int

    Returns
    -------
    DataFrame with one row per (method, M, K): columns ``method``, ``n_places``,
    ``n_sets``, ``dim``, ``n_queries``, ``seconds`` (best total for the Q queries),
    ``ms_per_query``, ``memory_bytes``, ``dot_products_per_query``.
    """
    pd = optional_import("pandas")
    methods = _check_methods(methods)
    ms = [check_positive_int(m, "n_places") for m in np.atleast_1d(n_places).tolist()]
    ks = [check_positive_int(k, "n_sets") for k in np.atleast_1d(n_sets).tolist()]
    dim = check_positive_int(dim, "dim")
    n_queries = check_positive_int(n_queries, "n_queries")
    repeats = check_positive_int(repeats, "repeats")
    rng = np.random.default_rng(check_seed(seed))
    queries = rng.standard_normal((n_queries, dim), dtype=np.float32)
    rows = []
    for m in ms:
        all_sets = rng.standard_normal((max(ks), m, dim), dtype=np.float32)
        for k in ks:
            for method in methods:
                ref_map = METHODS[method](all_sets[:k])
                seconds = _best_time(lambda: ref_map.rank(queries, 1), repeats)  # noqa: F821 (ref_map is deleted below)
                rows.append(
                    {
                        "method": method,
                        "n_places": m,
                        "n_sets": k,
                        "dim": dim,
                        "n_queries": n_queries,
                        "seconds": seconds,
                        "ms_per_query": 1e3 * seconds / n_queries,
                        "memory_bytes": ref_map.memory_bytes,
                        "dot_products_per_query": ref_map.dot_products_per_query,
                    }
                )
                del ref_map
        del all_sets
    return pd.DataFrame(rows)


def scaling_exponent(x, y) -> float:
    """Slope of log(y) against log(x) by least squares: y ~ x^slope.

    Parameters
    ----------
    x, y : 1-D arrays of positive numbers, at least two distinct x.

    Returns
    -------
    float, the fitted exponent.
    """
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same length; got {x.size} and {y.size}")
    if np.any(x <= 0) or np.any(y <= 0) or not np.all(np.isfinite(x * y)):
        raise ValueError("x and y must be finite and > 0 for a log-log fit")
    if np.unique(x).size < 2:
        raise ValueError("x needs at least two distinct values for a slope")
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def measure_matmul_rate(
    dim: int = 2560,
    n_rows: int = 4000,
    n_queries: int = 500,
    *,
    stream_rows: int = 20000,
    repeats: int = 3,
    seed: int = 0,
) -> dict[str, float]:
    """Float32 rates of this machine for exact search (best of ``repeats``).

    ``flops_per_second``: a (Q, D) x (D, N) matrix product, 2 Q N D floating-point
    operations, the cost of a batch of queries. ``bytes_per_second``: one query
    against a (``stream_rows``, D) matrix (a matrix-vector product), which reads every
    stored byte once and is limited by memory bandwidth, the latency of a single
    query; the default 20,000 x 2,560 float32 (205 MB) is larger than CPU caches.

    Returns
    -------
    dict with keys ``flops_per_second`` and ``bytes_per_second``.
    """
    dim = check_positive_int(dim, "dim")
    n_rows = check_positive_int(n_rows, "n_rows")
    n_queries = check_positive_int(n_queries, "n_queries")
    stream_rows = check_positive_int(stream_rows, "stream_rows")
    repeats = check_positive_int(repeats, "repeats")
    rng = np.random.default_rng(check_seed(seed))
    refs = rng.standard_normal((n_rows, dim), dtype=np.float32)
    queries = rng.standard_normal((n_queries, dim), dtype=np.float32)
    t_mm = _best_time(lambda: queries @ refs.T, repeats)  # noqa: F821 (refs is deleted below)
    del refs
    stream = np.ones((stream_rows, dim), dtype=np.float32)
    one = queries[0]
    t_mv = _best_time(lambda: stream @ one, repeats)
    return {
        "flops_per_second": 2.0 * n_queries * n_rows * dim / t_mm,
        "bytes_per_second": stream.nbytes / t_mv,
    }


def query_flops(n_places, n_sets, dim, method: str) -> np.ndarray:
    """Floating-point operations of one exact query: 2 D per stored vector (a
    multiply and an add per dimension), plus, for the ``dmat`` methods, K M operations
    to reduce the K distance rows. Float64 array broadcast from M, K and D."""
    m = np.asarray(n_places, dtype=np.float64)
    d = np.asarray(dim, dtype=np.float64)
    k = np.asarray(n_sets, dtype=np.float64)
    flops = 2.0 * d * m * vectors_per_place(method, k)
    if issubclass(maps.METHODS[method_key(method)].cls, DistanceMatrixAggregation):
        flops = flops + k * m
    return flops


def extrapolate(
    n_places: Sequence[int],
    n_sets: Sequence[int],
    dims: Sequence[int],
    *,
    methods: Sequence[str] = ("hops", "pooling"),
    bytes_per_value: dict | None = None,
    flops_per_second: float,
    bytes_per_second: float,
    ram_bytes: float = 64 * 2**30,
) -> pd.DataFrame:
    """Memory and exact-query cost of each method on paper, for every combination.

    Parameters
    ----------
    n_places, n_sets, dims : sequences of int, M, K and D
    methods : names from :data:`METHODS`
    bytes_per_value : dict code name -> bytes per value; default
        ``{"float32": 4, "1-bit": 1/8}``
    flops_per_second : float
        Matrix-multiply rate (e.g. from :func:`measure_matmul_rate`): the throughput
        of large batches of queries.
    bytes_per_second : float
        Rate at which one query streams the stored codes: its latency.
    ram_bytes : float
        The machine's memory, for the ``fits`` column.

    Returns
    -------
    DataFrame, one row per (method, code, M, K, D): ``memory_bytes``, ``memory_gib``,
    ``fits`` (memory <= ram_bytes), ``flops_per_query``, ``batch_seconds_per_query``
    (flops / flops_per_second; float32 only, NaN for other codes, whose distance is
    not a floating-point product), ``latency_seconds`` (memory / bytes_per_second).
    """
    pd = optional_import("pandas")
    methods = _check_methods(methods)
    codes = {"float32": 4.0, "1-bit": 1 / 8} if bytes_per_value is None else dict(bytes_per_value)
    if flops_per_second <= 0 or bytes_per_second <= 0 or ram_bytes <= 0:
        raise ValueError("flops_per_second, bytes_per_second and ram_bytes must be > 0")
    rows = []
    for method in methods:
        for code, nbytes in codes.items():
            for m in n_places:
                for k in n_sets:
                    for d in dims:
                        mem = float(memory_bytes(m, k, d, method, nbytes))
                        flops = float(query_flops(m, k, d, method))
                        rows.append(
                            {
                                "method": method,
                                "code": code,
                                "n_places": int(m),
                                "n_sets": int(k),
                                "dim": int(d),
                                "memory_bytes": mem,
                                "memory_gib": mem / 2**30,
                                "fits": mem <= ram_bytes,
                                "flops_per_query": flops,
                                "batch_seconds_per_query": (
                                    flops / flops_per_second if code == "float32" else np.nan
                                ),
                                "latency_seconds": mem / bytes_per_second,
                            }
                        )
    return pd.DataFrame(rows)


def paper_hops_gains():
    """HOPS's gain over the best single reference in the paper's Tables 1-3.

    For every dataset and descriptor of :data:`hopslite.experiments.paper.MULTI_REFERENCE`,
    per query condition: the best single reference's Recall@1 (the maximum over the
    reference conditions, as the paper's tables mark it) and HOPS's Recall@1 minus it;
    both averaged over the query conditions. Numbers are the paper's, not this book's.

    Returns
    -------
    pandas.DataFrame, one row per (dataset, descriptor), columns ``dim`` (the
    descriptor's dimension), ``best_single`` (mean Recall@1 %, the baseline) and
    ``gain`` (mean points of Recall@1), in the paper's order of datasets and descriptors.
    """
    pd = optional_import("pandas")
    from . import paper

    rows = {}
    for dataset, table in paper.MULTI_REFERENCE.items():
        for descriptor, dim in table["descriptors"].items():
            _, queries, single = paper.single_reference_matrix(dataset, descriptor)
            best = np.nanmax(single, axis=0)
            hops = np.array(
                [table["recall"][descriptor]["hops"][q] for q in queries], dtype=np.float64
            )
            rows[(dataset, descriptor)] = {
                "dim": int(dim),
                "best_single": float(best.mean()),
                "gain": float((hops - best).mean()),
            }
    frame = pd.DataFrame.from_dict(rows, orient="index")
    frame.index.names = ["dataset", "descriptor"]
    return frame
