"""The paper's gains of HOPS per descriptor, and whether they follow the dimension.

Everything here is computed from the paper's published cells
(:data:`hopslite.experiments.paper.MULTI_REFERENCE`, its Tables 1-3): for each dataset
and descriptor, the mean Recall@1 gain of HOPS over the best single reference, and the
comparison of the smallest descriptors (512-D) with the larger ones that the chapter on
random vectors uses to ask whether bundling capacity limits small descriptors.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from .._optional import optional_import
from . import paper, scaling

if TYPE_CHECKING:  # annotations only; pandas is imported when a table is made
    import pandas as pd

__all__ = [
    "DATASET_NAMES",
    "hops_gains",
    "GainsByDimension",
    "gains_by_dimension",
    "gains_against_dimension_and_baseline",
]

#: How the book names the paper's three multi-reference datasets.
DATASET_NAMES = {"robotcar": "RobotCar", "nordland": "Nordland", "sfu": "SFU-Mountain"}


def hops_gains() -> pd.DataFrame:
    """One row per dataset and descriptor of the paper's Tables 1-3.

    The gains of :func:`hopslite.experiments.scaling.paper_hops_gains`, as columns, with
    the number of reference sets fused.

    Returns
    -------
    DataFrame with columns
        ``dataset`` (key of :data:`paper.MULTI_REFERENCE`), ``descriptor``, ``dim`` (its
        dimension), ``K`` (the largest number of reference sets fused for one query
        condition), ``gain`` (mean over the query conditions of HOPS's Recall@1 minus the
        best single reference's, in points) and ``best_single`` (mean best single-reference
        Recall@1, %).

    Examples
    --------
    >>> g = hops_gains()
    >>> row = g[(g.dataset == "robotcar") & (g.descriptor == "NetVLAD")].iloc[0]
    >>> int(row.dim), int(row.K), round(float(row.gain), 1)
    (4096, 5, 10.9)
    """
    gains = scaling.paper_hops_gains().reset_index()
    fused = []
    for dataset, descriptor in zip(gains.dataset, gains.descriptor):
        references, queries, _ = paper.single_reference_matrix(dataset, descriptor)
        fused.append(max(len(set(references) - {q}) for q in queries))
    return gains.assign(K=fused)


class GainsByDimension(NamedTuple):
    """Whether the smallest descriptors gain least from HOPS, per dataset (see
    :func:`gains_by_dimension`)."""

    smallest_dim: int
    #: dataset -> (pairs where the smallest-dimension descriptor gains more, pairs compared)
    wins: dict
    #: dataset -> the descriptor with the largest gain
    largest_gain: dict
    #: True when, on every dataset, the largest gain is that of the descriptor with the
    #: lowest best-single-reference recall
    largest_gain_has_most_headroom: bool

    @property
    def total(self) -> tuple[int, int]:
        """(wins, pairs) summed over the datasets."""
        return (sum(w for w, _ in self.wins.values()), sum(p for _, p in self.wins.values()))


def gains_by_dimension(gains: pd.DataFrame) -> GainsByDimension:
    """Compare every smallest-dimension descriptor with every larger one, per dataset.

    Parameters
    ----------
    gains : DataFrame
        As returned by :func:`hops_gains` (columns dataset, descriptor, dim, gain,
        best_single).

    Returns
    -------
    GainsByDimension

    Raises
    ------
    ValueError
        When a column is missing, or no dataset has descriptors of two dimensions.

    Examples
    --------
    >>> v = gains_by_dimension(hops_gains())
    >>> v.smallest_dim, v.wins["robotcar"]
    (512, (0, 8))
    """
    missing = {"dataset", "descriptor", "dim", "gain", "best_single"} - set(gains.columns)
    if missing:
        raise ValueError(f"gains lacks the columns {sorted(missing)}")
    smallest = int(gains["dim"].min())
    wins, largest = {}, {}
    for dataset, group in gains.groupby("dataset", sort=False):
        small = group.loc[group["dim"] == smallest, "gain"].to_numpy()
        large = group.loc[group["dim"] > smallest, "gain"].to_numpy()
        if small.size and large.size:
            wins[dataset] = (int((small[:, None] > large[None, :]).sum()), small.size * large.size)
        largest[dataset] = group.loc[group["gain"].idxmax(), "descriptor"]
    if not wins:
        raise ValueError("no dataset has descriptors of two dimensions: nothing to compare")
    headroom = all(
        gains.loc[(gains.dataset == d) & (gains.descriptor == top), "best_single"].iloc[0]
        == gains.loc[gains.dataset == d, "best_single"].min()
        for d, top in largest.items()
    )
    return GainsByDimension(smallest, wins, largest, bool(headroom))


def gains_against_dimension_and_baseline(gains: pd.DataFrame) -> pd.DataFrame:
    """Per dataset: do the smallest descriptors gain least, and does the baseline order the gains?

    Parameters
    ----------
    gains : DataFrame
        As returned by :func:`hops_gains` (columns dataset, descriptor, dim, gain,
        best_single).

    Returns
    -------
    DataFrame indexed by dataset, with columns
        ``more_than_both`` and ``less_than_both`` (how many larger descriptors gain more,
        or less, than every smallest-dimension one), ``larger`` (how many larger
        descriptors there are), ``least`` (the smallest ones gain least of all),
        ``baselines_inside`` (and their baselines lie strictly inside the larger ones'
        range), ``rank_correlation`` (Spearman, gain against best single recall),
        ``falls_with_baseline`` (that correlation is -1), and ``counterexample``: the
        descriptor with the largest gain among those that start higher *and* gain more than
        every smallest one ("" when there is none).

    Examples
    --------
    >>> t = gains_against_dimension_and_baseline(hops_gains())
    >>> int(t.loc["robotcar", "more_than_both"]), t.loc["robotcar", "counterexample"]
    (4, 'SALAD')
    """
    pd = optional_import("pandas")
    missing = {"dataset", "descriptor", "dim", "gain", "best_single"} - set(gains.columns)
    if missing:
        raise ValueError(f"gains lacks the columns {sorted(missing)}")
    smallest = gains["dim"].min()
    rows = {}
    for dataset, t in gains.groupby("dataset", sort=False):
        low, high = t[t["dim"] == smallest], t[t["dim"] > smallest]
        if low.empty or high.empty:
            raise ValueError(f"{dataset} lacks descriptors of two dimensions")
        more = int((high["gain"].to_numpy()[:, None] > low["gain"].to_numpy()).all(axis=1).sum())
        less = int((high["gain"].to_numpy()[:, None] < low["gain"].to_numpy()).all(axis=1).sum())
        inside = bool(
            high["best_single"].min() < low["best_single"].min()
            and low["best_single"].max() < high["best_single"].max()
        )
        rank = float(t["gain"].corr(t["best_single"], method="spearman"))
        above = t[(t["best_single"] > low["best_single"].max()) & (t["gain"] > low["gain"].max())]
        rows[dataset] = {
            "more_than_both": more,
            "less_than_both": less,
            "larger": len(high),
            "least": more == len(high),
            "baselines_inside": inside,
            "rank_correlation": rank,
            "falls_with_baseline": bool(np.isclose(rank, -1)),
            "counterexample": above.loc[above["gain"].idxmax(), "descriptor"]
            if len(above)
            else "",
        }
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("dataset")
