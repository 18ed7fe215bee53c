"""Multi-reference comparison tables: the paper's Tables 1-3 and Fig. 2 from descriptors.

:func:`multi_reference_table` takes one (M, D) descriptor array per condition of a
sequence dataset (row i is place i in every condition) and, for every query condition,
measures Recall@N of

- every single reference set (one row per condition; "-" where reference == query),
- the multi-reference methods (distance matrix aggregation, pooling, HOPS), each fed
  every condition *except* the query, as in the paper.

The result, a :class:`~hopslite.experiments.recall_table.MultiReferenceTable`
(:mod:`hopslite.experiments.recall_table`), knows the best single reference per query,
the oracle a perfect reference-set selector would reach, the win counts of the paper's
captions, and which cells the paper marks; it writes CSV itself, and
:mod:`hopslite.report.multi_reference` writes it as Markdown, LaTeX (booktabs) or a
pandas Styler. :func:`fusion_progression` follows HOPS as reference sets are fused one at a
time (paper Fig. 2); :func:`from_stored` reads a dataset's stored descriptors. The win
counts of the paper's own tables and their spread over world seeds are in
:mod:`hopslite.experiments.wins`.

Implementation note: every table cell derives from the cosine similarity matrices
between pairs of conditions. Each (M, M) matrix is computed once, shared by the
single-reference rows and by every multi-reference method, and by both directions of
the pair (``cos(a, b) = cos(b, a).T``), so a K-condition table costs K (K - 1) / 2
matrix products of (M, D) by (D, M). HOPS scores follow from the same matrices,
because ``cos(q, sum_k r_k) = sum_k |r_k| cos(q, r_k) / |sum_k r_k|``. The scores are
computed by the maps' own code, ``scores_from_similarities`` of every registered
method (:data:`hopslite.maps.METHODS`: :class:`~hopslite.maps.HOPS`,
:class:`~hopslite.maps.Pooling`, :class:`~hopslite.maps.DistanceMatrixAggregation`
and any added with :func:`~hopslite.maps.register_method`), on these shared matrices; the
rankings equal the maps' ``rank`` (the tests check it) up to float32 rounding in
near-exact ties (the maps compute their similarities block by block).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from .._optional import optional_import
from .._validation import (
    check_condition_names,
    check_condition_sets,
    check_nonzero_norms,
    check_positive_int,
    check_tolerance,
)
from ..data.cache import cached_json, content_key, source_key
from ..maps import HOPS, METHODS, method_label
from ..metrics import recall_at_n
from ..similarity import DEFAULT_BLOCK_BYTES, block_rows, iter_blocks, select_top_k
from .recall_table import ORACLE_ROW, MultiReferenceTable, check_table_methods

__all__ = [
    "MultiReferenceTable",
    "multi_reference_table",
    "fusion_progression",
    "from_stored",
    "ORACLE_ROW",
]


#: The rows of a table when ``methods`` is not given: the paper's Tables 1-3.
DEFAULT_METHODS = ("single", "dmat mean", "pooling", "hops")


# -- the shared similarity matrices ---------------------------------------------------
class _Similarities:
    """Cosine similarity matrices between conditions, each pair computed once."""

    def __init__(self, descriptors: dict[str, np.ndarray]):
        self.raw = descriptors
        self.norms = {
            c: np.linalg.norm(x, axis=1).astype(np.float32) for c, x in descriptors.items()
        }
        self._inverse = {c: 1.0 / v for c, v in self.norms.items()}
        self._cache: dict[tuple[str, str], np.ndarray] = {}

    def cos(self, query: str, reference: str) -> np.ndarray:
        """(M, M) float32: entry [i, j] = cos(place i under ``query``, place j under ``reference``)."""
        a, b = sorted((query, reference))
        if (a, b) not in self._cache:
            # scale the product rather than normalised copies: no second (M, D) per condition
            sims = self.raw[a] @ self.raw[b].T
            sims *= self._inverse[a][:, None]
            sims *= self._inverse[b][None, :]
            self._cache[(a, b)] = sims
        sims = self._cache[(a, b)]
        return sims if query == a else sims.T

    def release(self, needed: Iterable[str]) -> None:
        """Forget the matrices of pairs with neither condition in ``needed``."""
        needed = set(needed)
        for pair in [p for p in self._cache if not needed.intersection(p)]:
            del self._cache[pair]


def _recall(ranked: np.ndarray, tolerance: int, n: int) -> tuple[float, np.ndarray]:
    """Recall@n in % and the (M,) bool per-query hits of ``ranked`` (M, n)."""
    m = ranked.shape[0]
    true = np.arange(m)
    hits = (np.abs(ranked - true[:, None]) <= tolerance).any(axis=1)
    percent = 100.0 * recall_at_n(ranked, true, n, tolerance)[n]
    return percent, hits


def _multi_scores(sims: _Similarities, query: str, refs: list[str], multi: list[str], n: int):
    """Top-n places of ``query`` for each multi-reference method: {method: (M, n)}."""
    m = sims.raw[query].shape[0]
    methods = {key: METHODS[key] for key in multi}
    shared = {"reference_norms": np.stack([sims.norms[r] for r in refs])}  # (K', M)
    if any("signature_norms" in meth.score_arguments for meth in methods.values()):
        total = np.zeros_like(sims.raw[refs[0]])  # float32, as PlaceSignatures sums
        for r in refs:
            total += sims.raw[r]
        shared["signature_norms"] = np.linalg.norm(total, axis=1)
        check_nonzero_norms(
            shared["signature_norms"],
            f"the HOPS signatures of {refs} (the reference sets cancel out)",
        )
    ranked = {key: np.empty((m, n), dtype=np.int64) for key in multi}
    matrices = [sims.cos(query, r) for r in refs]
    rows = block_rows(m, 4 * (3 * len(refs) + 2), DEFAULT_BLOCK_BYTES)  # stack, dists, sort
    for block in iter_blocks(m, rows):
        stack = np.stack([c[block] for c in matrices])  # (K', B, M)
        for (
            key,
            meth,
        ) in methods.items():  # the maps' own scoring, on the shared similarity matrices
            scores = meth.scores(stack, **shared)
            ranked[key][block] = select_top_k(np.ascontiguousarray(scores), n)[0]
    return ranked


# -- the table ------------------------------------------------------------------------
def _table_key(descs: dict, tolerance: int, multi: list[str], args: dict) -> str:
    """Cache key of a table: the computing modules' and methods' source, every input."""
    import inspect

    from .. import maps, methods, metrics, similarity
    from . import recall_table

    code = source_key(sys.modules[__name__], recall_table, maps, metrics, methods, similarity)
    classes = []
    for m in multi:
        cls = METHODS[m].cls
        try:
            classes.append([m, inspect.getsource(cls)])
        except (OSError, TypeError):  # defined where its source is not kept
            classes.append([m, f"{cls.__module__}.{cls.__qualname__}"])
    arrays = list(descs.items())  # in order: the order of the sets changes the sums
    return content_key("multi-reference-table", code, classes, arrays, tolerance, args)


def multi_reference_table(
    descriptors: Mapping[str, np.ndarray],
    tolerance: int = 0,
    *,
    n: int = 1,
    methods: Sequence[str] = DEFAULT_METHODS,
    queries: Sequence[str] | None = None,
    references: Sequence[str] | None = None,
    cache: bool = False,
) -> MultiReferenceTable:
    """Recall@n of single and multi-reference maps for every query condition (Tables 1-3).

    Parameters
    ----------
    descriptors : mapping {condition: array-like (M, D)}
        At least 2 conditions of the same M places (row i = place i everywhere) in the
        same D dimensions; no NaN, no all-zero rows. The query of place i is correct
        when a returned place j has ``|i - j| <= tolerance``.
    tolerance : int
        Frames of slack, >= 0 (the paper: RobotCar 2, SFU-Mountain 1, Nordland 0).
    n : int
        Recall@n, 1 <= n <= M.
    methods : sequence of str
        Rows, in order: ``"single"`` (one row per reference condition) and any
        multi-reference method of :data:`hopslite.maps.METHODS` (``"dmat mean"``,
        ``"dmat min"``, ``"dmat max"``, ``"dmat median"``, ``"pooling"``, ``"hops"``
        and those added with :func:`hopslite.maps.register_method`), by key or label.
        Case, ``-`` and ``_`` are ignored (``"dmat-mean"`` works); ``"dmat"`` means
        ``"dmat mean"``.
    queries : sequence of str, optional
        Query conditions (columns); default all, in the mapping's order.
    references : sequence of str, optional
        Conditions available as references (default all). The single rows are these
        conditions; a multi-reference method for query q fuses all of them but q.
    cache : bool
        Keep the table in the hopslite cache (``results/<key>.json``), keyed by every
        descriptor (in order), every other argument, the source of the modules that
        compute it and of each method's class; a later call with the same inputs reads
        it back (:meth:`MultiReferenceTable.from_record`).

    Returns
    -------
    MultiReferenceTable
        ``.recall`` is a DataFrame (rows, query conditions) of percentages in
        [0, 100]; the single-reference cell where reference == query is NaN.

    Raises
    ------
    ValueError
        Fewer than 2 conditions, conditions with different numbers of places or
        dimensions, NaN/inf or all-zero descriptors, unknown method or condition
        names, or a query condition left with no reference but itself.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> places = rng.standard_normal((50, 8))
    >>> d = {c: places + 0.8 * rng.standard_normal((50, 8)) for c in ["a", "b", "c"]}
    >>> t = multi_reference_table(d)
    >>> list(t.recall.index)
    ['a', 'b', 'c', 'dMat mean', 'Pooling', 'HOPS']
    >>> bool(np.isnan(t.recall.loc["a", "a"]))
    True
    """
    pd = optional_import("pandas")

    descs = check_condition_sets(descriptors)
    conds = list(descs)
    tolerance = check_tolerance(tolerance)
    n_places = next(iter(descs.values())).shape[0]
    n = check_positive_int(n, "n", maximum=n_places)
    methods = check_table_methods(methods)
    query_conds = conds if queries is None else check_condition_names(queries, conds, "queries")
    ref_conds = (
        conds if references is None else check_condition_names(references, conds, "references")
    )
    multi = [m for m in methods if m != "single"]
    labels = {m: method_label(m) for m in multi}
    clash = set(conds).intersection(labels.values()) if "single" in methods else set()
    if clash:
        raise ValueError(
            f"condition name(s) {sorted(clash)} clash with the method rows {list(labels.values())}"
        )
    if multi:
        for q in query_conds:
            if not [r for r in ref_conds if r != q]:
                raise ValueError(
                    f"query condition {q!r} has no reference condition but itself "
                    f"(references = {ref_conds}); the multi-reference methods need one"
                )
    if cache:
        args = dict(n=n, methods=methods, queries=query_conds, references=ref_conds)
        key = _table_key(descs, tolerance, multi, args)
        return cached_json(
            "results",
            key,
            lambda: multi_reference_table(descs, tolerance, **args).to_record(),
            decode=MultiReferenceTable.from_record,
        )

    single_rows = list(ref_conds) if "single" in methods else []
    row_labels: list[str] = []
    for m in methods:
        row_labels += single_rows if m == "single" else [labels[m]]
    recall = pd.DataFrame(
        np.nan,
        index=pd.Index(row_labels, name="reference"),
        columns=pd.Index(query_conds, name="query"),
        dtype=float,
    )
    oracle = pd.Series(np.nan, index=recall.columns, name="oracle", dtype=float)

    sims = _Similarities(descs)
    hits: dict[str, dict[str, np.ndarray]] = {row: {} for row in row_labels}
    for i, q in enumerate(query_conds):
        any_hit = np.zeros(n_places, dtype=bool)
        for r in single_rows:
            if r == q:
                continue
            ranked = select_top_k(sims.cos(q, r), n)[0]
            recall.loc[r, q], hits[r][q] = _recall(ranked, tolerance, n)
            any_hit |= hits[r][q]
        if single_rows and [r for r in single_rows if r != q]:
            oracle[q] = 100.0 * any_hit.mean()
        if multi:
            refs = [r for r in ref_conds if r != q]
            for meth, ranked in _multi_scores(sims, q, refs, multi, n).items():
                recall.loc[labels[meth], q], hits[labels[meth]][q] = _recall(ranked, tolerance, n)
        sims.release(query_conds[i + 1 :])
    return MultiReferenceTable(
        recall,
        single_rows=single_rows,
        multi_rows=[labels[m] for m in multi],
        oracle=oracle,
        n=n,
        tolerance=tolerance,
        hits=hits,
    )


# -- Fig. 2: fusing the reference sets one at a time ---------------------------------
def fusion_progression(
    descriptors: Mapping[str, np.ndarray],
    query: str,
    order: Sequence[str] | None = None,
    tolerance: int = 0,
    n: int = 1,
):
    """Recall@n of HOPS as the reference sets are fused one by one (paper Fig. 2).

    Parameters
    ----------
    descriptors : mapping {condition: array-like (M, D)}
        As for :func:`multi_reference_table`.
    query : str
        The query condition; it is never fused.
    order : sequence of str, optional
        Reference conditions in the order they are fused; default all conditions but
        ``query``, in the mapping's order. A subset is allowed.
    tolerance : int
        Frames of slack, >= 0.
    n : int
        Recall@n.

    Returns
    -------
    pandas.DataFrame with one row per step, index ``n_fused`` = 1 .. len(order), and
    columns ``added`` (the condition fused at that step), ``single`` (Recall@n of that
    condition alone), ``best_single`` (the best single set among those fused so far)
    and ``hops`` (Recall@n of the HOPS signatures of the first ``n_fused`` sets), all
    in percent. Row 1 has ``hops == single``.
    """
    pd = optional_import("pandas")

    descs = check_condition_sets(descriptors)
    conds = list(descs)
    if not isinstance(query, str) or query not in descs:
        raise ValueError(f"query must be one of the conditions {conds}; got {query!r}")
    tolerance = check_tolerance(tolerance)
    n = check_positive_int(n, "n", maximum=next(iter(descs.values())).shape[0])
    if order is None:
        order = [c for c in conds if c != query]
    else:
        order = check_condition_names(order, conds, "order")
        if query in order:
            raise ValueError(f"order must not contain the query condition {query!r}; got {order}")

    sims = _Similarities(descs)
    weighted = None  # (M, M): sum_k |r_k| cos(q, r_k)
    total = np.zeros_like(descs[query])  # sum_k r_k (float32), for its norm
    unit_norms = np.ones((1, total.shape[0]), dtype=np.float32)
    records = []
    best = -np.inf
    for r in order:
        cos = sims.cos(query, r)
        single = _recall(select_top_k(cos, n)[0], tolerance, n)[0]
        best = max(best, single)
        term = cos * sims.norms[r][None, :]
        weighted = term if weighted is None else weighted + term
        total += descs[r]
        norms = np.linalg.norm(total, axis=1)
        check_nonzero_norms(
            norms, f"the HOPS signatures after fusing {r!r} (the reference sets cancel out)"
        )
        # HOPS's scoring on the running weighted sum, passed as one set of unit norms
        # (the sum grows by one term per step instead of being recomputed over k)
        scores = HOPS.scores_from_similarities(weighted[None], unit_norms, norms)
        hops = _recall(select_top_k(scores, n)[0], tolerance, n)[0]
        records.append({"added": r, "single": single, "best_single": best, "hops": hops})
        sims.release([])
    frame = pd.DataFrame.from_records(
        records, index=pd.RangeIndex(1, len(order) + 1, name="n_fused")
    )
    frame.attrs.update(query=query, n=n, tolerance=tolerance)
    return frame


# -- stored descriptors ---------------------------------------------------------------
def _stored_descriptors(dataset, method: str, conditions: Sequence[str]) -> dict[str, np.ndarray]:
    name = getattr(dataset, "name", str(dataset))
    available = list(dataset.descriptor_methods())
    if method not in available:
        raise FileNotFoundError(
            f"dataset {name!r} has no stored descriptors for method {method!r} "
            f"(expected descriptors/{method}/<condition>.npy); available methods: {available}"
        )
    out, missing = {}, []
    for cond in conditions:
        x = dataset.descriptors(method, cond)
        if x is None:
            missing.append(cond)
        else:
            out[cond] = x
    if missing:
        raise FileNotFoundError(
            f"dataset {name!r}, method {method!r}: no stored descriptors for condition(s) "
            f"{missing} (expected "
            + ", ".join(f"descriptors/{method}/{c}.npy" for c in missing)
            + ")"
        )
    return out


def from_stored(dataset, method: str, *, root=None, **kwargs) -> MultiReferenceTable:
    """:func:`multi_reference_table` of a dataset's stored descriptors.

    Parameters
    ----------
    dataset : hopslite.data.datasets.Dataset, or a dataset name or folder path
        A sequence dataset with ``descriptors/<method>/<condition>.npy`` files.
    method : str
        The descriptor folder name (see ``Dataset.descriptor_methods()``).
    root : path, optional
        Data root used to find ``dataset`` by name (see ``load_dataset``).
    **kwargs
        Passed on to :func:`multi_reference_table` (``n``, ``methods``, ``queries``,
        ``references``, ``tolerance``); ``tolerance`` defaults to the dataset's.

    Raises
    ------
    FileNotFoundError
        The dataset, the method or a needed condition file is missing (named).
    ValueError
        A stored file is unreadable or the conditions do not align.
    """
    if isinstance(dataset, (str, os.PathLike)):
        from ..data.datasets import load_dataset

        dataset = load_dataset(dataset, root=root)
    conds = list(dataset.conditions)
    needed = set()
    for key in ("queries", "references"):
        value = kwargs.get(key)
        needed.update(conds if value is None else check_condition_names(value, conds, key))
    descs = _stored_descriptors(dataset, method, [c for c in conds if c in needed])
    kwargs.setdefault("tolerance", dataset.tolerance)
    return multi_reference_table(descs, **kwargs)
