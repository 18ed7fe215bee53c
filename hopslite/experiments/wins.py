"""Win counts beyond one table: the paper's own tables, and one protocol over several seeds.

- :func:`paper_table`: the paper's published Tables 1-3 as a
  :class:`~hopslite.experiments.tables.MultiReferenceTable`, so that its numbers go
  through the same win counts as the book's;
- :func:`multi_seed_wins`: a table repeated over world seeds, with the spread of the win
  counts and how many of the deciding differences are significant (McNemar).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .._optional import optional_import
from ..maps import method_label
from .tables import MultiReferenceTable, multi_reference_table

__all__ = ["paper_table", "multi_seed_wins", "MultiSeedWins", "SEED_MEASURES"]


# -- the paper's own tables ----------------------------------------------------------
def paper_table(dataset: str, descriptor: str) -> MultiReferenceTable:
    """The paper's published table of one dataset and descriptor, as a MultiReferenceTable.

    Lets the paper's numbers go through the same win counts as the book's
    (``paper_table("robotcar", "NetVLAD").win_counts("win")``). The rows are the single
    reference conditions, then ``"dMat mean"``, ``"Pooling"`` and ``"HOPS"``; the
    columns the paper's query conditions. No per-query hits (the paper gives none),
    so :meth:`MultiReferenceTable.paired_tests` does not apply; the oracle is NaN.

    Parameters
    ----------
    dataset : str
        A key of :data:`hopslite.experiments.paper.MULTI_REFERENCE` (``"robotcar"``,
        ``"nordland"``, ``"sfu"``).
    descriptor : str
        One of that table's descriptors (``"NetVLAD"``, ``"SALAD"``, ...).
    """
    pd = optional_import("pandas")
    from . import paper

    if dataset not in paper.MULTI_REFERENCE:
        raise ValueError(f"dataset must be one of {list(paper.MULTI_REFERENCE)}; got {dataset!r}")
    spec = paper.MULTI_REFERENCE[dataset]
    if descriptor not in spec["recall"]:
        raise ValueError(
            f"descriptor must be one of {list(spec['recall'])} for {dataset!r}; got {descriptor!r}"
        )
    rows = spec["recall"][descriptor]
    singles = [r for r in rows if r not in paper.MULTI_ROWS]
    multi = [method_label(m) for m in paper.MULTI_ROWS]
    recall = pd.DataFrame(
        {label: rows[r] for label, r in zip(singles + multi, singles + list(paper.MULTI_ROWS))},
        dtype=float,
    ).T[spec["queries"]]
    recall.index.name, recall.columns.name = "reference", "query"
    oracle = pd.Series(np.nan, index=recall.columns, name="oracle", dtype=float)
    return MultiReferenceTable(
        recall,
        single_rows=singles,
        multi_rows=multi,
        oracle=oracle,
        n=1,
        tolerance=spec["tolerance"],
    )


# -- win counts over seeds -------------------------------------------------------------
#: Columns of :attr:`MultiSeedWins.per_seed` for each comparison (the first level).
SEED_MEASURES = (
    "wins (ties win)",
    "wins (strict)",
    "significant wins",
    "significant losses",
    "cases",
)


class MultiSeedWins:
    """Win counts of one table protocol on several seeds; made by :func:`multi_seed_wins`.

    Attributes
    ----------
    per_seed : pandas.DataFrame (seeds, (comparison, measure))
        Index: the seeds. Columns: a MultiIndex, the comparison
        (``"hops_vs_best_single"``, ``"hops_vs_other_multi"``) then the measure of
        :data:`SEED_MEASURES`: wins counting ties as wins (the paper's captions),
        strict wins, wins with McNemar p < alpha, losses with p < alpha, and cases.
    tables : dict {seed: MultiReferenceTable}
    alpha : float
    """

    def __init__(self, per_seed, tables, alpha):
        self.per_seed = per_seed
        self.tables = tables
        self.alpha = alpha

    @property
    def spread(self):
        """pandas.DataFrame (["min", "max", "mean"], columns of :attr:`per_seed`)."""
        return self.per_seed.agg(["min", "max", "mean"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(alpha={self.alpha}, seeds={list(self.tables)})\n{self.per_seed}"


def multi_seed_wins(
    descriptors, seeds: Sequence[int] | None = None, *, alpha: float = 0.05, **table_kwargs
) -> MultiSeedWins:
    """HOPS win counts per seed, under both tie conventions, with their significance.

    Parameters
    ----------
    descriptors : callable, mapping or sequence
        ``descriptors(seed)`` returning a mapping {condition: (M, D)} (then ``seeds``
        is required); or a mapping {seed: such a mapping}; or a sequence of such
        mappings (seeds 0, 1, ... unless ``seeds`` names them). A seed's entry may
        also be a :class:`MultiReferenceTable` already computed (e.g. the seed a
        chapter has just tabled): it is used as it is, ``table_kwargs`` aside.
    seeds : sequence of int, optional
        The seeds, in order; with a mapping, a subset of its keys.
    alpha : float
        Significance level of the McNemar tests, in (0, 1).
    **table_kwargs
        Passed to :func:`multi_reference_table` for every seed (``tolerance``,
        ``n``, ``methods``, ``queries``, ``references``).

    Returns
    -------
    MultiSeedWins
        ``per_seed`` (one row per seed), ``spread`` (min/max/mean) and the tables.

    Examples
    --------
    >>> import numpy as np
    >>> def views(seed):
    ...     rng = np.random.default_rng(seed)
    ...     places = rng.standard_normal((60, 8))
    ...     return {c: places + rng.standard_normal((60, 8)) for c in "abc"}
    >>> result = multi_seed_wins(views, seeds=[0, 1])
    >>> list(result.per_seed.index), list(result.spread.index)
    ([0, 1], ['min', 'max', 'mean'])
    """
    pd = optional_import("pandas")

    if callable(descriptors):
        if seeds is None:
            raise ValueError(
                "seeds is required when descriptors is a callable seed -> descriptors"
            )
        seeds = list(seeds)
        get = descriptors
    elif isinstance(descriptors, Mapping):
        seeds = list(descriptors) if seeds is None else list(seeds)
        missing = [sd for sd in seeds if sd not in descriptors]
        if missing:
            raise ValueError(
                f"seeds {missing} are not keys of descriptors (keys: {list(descriptors)})"
            )
        get = descriptors.__getitem__
    elif isinstance(descriptors, Sequence) and not isinstance(descriptors, str):
        given = list(descriptors)
        seeds = list(range(len(given))) if seeds is None else list(seeds)
        if len(seeds) != len(given):
            raise ValueError(
                f"seeds has {len(seeds)} entries; expected {len(given)}, one per descriptor dict"
            )
        get = dict(zip(seeds, given)).__getitem__
    else:
        raise TypeError(
            "descriptors must be a callable seed -> {condition: array}, a mapping "
            f"{{seed: {{condition: array}}}} or a sequence of such mappings; got {type(descriptors).__name__}"
        )
    if not seeds:
        raise ValueError("seeds is empty; give at least one seed")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds lists a seed twice: {seeds}")
    tables, records = {}, {}
    for seed in seeds:
        entry = get(seed)
        t = (
            entry
            if isinstance(entry, MultiReferenceTable)
            else multi_reference_table(entry, **table_kwargs)
        )
        ties, strict = t.win_counts("win"), t.win_counts("loss")
        if not ties:
            raise ValueError(
                "the tables have no win counts: methods must include 'hops' and "
                "'single' or another multi-reference method"
            )
        significant = t.significant_wins(alpha)
        rec = {}
        for key in ties:
            rec.update(
                {
                    (key, "wins (ties win)"): ties[key][0],
                    (key, "wins (strict)"): strict[key][0],
                    (key, "significant wins"): significant[key]["wins"],
                    (key, "significant losses"): significant[key]["losses"],
                    (key, "cases"): ties[key][1],
                }
            )
        tables[seed], records[seed] = t, rec
    per_seed = pd.DataFrame.from_dict(records, orient="index")
    per_seed.columns = pd.MultiIndex.from_tuples(per_seed.columns, names=["comparison", "measure"])
    per_seed.index.name = "seed"
    return MultiSeedWins(per_seed, tables, alpha)
