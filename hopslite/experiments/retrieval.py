"""Place recognition as retrieval: curves and examples built on the ranking and Recall@N.

The paper (section 3.1) matches a query descriptor against M reference descriptors and
returns the most similar ones; section 4.1 scores the ranked lists with Recall@N and a
frame tolerance. Ranking lives in :mod:`hopslite.maps` and Recall@N in
:mod:`hopslite.metrics`; this module adds what a chapter needs around them:

- :func:`recall_curve` - Recall@N for many N at once (a curve against N);
- :func:`recall_vs_tolerance` - Recall@N as the frame tolerance grows;
- :func:`offset_profile` - mean similarity between a query and the references a
  given number of frames away (the band around the diagonal of a similarity matrix);
- :func:`pick_examples` - seeded choice of correctly and wrongly matched queries for
  a qualitative figure;
- :func:`matrix_cells` and :func:`world_matrix_findings` - what the single-reference
  matrices of the three procedural worlds say (night, seasons, asymmetry);
- :func:`paper_agreement` - where the worlds' single-reference cells sit against the
  paper's NetVLAD and SALAD cells.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validation import check_int, check_matrix, check_positive_int, check_seed
from ..metrics import match_errors, recall_at_n

if TYPE_CHECKING:  # annotations only
    import pandas as pd

__all__ = [
    "recall_curve",
    "recall_vs_tolerance",
    "offset_profile",
    "pick_examples",
    "matrix_cells",
    "world_matrix_findings",
    "paper_agreement",
]


def _int_list(values, name: str, *, minimum: int) -> list[int]:
    """``values`` (int or sequence of ints) as a non-empty list of ints >= minimum."""
    if isinstance(values, (str, bytes)):
        raise TypeError(f"{name} must be an integer or a sequence of integers; got {values!r}")
    if np.isscalar(values):
        vals = [values]
    elif isinstance(values, np.ndarray):
        if values.ndim != 1:
            raise ValueError(
                f"{name} must be an integer or a 1-D sequence; got shape {values.shape}"
            )
        vals = list(values)
    elif not hasattr(values, "__iter__"):
        raise TypeError(f"{name} must be an integer or a sequence of integers; got {values!r}")
    else:
        vals = list(values)
    if not vals:
        raise ValueError(f"{name} is empty; give at least one value")
    out = []
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"{name} must hold integers; got {v!r}")
        if v < minimum:
            raise ValueError(f"{name} must hold values >= {minimum}; got {int(v)}")
        out.append(int(v))
    return out


def recall_curve(ranked_places, true_places, ns, tolerance: int = 0) -> np.ndarray:
    """Recall@N for every N in ``ns``, as an array (a thin wrapper of ``recall_at_n``).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Place indices per query, best first (``ReferenceMap.rank(queries, k)``).
    true_places : array-like (Q,) of int
    ns : int or sequence of int
        Each N between 1 and k.
    tolerance : int
        Frames of slack, >= 0.

    Returns
    -------
    (len(ns),) float64 array of fractions in [0, 1], in the order of ``ns``.
    """
    ns = _int_list(ns, "ns", minimum=1)
    recall = recall_at_n(ranked_places, true_places, n=ns, tolerance=tolerance)
    return np.array([recall[v] for v in ns], dtype=np.float64)


def recall_vs_tolerance(ranked_places, true_places, tolerances, n: int = 1) -> np.ndarray:
    """Recall@n for every frame tolerance in ``tolerances``.

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int, k >= n
    true_places : array-like (Q,) of int
    tolerances : int or sequence of int, each >= 0
    n : int
        The N of Recall@N.

    Returns
    -------
    (len(tolerances),) float64 array of fractions in [0, 1], non-decreasing in the
    tolerance.
    """
    tolerances = _int_list(tolerances, "tolerances", minimum=0)
    n = check_positive_int(n, "n")
    return np.array(
        [recall_at_n(ranked_places, true_places, n=n, tolerance=t)[n] for t in tolerances],
        dtype=np.float64,
    )


def offset_profile(similarity, offsets) -> np.ndarray:
    """Mean similarity between query i and reference i + o, for every offset o.

    For aligned sequences (query i and reference i show the same place) the profile
    peaks at o = 0; its width is the band around the diagonal of the similarity
    matrix that neighbouring, overlapping frames produce.

    Parameters
    ----------
    similarity : array-like (Q, M)
        ``similarity[i, j]`` compares query i with reference j (e.g.
        ``cosine_similarity(queries, references)``).
    offsets : int or sequence of int
        Frame offsets o (negative: references before the query's place), each with
        ``-Q < o < M``.

    Returns
    -------
    (len(offsets),) float64 array: the mean of ``similarity[i, i + o]`` over every i
    where both indices exist.
    """
    s = check_matrix(similarity, "similarity", dtype=np.float64)
    q, m = s.shape
    offsets = _int_list(offsets, "offsets", minimum=-(q - 1))
    too_far = [o for o in offsets if o >= m]
    if too_far:
        raise ValueError(f"offsets must be < {m} (the number of references); got {too_far[0]}")
    return np.array([np.diagonal(s, offset=o).mean() for o in offsets], dtype=np.float64)


def pick_examples(
    ranked_places, true_places, tolerance: int, n_correct: int, n_wrong: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """Choose, at random but reproducibly, queries whose best match is right or wrong.

    A query is correct when its top-ranked place is within ``tolerance`` frames of its
    true place (the Recall@1 criterion of :func:`hopslite.recall_at_n`).

    Parameters
    ----------
    ranked_places : array-like (Q, k) of int
        Only the first column (the best match) is used.
    true_places : array-like (Q,) of int
    tolerance : int
        Frames of slack, >= 0.
    n_correct, n_wrong : int
        How many correct and wrong queries to draw (>= 0, not both 0), without
        replacement.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    indices : (n_correct + n_wrong,) int64 array
        Query indices: the correct ones first, then the wrong ones, each group in
        increasing order.
    correct : (n_correct + n_wrong,) bool array
        Whether each chosen query is correct.

    Raises
    ------
    ValueError
        Fewer correct (or wrong) queries exist than requested.
    """
    errors = match_errors(ranked_places, true_places)  # validates both arguments
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, np.integer)):
        raise TypeError(f"tolerance must be an integer number of frames; got {tolerance!r}")
    if tolerance < 0:
        raise ValueError(f"tolerance must be >= 0; got {tolerance}")
    n_correct = check_int(n_correct, "n_correct", minimum=0)
    n_wrong = check_int(n_wrong, "n_wrong", minimum=0)
    if n_correct + n_wrong == 0:
        raise ValueError("n_correct and n_wrong are both 0; ask for at least one example")
    is_correct = np.abs(errors) <= tolerance
    rng = np.random.default_rng(check_seed(seed))
    chosen = []
    for want, pool, what in (
        (n_correct, np.flatnonzero(is_correct), "correct"),
        (n_wrong, np.flatnonzero(~is_correct), "wrong"),
    ):
        if want > pool.size:
            raise ValueError(
                f"asked for {want} {what} queries but only {pool.size} of {errors.size} are {what} "
                f"(tolerance {tolerance})"
            )
        chosen.append(np.sort(rng.choice(pool, size=want, replace=False)).astype(np.int64))
    indices = np.concatenate(chosen)
    return indices, is_correct[indices]


def matrix_cells(matrix: pd.DataFrame, rows, cols) -> list[float]:
    """The defined cells ``matrix.loc[r, c]`` for r in ``rows``, c in ``cols``, r != c.

    Examples
    --------
    >>> import pandas as pd
    >>> m = pd.DataFrame([[np.nan, 1.0], [2.0, np.nan]], index=["a", "b"], columns=["a", "b"])
    >>> matrix_cells(m, ["a", "b"], ["a", "b"])
    [1.0, 2.0]
    """
    missing = [x for x in [*rows, *cols] if x not in matrix.index and x not in matrix.columns]
    if missing:
        raise ValueError(f"conditions {missing} are not in the matrix ({list(matrix.index)})")
    return [
        float(matrix.loc[a, b])
        for a in rows
        for b in cols
        if a != b and not np.isnan(matrix.loc[a, b])
    ]


def world_matrix_findings(
    urban: pd.DataFrame,
    railway: pd.DataFrame,
    forest: pd.DataFrame,
    *,
    daylight=("sunny", "overcast", "overcast2", "rain"),
) -> dict:
    """What the single-reference Recall@1 matrices of the three worlds show.

    Parameters
    ----------
    urban, railway, forest : DataFrame
        Recall@1 (%) with reference conditions as rows and query conditions as columns
        (``hl.multi_reference_table(..., methods=("single",)).recall``); urban and forest
        have a ``night`` condition, urban a ``dusk`` one.
    daylight : sequence of str
        The urban daytime conditions.

    Returns
    -------
    dict
        ``night_urban``, ``day_urban``, ``dusk_urban`` (urban cells with night, among the
        daylight conditions, with dusk but not night), ``night_forest``;
        ``night_hardest`` (every urban night cell below every daylight one);
        ``weakest_forest`` (the daytime forest condition with the lowest mean cell) and
        ``weakest_forest_cells``; ``best_seasons`` (the railway pair with the highest sum of
        both directions), ``worst_seasons`` (the lowest single cell, as (reference, query)),
        ``winter`` (every railway cell with winter) and ``seasons`` (every railway cell).
    """
    needs = [("urban", urban, ["night", "dusk", *daylight]), ("forest", forest, ["night"])]
    for name, m, needed in needs:
        absent = [c for c in needed if c not in m.index]
        if absent:
            raise ValueError(f"the {name} matrix lacks the conditions {absent}")
    night_urban = matrix_cells(urban, ["night"], urban.columns) + matrix_cells(
        urban, urban.index, ["night"]
    )
    day_urban = matrix_cells(urban, daylight, daylight)
    no_night = urban.columns.drop("night")
    dusk_urban = matrix_cells(urban, ["dusk"], no_night) + matrix_cells(urban, no_night, ["dusk"])
    night_forest = matrix_cells(forest, ["night"], forest.columns) + matrix_cells(
        forest, forest.index, ["night"]
    )
    day_f = [x for x in forest.index if x != "night"]

    def both(x):
        return matrix_cells(forest, [x], day_f) + matrix_cells(forest, day_f, [x])

    weakest = min(day_f, key=lambda x: np.mean(both(x)))
    seasons = {
        (a, b): float(railway.loc[a, b]) for a in railway.index for b in railway.columns if a != b
    }
    return {
        "night_urban": night_urban,
        "day_urban": day_urban,
        "dusk_urban": dusk_urban,
        "night_forest": night_forest,
        "night_hardest": bool(max(night_urban) < min(day_urban)),
        "weakest_forest": weakest,
        "weakest_forest_cells": both(weakest),
        "best_seasons": max(seasons, key=lambda k: seasons[k] + seasons[k[::-1]]),
        "worst_seasons": min(seasons, key=seasons.get),
        "winter": [v for k, v in seasons.items() if "winter" in k],
        "seasons": seasons,
    }


def paper_agreement(
    table: pd.DataFrame,
    *,
    book: str = "this book",
    low: str = "paper NetVLAD",
    high: str = "paper SALAD",
) -> dict:
    """Where the book's single-reference cells sit against the paper's two networks.

    Parameters
    ----------
    table : DataFrame
        Indexed by (reference, query) with the columns ``book``, ``low`` and ``high``
        (Recall@1, %), and the cells (sunny, overcast2), (sunny, dusk), (sunny, night),
        (spring, summer), (summer, fall), (summer, winter), (winter, summer), (dry, dusk)
        and (dry, jan).

    Returns
    -------
    dict
        ``night_closer_to`` ("NetVLAD" or "SALAD": which network the book's sunny-night cell
        is nearer), ``day_between`` (how many of the two urban daytime cells lie between the
        networks) and ``day_cells`` (2), ``winter_weakest`` (True when both summer-winter
        pairs are below spring-summer and summer-fall in the book), ``winter_above_netvlad``
        (both winter pairs above NetVLAD), ``fall_below_netvlad`` and ``forest_position`` (a
        phrase: between NetVLAD and SALAD, below NetVLAD, above SALAD or not consistently
        between the two networks).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"paper NetVLAD": [79.1, 25.5, 9.8, 35.2, 61.1, 15.5, 11.9, 43.9, 25.5],
    ...                   "paper SALAD": [88.6, 73.6, 70.5, 76.8, 80.0, 71.1, 69.3, 99.0, 92.5],
    ...                   "this book": [72.1, 21.4, 10.7, 32.8, 49.9, 14.5, 24.5, 36.9, 25.2]},
    ...                  index=pd.MultiIndex.from_tuples([("sunny", "overcast2"), ("sunny", "dusk"), ("sunny", "night"),
    ...                         ("spring", "summer"), ("summer", "fall"), ("summer", "winter"),
    ...                         ("winter", "summer"), ("dry", "dusk"), ("dry", "jan")]))
    >>> a = paper_agreement(t)
    >>> a["night_closer_to"], a["day_between"], a["forest_position"]
    ('NetVLAD', 0, 'below NetVLAD')
    """
    missing = {book, low, high} - set(table.columns)
    if missing:
        raise ValueError(f"table lacks the columns {sorted(missing)}")
    b, net, sal = table[book], table[low], table[high]
    day = [("sunny", "overcast2"), ("sunny", "dusk")]
    winter = [("summer", "winter"), ("winter", "summer")]
    forest = [("dry", "dusk"), ("dry", "jan")]
    night = ("sunny", "night")
    position = (
        "between NetVLAD and SALAD"
        if all(net[k] < b[k] < sal[k] for k in forest)
        else "below NetVLAD"
        if all(b[k] < net[k] for k in forest)
        else "above SALAD"
        if all(b[k] > sal[k] for k in forest)
        else "not consistently between the two networks"
    )
    return {
        "night_closer_to": (
            "NetVLAD" if abs(b[night] - net[night]) < abs(b[night] - sal[night]) else "SALAD"
        ),
        "day_between": int(
            sum(bool(min(net[k], sal[k]) <= b[k] <= max(net[k], sal[k])) for k in day)
        ),
        "day_cells": len(day),
        "winter_weakest": bool(
            max(b[k] for k in winter) < min(b[("spring", "summer")], b[("summer", "fall")])
        ),
        "winter_above_netvlad": bool(all(b[k] > net[k] for k in winter)),
        "fall_below_netvlad": bool(b[("summer", "fall")] < net[("summer", "fall")]),
        "forest_position": position,
    }
