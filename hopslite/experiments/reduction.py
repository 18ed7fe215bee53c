"""Dimensionality reduction by Gaussian random projection (paper, sections 3.3 and 4.4).

:func:`projection_sweep` measures Recall@N of the best single reference set and of
HOPS as the descriptors are projected to fewer dimensions (paper Fig. 4);
:func:`smallest_matching_dim` reads off the smallest dimension at which HOPS still
matches the best single reference set at full size, and the percentage reduction;
:func:`refined_sweep` measures a coarse grid and then a fine one (``per_octave``
dimensions per factor of 2) where each curve crosses its target, so that the reduction
read off is not an artefact of factor-2 steps. :func:`fit_pca` is the data-driven
alternative to the random projection, and :func:`pool_grid_cells` derives descriptors of
smaller native dimension from a grid descriptor.

The best single reference set of a query condition is chosen once, at full dimension,
and kept fixed for every projected dimension, as in the paper. Every condition (the
references and the queries) is projected with the *same* matrix
``hl.gaussian_projection(D, o, seed)``; the full dimension ``o = D`` uses the original
descriptors (no projection).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .._optional import optional_import
from .._validation import (
    assume_checked,
    check_condition_names,
    check_condition_sets,
    check_matrix,
    check_positive_int,
)
from ..data.cache import cached_frame, content_key, source_key
from ..hdc import gaussian_projection, project
from ..maps import BEST_SINGLE, HOPS, METHOD_LABELS, SingleReference
from ..metrics import recall_at_n

if TYPE_CHECKING:  # annotations only; pandas is imported when a table is made
    import pandas as pd

__all__ = [
    "best_single_reference",
    "fit_pca",
    "pca_project",
    "projection_sweep",
    "smallest_matching_dim",
    "dims_between",
    "refined_sweep",
    "pool_grid_cells",
    "reference_margins",
]


_HOPS = METHOD_LABELS["hops"]  # the method column holds the printed labels


def fit_pca(references, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Principal components of ``references``: the data-driven alternative to a random projection.

    Fit it on the reference descriptors only, never on queries (a deployed system has
    not seen its queries), then map every vector with :func:`pca_project`.

    Parameters
    ----------
    references : array-like (N, D), N >= 2
        The reference descriptors the basis is fitted on.
    dim : int
        Number of components o, 1 <= o <= min(N - 1, D) (centred, N rows span at
        most N - 1 directions).

    Returns
    -------
    mean : (D,) float32 array, the references' mean
    components : (o, D) float32 array of orthonormal rows, the directions of the
        largest variance of the references, in decreasing order; each row's
        largest-magnitude entry is positive (a deterministic sign).
    """
    x = check_matrix(references, "references", dtype=np.float64)
    n, d = x.shape
    if n < 2:
        raise ValueError(f"references must have at least 2 rows to fit a PCA; got {n}")
    dim = check_positive_int(dim, "dim", maximum=min(n - 1, d))
    mean = x.mean(axis=0)
    xc = x - mean
    if d <= n:  # eigenvectors of the D x D scatter matrix
        values, vectors = np.linalg.eigh(xc.T @ xc)
        comps = vectors[:, ::-1][:, :dim].T
    else:  # through the N x N Gram matrix: u_k = X^T v_k / |X^T v_k|
        values, vectors = np.linalg.eigh(xc @ xc.T)
        comps = (xc.T @ vectors[:, ::-1][:, :dim]).T
        comps /= np.linalg.norm(comps, axis=1, keepdims=True)
    sign = np.sign(comps[np.arange(dim), np.abs(comps).argmax(axis=1)])
    return mean.astype(np.float32), (comps * sign[:, None]).astype(np.float32)


def pca_project(descriptors, mean, components) -> np.ndarray:
    """Map descriptors to principal-component coordinates: (x - mean) C^T for every row x.

    Parameters
    ----------
    descriptors : array-like (M, D)
    mean : (D,) array; components : (o, D) array (from :func:`fit_pca`)

    Returns
    -------
    (M, o) float32 array.
    """
    components = check_matrix(components, "components")
    x = check_matrix(descriptors, "descriptors", n_cols=components.shape[1])
    mean = np.asarray(mean, dtype=np.float32)
    if mean.shape != (components.shape[1],):
        raise ValueError(f"mean must have shape ({components.shape[1]},); got {mean.shape}")
    return (x - mean) @ components.T


def _recall(ref_map, queries: np.ndarray, n: int, tolerance: int) -> float:
    """Recall@n of a map on queries checked by the caller (finite, nonzero rows)."""
    with assume_checked():
        ranked = ref_map.rank(queries, k=n)
    return recall_at_n(ranked, np.arange(queries.shape[0]), n=n, tolerance=tolerance)[n]


#: The widest Gaussian projection drawn so far per (dim_in, seed): the matrix of any
#: smaller dim_out is its first rows (the generator fills the matrix row by row), so a
#: sweep draws each seed's matrix once instead of once per call.
_WIDEST_PROJECTIONS: dict[tuple[int, int], np.ndarray] = {}


def _gaussian_rows(dim_in: int, dim_out: int, seed: int) -> np.ndarray:
    """``gaussian_projection(dim_in, dim_out, seed)``, equal to the entry, from a kept wider draw."""
    key = (dim_in, seed)
    widest = _WIDEST_PROJECTIONS.pop(key, None)
    if widest is None or widest.shape[0] < dim_out:
        widest = gaussian_projection(dim_in, dim_out, seed=seed)
        widest.flags.writeable = False
    _WIDEST_PROJECTIONS[key] = widest  # the most recent last
    while len(_WIDEST_PROJECTIONS) > 4:  # a few seeds' matrices, not every one ever drawn
        del _WIDEST_PROJECTIONS[next(iter(_WIDEST_PROJECTIONS))]
    return widest[:dim_out]


def _sweep_key(kind: str, sets: dict, queries, dims, seeds, **args) -> str:
    """Cache key of a sweep: its kind, the computing modules' source, every input."""
    from .. import hdc, maps, metrics, similarity

    code = source_key(sys.modules[__name__], hdc, maps, metrics, similarity)
    arrays = list(sets.items())  # in order: the order of the sets changes the sums
    return content_key(kind, code, arrays, list(queries), [int(o) for o in dims], seeds, args)


def best_single_reference(
    descriptors, query: str, *, tolerance: int = 0, n: int = 1
) -> tuple[str, float]:
    """The single reference condition with the highest Recall@n for ``query``.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}, row i = place i everywhere
    query : str
        The query condition; every other condition is a candidate reference set.
    tolerance : int
        Frames of slack for a correct match (see :func:`hopslite.recall_at_n`).
    n : int
        N of Recall@N.

    Returns
    -------
    (condition, recall): the best reference condition (ties go to the first in
    ``descriptors`` order) and its Recall@n as a fraction.
    """
    sets = check_condition_sets(descriptors)
    (query,) = check_condition_names(query, sets, "query")
    n = check_positive_int(n, "n")
    with assume_checked():  # every set passed check_condition_sets
        singles = {c: SingleReference(x) for c, x in sets.items() if c != query}
    scores = {c: _recall(single, sets[query], n, tolerance) for c, single in singles.items()}
    best = max(scores, key=scores.get)  # max keeps the first of equal values
    return best, scores[best]


def projection_sweep(
    descriptors,
    queries=None,
    dims: Sequence[int] = (32, 64, 128, 256, 512, 1024),
    seeds: Sequence[int] = (0, 1, 2),
    *,
    tolerance: int = 0,
    n: int = 1,
    methods: Sequence[str] = (BEST_SINGLE, METHOD_LABELS["hops"]),
    all_singles: bool = False,
    dataset: str = "",
    cache: bool = False,
) -> pd.DataFrame:
    """Recall@n of the best single reference and of HOPS against projected dimension.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}
        Descriptors of one sequence dataset; row i is place i in every condition.
    queries : str or sequence of str, optional
        Query conditions (default: all). For each, the references are all the other
        conditions: HOPS bundles them all; "best single" is the one with the highest
        Recall@n at full dimension D (chosen before projecting, then kept).
    dims : sequence of int
        Projected dimensions o. ``o == D`` means the original descriptors (no
        projection, one row per seed with identical values); ``o > D`` is allowed
        (a random embedding into more dimensions).
    seeds : sequence of int
        Seeds of ``hl.gaussian_projection``; one matrix per (o, seed), applied to every
        condition (references and queries alike).
    tolerance, n : int
        As for :func:`hopslite.recall_at_n`.
    methods : sequence of str
        Which of "best single" and "HOPS" to measure (with only two conditions HOPS
        bundles a single reference set and equals it: skip it to save time).
    all_singles : bool
        Also record every single reference set (method ``"single: <condition>"``).
    dataset : str
        Written to the ``dataset`` column (handy when concatenating sweeps).
    cache : bool
        Keep the result in the hopslite cache (``results/<key>.json``), keyed by every
        descriptor (in order), every other argument and the source of the modules that
        compute it (:func:`_sweep_key`); a later call with the same inputs reads it back.

    Returns
    -------
    pandas.DataFrame, one row per (query, dim, seed, method), columns ``dataset``,
    ``query``, ``dim``, ``seed``, ``method`` ("best single", "HOPS", ...),
    ``reference`` (the single reference condition, or "all others"), ``recall``
    (fraction), ``full_dim`` (D), ``n_references`` (K) and ``projected`` (bool).
    """
    pd = optional_import("pandas")
    sets = check_condition_sets(descriptors)
    queries = check_condition_names(list(sets) if queries is None else queries, sets, "queries")
    n = check_positive_int(n, "n")
    full = next(iter(sets.values())).shape[1]
    dims = [check_positive_int(o, "dims") for o in dims]
    seeds = [int(s) for s in seeds]
    if not dims or not seeds:
        raise ValueError("dims and seeds must each hold at least one value")
    methods = [methods] if isinstance(methods, str) else list(methods)
    if not set(methods) <= {BEST_SINGLE, _HOPS} or len(set(methods)) != len(methods):
        raise ValueError(
            f"methods must be distinct names from ['best single', 'HOPS']; got {methods}"
        )
    if cache:
        args = dict(tolerance=tolerance, n=n, methods=methods, all_singles=all_singles)
        key = _sweep_key("projection-sweep", sets, queries, dims, seeds, dataset=dataset, **args)
        return cached_frame(
            "results",
            key,
            lambda: projection_sweep(sets, queries, dims, seeds, dataset=dataset, **args),
        )
    need_best = BEST_SINGLE in methods
    chosen = (
        {q: best_single_reference(sets, q, tolerance=tolerance, n=n) for q in queries}
        if need_best
        else {}
    )
    best = {q: reference for q, (reference, _) in chosen.items()}

    # gaussian_projection(D, o, seed) is the first o rows of gaussian_projection(D, O, seed)
    # for O >= o (the generator fills the matrix row by row), so one projection per seed to
    # the largest dimension gives every smaller one by slicing its columns.
    largest = max([o for o in dims if o != full], default=0)
    rows = []
    for seed in seeds:
        if largest:
            g = _gaussian_rows(full, largest, seed)
            with assume_checked():  # the sets passed check_condition_sets, g is finite
                widest = {c: project(x, g) for c, x in sets.items()}
        for o in dims:
            if o == full:
                projected = sets
            else:  # finite (project checks the range); every row is checked for zeros once, here
                projected = {
                    c: check_matrix(
                        np.ascontiguousarray(x[:, :o]),
                        f"{c!r} projected to {o} dimensions",
                        nonzero_rows=True,
                    )
                    for c, x in widest.items()
                }
            for q in queries:
                others = [c for c in sets if c != q]
                maps = {}
                with assume_checked():  # the maps are built on the checked arrays above
                    if need_best:
                        maps[BEST_SINGLE] = (best[q], SingleReference(projected[best[q]]))
                    if _HOPS in methods:
                        maps[_HOPS] = ("all others", HOPS([projected[c] for c in others]))
                    if all_singles:
                        maps.update(
                            {f"single: {c}": (c, SingleReference(projected[c])) for c in others}
                        )
                for method, (reference, ref_map) in maps.items():
                    # no projection: every seed gives the same recall
                    if o == full and seed != seeds[0]:
                        recall = next(
                            r["recall"]
                            for r in rows
                            if r["dim"] == o and r["query"] == q and r["method"] == method
                        )
                    elif o == full and method == BEST_SINGLE:  # measured when it was chosen
                        recall = chosen[q][1]
                    else:
                        recall = _recall(ref_map, projected[q], n, tolerance)
                    rows.append(
                        {
                            "dataset": dataset,
                            "query": q,
                            "dim": o,
                            "seed": seed,
                            "method": method,
                            "reference": reference,
                            "recall": recall,
                            "full_dim": full,
                            "n_references": len(others),
                            "projected": o != full,
                        }
                    )
    out = pd.DataFrame(rows)
    # rows by dimension (as given), then seed, query, method
    order = {o: i for i, o in enumerate(dims)}
    return out.sort_values("dim", key=lambda d: d.map(order), kind="stable").reset_index(drop=True)


def smallest_matching_dim(
    sweep: pd.DataFrame,
    *,
    method: str = METHOD_LABELS["hops"],
    target: str = BEST_SINGLE,
    atol: float = 1e-9,
) -> pd.DataFrame:
    """Smallest projected dimension at which ``method`` still matches full-size ``target``.

    For every (dataset, query) of a :func:`projection_sweep`, the target is the recall
    of ``target`` at full dimension D; the answer is the smallest dimension o of the
    sweep such that the seed-averaged recall of ``method`` is >= the target (within
    ``atol``) at o *and at every larger dimension of the sweep* (so that one lucky
    dimension below a dip does not count).

    Parameters
    ----------
    sweep : DataFrame from :func:`projection_sweep` (must contain dim == D rows)
    method, target : method names of the sweep
    atol : float
        Slack on the comparison of recall fractions.

    Returns
    -------
    pandas.DataFrame indexed by (dataset, query) with columns ``target_recall``
    (fraction), ``smallest_dim`` (NaN when ``method`` never matches, not even at full
    size), ``dim_below`` (the largest dimension of ``method``'s curve below
    ``smallest_dim``, where it failed: the answer lies in (dim_below, smallest_dim];
    NaN when no smaller dimension was measured), ``full_dim`` and
    ``reduction_percent`` = 100 (1 - smallest_dim / D).
    """
    pd = optional_import("pandas")
    need = {"dataset", "query", "dim", "seed", "method", "recall", "full_dim"}
    if not isinstance(sweep, pd.DataFrame) or not need <= set(sweep.columns):
        raise ValueError(
            f"sweep must be a DataFrame from projection_sweep with columns {sorted(need)}"
        )
    for name, value in (("method", method), ("target", target)):
        if value not in set(sweep["method"]):
            raise ValueError(
                f"{name} {value!r} is not a method of the sweep: {sorted(set(sweep['method']))}"
            )
    mean = sweep.groupby(["dataset", "query", "method", "dim"])["recall"].mean()
    out = []
    for (ds, q), part in sweep.groupby(["dataset", "query"], sort=False):
        full = int(part["full_dim"].iloc[0])
        if full not in set(part["dim"]):
            raise ValueError(f"the sweep of ({ds!r}, {q!r}) has no full-dimension ({full}) rows")
        goal = mean[(ds, q, target, full)]
        curve = mean[(ds, q, method)].sort_index()
        ok = (curve.to_numpy() >= goal - atol)[::-1]
        ok_from_top = np.logical_and.accumulate(ok)[
            ::-1
        ]  # True where this and all larger dims match
        smallest = curve.index[ok_from_top].min() if ok_from_top.any() else np.nan
        below = curve.index[curve.index < smallest]
        out.append(
            {
                "dataset": ds,
                "query": q,
                "target_recall": goal,
                "smallest_dim": smallest,
                "dim_below": below.max() if below.size else np.nan,
                "full_dim": full,
                "reduction_percent": 100.0 * (1 - smallest / full),
            }
        )
    return pd.DataFrame(out).set_index(["dataset", "query"])


def dims_between(low, high, per_octave: int) -> list[int]:
    """Integer dimensions strictly between ``low`` and ``high``, ``per_octave`` per factor of 2.

    Parameters
    ----------
    low, high : positive numbers, low < high
    per_octave : int
        Geometric steps of 2 ** (1 / per_octave): ``round(low * 2 ** (k / per_octave))``
        for k = 1, 2, ... below ``high``.

    Returns
    -------
    sorted list of distinct ints o with low < o < high (empty when none fits).
    """
    per_octave = check_positive_int(per_octave, "per_octave")
    low, high = float(low), float(high)
    if not (0 < low < high and np.isfinite(high)):
        raise ValueError(f"need 0 < low < high; got low={low}, high={high}")
    k = np.arange(1, int(np.ceil(per_octave * np.log2(high / low))) + 1)
    dims = np.unique(np.round(low * 2.0 ** (k / per_octave)).astype(int))
    return [int(o) for o in dims if low < o < high]


def refined_sweep(
    descriptors,
    queries=None,
    dims: Sequence[int] = (32, 64, 128, 256, 512, 1024),
    seeds: Sequence[int] = (0, 1, 2),
    *,
    per_octave: int = 16,
    tolerance: int = 0,
    n: int = 1,
    dataset: str = "",
    cache: bool = False,
) -> pd.DataFrame:
    """A :func:`projection_sweep` on ``dims``, refined where HOPS crosses its target.

    First the coarse sweep (best single and HOPS at ``dims``); then, for every query
    whose HOPS curve matches the full-size best single reference
    (:func:`smallest_matching_dim`) from a coarse dimension ``hi`` upwards, HOPS is
    measured at :func:`dims_between` ``(lo, hi, per_octave)``, ``lo`` the next coarse
    dimension below ``hi`` (when ``hi`` is the smallest coarse dimension, ``lo = hi / 2``
    is measured as well). ``smallest_matching_dim`` of the result then reads the
    crossing off the fine grid, with the rule "this dimension and every larger one".

    Parameters
    ----------
    descriptors, queries, dims, seeds, tolerance, n, dataset, cache
        As for :func:`projection_sweep` (``dims`` should include the full dimension D);
        with ``cache`` the whole refined result is one cache entry.
    per_octave : int
        Fine dimensions per factor of 2 near the crossing.

    Returns
    -------
    pandas.DataFrame like :func:`projection_sweep`'s, with an extra bool column
    ``refined`` (True for the fine rows, HOPS only).
    """
    pd = optional_import("pandas")
    per_octave = check_positive_int(per_octave, "per_octave")
    if cache:
        sets = check_condition_sets(descriptors)
        queries = check_condition_names(
            list(sets) if queries is None else queries, sets, "queries"
        )
        args = dict(per_octave=per_octave, tolerance=tolerance, n=n, dataset=dataset)
        key = _sweep_key("refined-sweep", sets, queries, dims, [int(s) for s in seeds], **args)
        return cached_frame(
            "results", key, lambda: refined_sweep(sets, queries, dims, seeds, **args)
        )
    coarse = projection_sweep(
        descriptors, queries, dims, seeds, tolerance=tolerance, n=n, dataset=dataset
    )
    parts = [coarse.assign(refined=False)]
    found = smallest_matching_dim(coarse)
    fines: dict[str, tuple[int, ...]] = {}
    for (_, q), r in found.iterrows():
        hi = r["smallest_dim"]
        if np.isnan(hi):
            continue  # HOPS never reaches the target, not even at full size: nothing to refine
        below = [o for o in coarse["dim"].unique() if o < hi]
        lo = max(below) if below else hi / 2
        fine = dims_between(lo, hi, per_octave) + ([] if below or hi < 2 else [int(round(lo))])
        if fine:
            fines[q] = tuple(sorted(set(fine)))
    # queries refined at the same dimensions share one sweep (each condition projected once
    # per seed); a query's rows are those its own sweep would give, in the same order
    refined = {}
    for fine in dict.fromkeys(fines.values()):
        group = [q for q in fines if fines[q] == fine]
        part = projection_sweep(
            descriptors,
            group,
            list(fine),
            seeds,
            tolerance=tolerance,
            n=n,
            methods=[_HOPS],
            dataset=dataset,
        )
        refined.update({q: part[part["query"] == q] for q in group})
    parts += [refined[q].assign(refined=True) for q in fines]
    return pd.concat(parts, ignore_index=True)


def pool_grid_cells(descriptors, grid: tuple[int, int], into: tuple[int, int]) -> np.ndarray:
    """Average a grid descriptor's cells into a coarser grid: the same feature at a smaller D.

    A grid descriptor (the default extractor's: C channels x rows x columns, flattened
    channel by channel, row by row) is reshaped to (N, C, rows, columns), every block of
    (rows / into[0]) x (columns / into[1]) cells is averaged, and the result is
    flattened the same way and L2-normalised.

    Parameters
    ----------
    descriptors : array-like (N, C * grid[0] * grid[1])
    grid : (rows, columns) of the input grid, e.g. ``(4, 8)`` for the default extractor
    into : (rows, columns) of the output grid; each must divide the input's

    Returns
    -------
    (N, C * into[0] * into[1]) float32 array of unit rows.
    """
    x = check_matrix(descriptors, "descriptors")
    (gr, gc), (ir, ic) = (
        [check_positive_int(v, f"{name}[{i}]") for i, v in enumerate(pair)]
        for name, pair in (("grid", grid), ("into", into))
    )
    if gr % ir or gc % ic:
        raise ValueError(f"into {(ir, ic)} must divide grid {(gr, gc)} cell-wise")
    if x.shape[1] % (gr * gc):
        raise ValueError(
            f"descriptors have {x.shape[1]} dimensions, not a multiple of the {gr * gc} grid cells"
        )
    c = x.shape[1] // (gr * gc)
    pooled = x.reshape(len(x), c, ir, gr // ir, ic, gc // ic).mean(axis=(3, 5)).reshape(len(x), -1)
    norms = np.linalg.norm(pooled, axis=1, keepdims=True)
    if np.any(norms == 0):
        raise ValueError("a pooled descriptor is all zero; it has no direction to normalise")
    return (pooled / norms).astype(np.float32)


def reference_margins(
    descriptors, queries=None, *, tolerance: int = 0, dataset: str = ""
) -> pd.DataFrame:
    """How far the true place lies above the best wrong place: best single set against HOPS.

    For every query condition, the references are all the other conditions; the best
    single set is the one :func:`best_single_reference` picks at full dimension. A
    query's margin is its cosine to the true place minus its cosine to the best wrong
    place (:func:`hopslite.experiments.diagnostics.margins`), against the single set's
    descriptors or against the HOPS signatures of all the others.

    Parameters
    ----------
    descriptors : mapping {condition: (M, D) array}
        One sequence dataset; row i is place i in every condition (three or more
        conditions, so that HOPS fuses two sets or more).
    queries : str or sequence of str, optional
        Query conditions (default: all).
    tolerance : int
        Places ``|j - i| <= tolerance`` count as the true place.
    dataset : str
        Written to the ``dataset`` column.

    Returns
    -------
    pandas.DataFrame, one row per query condition, columns ``dataset``, ``query``,
    ``best single`` (its name), ``median margin: best single``, ``median margin: HOPS``
    and ``HOPS margin larger (%)``, the share of queries whose margin is larger with HOPS.
    """
    from ..similarity import cosine_similarity
    from .diagnostics import margins

    pd = optional_import("pandas")
    sets = check_condition_sets(descriptors)
    if len(sets) < 3:
        raise ValueError(
            f"descriptors has {len(sets)} conditions; HOPS needs two references besides the query"
        )
    queries = check_condition_names(list(sets) if queries is None else queries, sets, "queries")
    rows = []
    for q in queries:
        best, _ = best_single_reference(sets, q, tolerance=tolerance)
        others = [c for c in sets if c != q]
        single = margins(cosine_similarity(sets[q], sets[best]), tolerance)
        fused = margins(
            cosine_similarity(sets[q], HOPS([sets[c] for c in others]).references), tolerance
        )
        rows.append(
            {
                "dataset": dataset,
                "query": q,
                "best single": best,
                "median margin: best single": float(np.median(single)),
                "median margin: HOPS": float(np.median(fused)),
                "HOPS margin larger (%)": 100 * float(np.mean(fused > single)),
            }
        )
    return pd.DataFrame(rows)
