"""The multi-reference table as a result: its recall, win counts, paired tests and marks.

A :class:`MultiReferenceTable` holds Recall@n of every single reference set and every
multi-reference method per query condition, with the per-query hits behind each cell
(:func:`hopslite.experiments.tables.multi_reference_table` computes it). From these it
derives the best single reference per query, the oracle a perfect reference-set
selector would reach, the win counts of the paper's captions under either tie
convention, McNemar tests of HOPS against the rows that decide its wins, and which
cells the paper marks (underlined, bold); it keeps the rows of a subset of methods and
queries, and writes CSV itself. :mod:`hopslite.report.multi_reference` writes it as
Markdown, LaTeX (booktabs) or a pandas Styler. :func:`check_table_methods` reads the
method names a table's rows are given by.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .._optional import optional_import
from .._validation import check_condition_names
from ..maps import METHODS, method_key, method_label

__all__ = ["MultiReferenceTable", "check_table_methods", "ORACLE_ROW"]

#: Label of the optional last row of :meth:`MultiReferenceTable.frame` (and of
#: ``hopslite.report.multi_reference.styled`` and ``to_markdown``): the oracle ceiling.
ORACLE_ROW = "oracle (any single)"


def check_table_methods(methods) -> list[str]:
    """The method keys of a table's rows, in order, from the names a user gives.

    ``methods`` is a string or a sequence of strings: ``"single"`` or any
    multi-reference method of :data:`hopslite.maps.METHODS`, by key or label (as
    :func:`hopslite.maps.method_key` reads them). Used by
    :func:`~hopslite.experiments.tables.multi_reference_table` and
    :meth:`MultiReferenceTable.subset`.

    Raises
    ------
    TypeError
        A name is not a string.
    ValueError
        An unknown method, a method without ``scores_from_similarities``, a method
        listed twice, or no method at all.

    Examples
    --------
    >>> check_table_methods(["single", "dMat-mean", "HOPS"])
    ['single', 'dmat mean', 'hops']
    """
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


class MultiReferenceTable:
    """Recall@n of single and multi-reference maps per query condition.

    Made by :func:`~hopslite.experiments.tables.multi_reference_table`; not usually built by hand.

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
            Method names as for :func:`~hopslite.experiments.tables.multi_reference_table` (``"single"`` may be
            listed and is ignored); each must be a row of this table. Default: all.
        queries : sequence of str, optional
            Query conditions (columns) to keep, in the given order. Default: all.
        """
        if methods is None:
            wanted = list(self.multi_rows)
        else:
            wanted = [method_label(m) for m in check_table_methods(methods) if m != "single"]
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

    def to_record(self) -> dict:
        """The table as JSON-serialisable data; :meth:`from_record` rebuilds it exactly.

        Recalls and oracle values are floats (NaN kept), the per-query hit masks are
        packed bits in hex. What the result cache of :func:`multi_reference_table`
        stores.
        """
        return {
            "rows": list(self.recall.index),
            "queries": list(self.recall.columns),
            "recall": self.recall.to_numpy().tolist(),
            "oracle": self.oracle.reindex(self.recall.columns).tolist(),
            "single_rows": self.single_rows,
            "multi_rows": self.multi_rows,
            "n": self.n,
            "tolerance": self.tolerance,
            "hits": {
                row: {q: [len(h), np.packbits(h).tobytes().hex()] for q, h in by_query.items()}
                for row, by_query in self.hits.items()
            },
        }

    @classmethod
    def from_record(cls, record: dict) -> MultiReferenceTable:
        """The table :meth:`to_record` wrote (KeyError, TypeError or ValueError if malformed)."""
        pd = optional_import("pandas")
        rows, queries = list(record["rows"]), list(record["queries"])
        values = np.array(record["recall"], dtype=float).reshape(len(rows), len(queries))
        recall = pd.DataFrame(
            values, index=pd.Index(rows, name="reference"), columns=pd.Index(queries, name="query")
        )
        oracle = pd.Series(
            np.array(record["oracle"], dtype=float), index=recall.columns, name="oracle"
        )
        hits = {
            row: {
                q: np.unpackbits(np.frombuffer(bytes.fromhex(bits), dtype=np.uint8))[
                    : int(length)
                ].astype(bool)
                for q, (length, bits) in by_query.items()
            }
            for row, by_query in record["hits"].items()
        }
        return cls(
            recall,
            single_rows=record["single_rows"],
            multi_rows=record["multi_rows"],
            oracle=oracle,
            n=int(record["n"]),
            tolerance=int(record["tolerance"]),
            hits=hits,
        )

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
