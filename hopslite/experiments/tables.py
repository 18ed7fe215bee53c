"""Multi-reference comparison tables: the paper's Tables 1-3 and Fig. 2 from descriptors.

:func:`multi_reference_table` takes one (M, D) descriptor array per condition of a
sequence dataset (row i is place i in every condition) and, for every query condition,
measures Recall@N of

- every single reference set (one row per condition; "-" where reference == query),
- the multi-reference methods (distance matrix aggregation, pooling, HOPS), each fed
  every condition *except* the query, as in the paper.

The result, a :class:`MultiReferenceTable`, knows the best single reference per
query, the oracle a perfect reference-set selector would reach, the win counts of the
paper's captions, and which cells the paper marks; it writes CSV itself, and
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
from ..maps import HOPS, METHODS, method_key, method_label
from ..metrics import recall_at_n
from ..similarity import DEFAULT_BLOCK_BYTES, block_rows, iter_blocks, select_top_k

__all__ = [
    "MultiReferenceTable",
    "multi_reference_table",
    "fusion_progression",
    "from_stored",
    "ORACLE_ROW",
]


#: The rows of a table when ``methods`` is not given: the paper's Tables 1-3.
DEFAULT_METHODS = ("single", "dmat mean", "pooling", "hops")

#: Label of the optional last row of :meth:`MultiReferenceTable.frame` (and of
#: ``hopslite.report.multi_reference.styled`` and ``to_markdown``): the oracle ceiling.
ORACLE_ROW = "oracle (any single)"


# -- input checks ---------------------------------------------------------------------
def _parse_methods(methods) -> list[str]:
    if isinstance(methods, str):
        methods = [methods]
    out = []
    for m in methods:
        if not isinstance(m, str):
            raise TypeError(f"methods must be strings; got {m!r}")
        key = method_key(m)
        if key != "single" and not METHODS[key].multi_reference:
            raise ValueError(
                f"method {m!r} has no scores_from_similarities, so a table cannot show it"
            )
        if key in out:
            raise ValueError(f"method {m!r} is listed twice in {list(methods)}")
        out.append(key)
    if not out:
        raise ValueError(f"methods is empty; choose from {list(METHODS)}")
    return out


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
def multi_reference_table(
    descriptors: Mapping[str, np.ndarray],
    tolerance: int = 0,
    *,
    n: int = 1,
    methods: Sequence[str] = DEFAULT_METHODS,
    queries: Sequence[str] | None = None,
    references: Sequence[str] | None = None,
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
    methods = _parse_methods(methods)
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


class MultiReferenceTable:
    """Recall@n of single and multi-reference maps per query condition.

    Made by :func:`multi_reference_table`; not usually built by hand.

    Attributes
    ----------
    recall : pandas.DataFrame (rows, query conditions)
        Recall@n in percent. Rows: the single reference sets, then the
        multi-reference methods (``"dMat mean"``, ..., ``"Pooling"``, ``"HOPS"``).
        NaN where a single reference set is the query itself (printed "-").
    single_rows, multi_rows : list of str
        Which rows are single reference sets and which are multi-reference methods.
    oracle : pandas.Series (query conditions,)
        Percentage of queries that at least one single reference set answers
        correctly at n: what a perfect per-query selector of the reference set would
        reach (an upper bound for choosing, not for fusing).
    n, tolerance : int
        Recall@n and the tolerance in frames.
    hits : dict {row: {query condition: (M,) bool array}}
        Per-query correctness behind every cell: ``hits[row][query][i]`` is True when
        the row's map answers query i of that condition correctly at n (a cell's
        recall is ``100 * hits[row][query].mean()``). Cells shown as "-" have no
        entry. Used by :meth:`paired_tests` (McNemar); empty for a table built by
        hand without it.
    """

    def __init__(self, recall, *, single_rows, multi_rows, oracle, n, tolerance, hits=None):
        self.recall = recall
        self.single_rows = list(single_rows)
        self.multi_rows = list(multi_rows)
        self.oracle = oracle
        self.n = n
        self.tolerance = tolerance
        self.hits = {} if hits is None else hits

    def subset(
        self, methods: Sequence[str] | None = None, *, queries: Sequence[str] | None = None
    ) -> MultiReferenceTable:
        """The same table with fewer multi-reference rows and/or query columns.

        Lets one computation with every method serve both the paper's main tables
        (``["dmat mean", "pooling", "hops"]``) and the supplementary one, or drop a query
        condition the paper does not query. The single-reference rows always stay (a
        reference condition remains a row even when its query column is dropped); the
        win counts and the oracle of the result cover the kept rows and columns only.

        Parameters
        ----------
        methods : sequence of str, optional
            Method names as for :func:`multi_reference_table` (``"single"`` may be
            listed and is ignored); each must be a row of this table. Default: all.
        queries : sequence of str, optional
            Query conditions (columns) to keep, in the given order. Default: all.
        """
        if methods is None:
            wanted = list(self.multi_rows)
        else:
            wanted = [method_label(m) for m in _parse_methods(methods) if m != "single"]
        missing = [m for m in wanted if m not in self.multi_rows]
        if missing:
            raise ValueError(
                f"the table has no row(s) {missing}; its multi-reference rows are {self.multi_rows}"
            )
        columns = list(self.recall.columns)
        if queries is not None:
            columns = check_condition_names(queries, columns, "queries")
        rows = self.single_rows + wanted
        hits = {
            r: {q: v for q, v in self.hits[r].items() if q in columns}
            for r in rows
            if r in self.hits
        }
        return MultiReferenceTable(
            self.recall.loc[rows, columns].copy(),
            single_rows=self.single_rows,
            multi_rows=wanted,
            oracle=self.oracle[columns].copy(),
            n=self.n,
            tolerance=self.tolerance,
            hits=hits,
        )

    # -- summaries ----------------------------------------------------------------
    @property
    def best_single(self):
        """pandas.Series (query conditions,): the best single-reference recall per query."""
        pd = optional_import("pandas")

        if not self.single_rows:
            return pd.Series(np.nan, index=self.recall.columns, name="best single")
        return self.recall.loc[self.single_rows].max(axis=0, skipna=True).rename("best single")

    @property
    def best_multi(self):
        """pandas.Series (query conditions,): the best multi-reference recall per query."""
        pd = optional_import("pandas")

        if not self.multi_rows:
            return pd.Series(np.nan, index=self.recall.columns, name="best multi")
        return self.recall.loc[self.multi_rows].max(axis=0, skipna=True).rename("best multi")

    #: The tie conventions of :meth:`win_counts`: "loss" (strictly better, the
    #: :attr:`wins` of this package) and "win" (the paper's captions, Tables 1-3).
    TIE_CONVENTIONS = ("loss", "win")

    def win_counts(self, ties: str) -> dict[str, tuple[int, int]]:
        """Win counts of the paper's captions under an explicit tie convention.

        Parameters
        ----------
        ties : "loss" or "win"
            ``"loss"``: HOPS wins a query condition only when *strictly* greater.
            ``"win"``: greater or equal, as the paper's captions count (its Tables
            1-3: 69/90 against the other multi-reference methods, 61/90 strictly).

        Returns
        -------
        dict ``{name: (wins, cases)}``. ``"hops_vs_best_single"``: HOPS against the
        best single reference set; ``"hops_vs_other_multi"``: HOPS against every
        other multi-reference method of the table (their maximum). Cases are the
        query conditions where both sides have a value; a key is absent when the
        table lacks HOPS or the other side.
        """
        if ties not in self.TIE_CONVENTIONS:
            raise ValueError(f"ties must be one of {list(self.TIE_CONVENTIONS)}; got {ties!r}")
        out: dict[str, tuple[int, int]] = {}
        if "HOPS" not in self.multi_rows:
            return out
        hops = self.recall.loc["HOPS"]
        sides = {}
        if self.single_rows:
            sides["hops_vs_best_single"] = self.best_single
        others = [r for r in self.multi_rows if r != "HOPS"]
        if others:
            sides["hops_vs_other_multi"] = self.recall.loc[others].max(axis=0, skipna=True)
        for key, best in sides.items():
            ok = hops.notna() & best.notna()
            better = hops[ok] >= best[ok] if ties == "win" else hops[ok] > best[ok]
            out[key] = (int(better.sum()), int(ok.sum()))
        return out

    @property
    def wins(self) -> dict[str, tuple[int, int]]:
        """Strict win counts, ``win_counts(ties="loss")``: a tie is not a win.

        ``{name: (wins, cases)}`` with the keys of :meth:`win_counts`; for the
        paper's convention (ties count as wins) use ``win_counts(ties="win")``.
        """
        return self.win_counts(ties="loss")

    def caption(self) -> str:
        """One sentence on the metric and the win counts, like the paper's captions.

        The counts are strict (a tie is a loss); where counting ties as wins, as the
        paper's captions do, gives other counts, the caption gives those too.
        Example: ``"Recall@1 (%), tolerance 0 frames. HOPS beats the best single
        reference in 3/4 cases and the other multi-reference methods in 2/4 cases
        (strictly; no ties)."``
        """
        text = f"Recall@{self.n} (%), tolerance {self.tolerance} frame{'' if self.tolerance == 1 else 's'}."
        strict, paper = self.win_counts("loss"), self.win_counts("win")
        what = {
            "hops_vs_best_single": "the best single reference",
            "hops_vs_other_multi": "the other multi-reference methods",
        }
        parts = [f"{what[k]} in {w}/{c} cases" for k, (w, c) in strict.items()]
        if not parts:
            return text
        text += " HOPS beats " + " and ".join(parts)
        if strict == paper:
            return text + " (strictly; no ties)."
        counts = " and ".join(f"{w}/{c}" for w, c in paper.values())
        return text + f" (strictly); counting ties as wins, as the paper does: {counts}."

    #: The two comparisons behind the win counts: key -> the column prefix of :meth:`paired_tests`.
    COMPARISONS = {"hops_vs_best_single": "best single", "hops_vs_other_multi": "best other multi"}

    def paired_tests(self):
        """HOPS against the rows that decide its wins, per query, with McNemar p-values.

        For every query condition, HOPS is paired with the best single reference set
        (the row that decides ``"hops_vs_best_single"``) and with the best other
        multi-reference method (``"hops_vs_other_multi"``); a tie in recall picks the
        first such row. The test is :func:`hopslite.metrics.mcnemar` (exact binomial)
        on the two rows' per-query hits (:attr:`hits`), which answer the same queries.

        Returns
        -------
        pandas.DataFrame (query conditions, 8 columns)
            For ``side`` in ``"best single"`` and ``"best other multi"``: ``side`` (the
            row's name), ``f"{side}: points"`` (HOPS minus that row, Recall@n
            points), ``f"{side}: only HOPS"`` and ``f"{side}: only other"`` (the
            discordant query counts) and ``f"{side}: p"`` (two-sided). A side's
            columns are absent when the table lacks it (no single rows, no other
            multi-reference method); NaN/None where a query has no such row.

        Raises
        ------
        ValueError
            The table has no HOPS row, or no per-query hits (built by hand).
        """
        pd = optional_import("pandas")
        from ..metrics import mcnemar

        if "HOPS" not in self.multi_rows:
            raise ValueError(
                f"the table has no HOPS row; its multi-reference rows are {self.multi_rows}"
            )
        if "HOPS" not in self.hits:
            raise ValueError(
                "the table has no per-query hits (hits is empty); make it with multi_reference_table"
            )
        sides = {}
        if self.single_rows:
            sides["best single"] = self.single_rows
        others = [r for r in self.multi_rows if r != "HOPS"]
        if others:
            sides["best other multi"] = others
        records = {}
        for q in self.recall.columns:
            rec: dict[str, object] = {}
            hops = self.hits["HOPS"].get(q)
            for side, rows in sides.items():
                values = self.recall.loc[rows, q]
                rec.update(
                    {
                        side: None,
                        f"{side}: points": np.nan,
                        f"{side}: only HOPS": np.nan,
                        f"{side}: only other": np.nan,
                        f"{side}: p": np.nan,
                    }
                )
                if hops is None or values.isna().all():
                    continue
                best = values.idxmax()
                (only_hops, only_other), p = mcnemar(hops, self.hits[best][q])
                rec.update(
                    {
                        side: best,
                        f"{side}: points": self.recall.loc["HOPS", q] - values[best],
                        f"{side}: only HOPS": only_hops,
                        f"{side}: only other": only_other,
                        f"{side}: p": p,
                    }
                )
            records[q] = rec
        frame = pd.DataFrame.from_dict(records, orient="index")
        frame.index.name = "query"
        return frame

    def significant_wins(self, alpha: float = 0.05) -> dict[str, dict[str, int]]:
        """How many of the win-deciding differences are significant at ``alpha``.

        Returns
        -------
        dict ``{name: {"wins": w, "losses": l, "cases": c}}`` for the keys of
        :meth:`win_counts`: ``w`` query conditions where HOPS is better than the
        deciding row (:meth:`paired_tests`) with McNemar p < ``alpha``, ``l`` where it
        is worse with p < ``alpha``; the rest are not significant either way. A tie is
        never significant, so ``w`` is the same under both tie conventions.
        """
        if not (isinstance(alpha, (int, float)) and 0 < alpha < 1):
            raise ValueError(f"alpha must be a number in (0, 1); got {alpha!r}")
        tests = self.paired_tests()
        out = {}
        for key, side in self.COMPARISONS.items():
            if side not in tests:
                continue
            ok = tests[f"{side}: p"].notna()
            diff, p = tests.loc[ok, f"{side}: points"], tests.loc[ok, f"{side}: p"]
            out[key] = {
                "wins": int(((diff > 0) & (p < alpha)).sum()),
                "losses": int(((diff < 0) & (p < alpha)).sum()),
                "cases": int(ok.sum()),
            }
        return out

    def marks(self, oracle: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Where the best values are, as the paper marks them; ties are all marked.

        Returns
        -------
        underline, bold : (rows, query conditions) bool arrays
            The best single reference per query (the paper underlines it) and the best
            multi-reference method (bold). With ``oracle`` both get a last all-False
            row for the oracle row of :meth:`frame` (a ceiling, never a method).
        """
        values = self.recall.to_numpy()
        underline = np.zeros(values.shape, dtype=bool)
        bold = np.zeros(values.shape, dtype=bool)
        index = list(self.recall.index)
        for rows, mask, best in (
            (self.single_rows, underline, self.best_single),
            (self.multi_rows, bold, self.best_multi),
        ):
            for r in rows:
                i = index.index(r)
                mask[i] = values[i] == best.to_numpy()  # NaN compares False
        if oracle:
            underline = np.vstack([underline, np.zeros((1, underline.shape[1]), dtype=bool)])
            bold = np.vstack([bold, np.zeros((1, bold.shape[1]), dtype=bool)])
        return underline, bold

    # -- data views (the formatted views are in hopslite.report.multi_reference) ------
    def frame(self, oracle: bool = False):
        """The recall DataFrame, with the oracle appended as a last row :data:`ORACLE_ROW` if asked."""
        pd = optional_import("pandas")

        if not oracle:
            return self.recall
        row = self.oracle.reindex(self.recall.columns).rename(ORACLE_ROW).to_frame().T
        frame = pd.concat([self.recall, row])
        frame.index.name = self.recall.index.name
        return frame

    def to_csv(self, path: str | os.PathLike | None = None) -> str | None:
        """The recall DataFrame as CSV at full precision (NaN as an empty field).

        Returns the text when ``path`` is None, else writes the file and returns None.
        ``pandas.read_csv(path, index_col=0)`` reads it back.
        """
        text = self.recall.to_csv()
        if path is None:
            return text
        with open(path, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)
        return None

    def __repr__(self) -> str:
        frame = self.recall.to_string(float_format=lambda v: f"{v:.1f}", na_rep="-")
        return f"{type(self).__name__}(n={self.n}, tolerance={self.tolerance})\n{frame}\n{self.caption()}"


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
