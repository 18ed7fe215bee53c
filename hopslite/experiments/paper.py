"""The paper's published numbers (Malone et al., ICCV 2025, and its supplementary).

Everything in this module is the paper's, not this book's: the numbers are read from
``paper.json`` beside this module, which ``tools/paper_tables.py`` writes from the paper's
LaTeX (do not edit it by hand; ``tests/test_paper.py`` checks the two agree). Recall@1 and
accuracies are percentages; ``None`` marks a cell the paper leaves empty (a set is never
its own query).

- :data:`MULTI_REFERENCE`: Tables 1 (RobotCar), 2 (Nordland) and 3 (SFU-Mountain):
  ``MULTI_REFERENCE[dataset]["recall"][descriptor][row][query]``, rows being the single
  reference conditions, then ``"dmat mean"``, ``"pooling"`` and ``"hops"``;
- :data:`WIN_COUNTS`: the counts the captions of Tables 1-3 state (HOPS better than the
  best single reference; better than the other multi-reference methods), as
  ``{dataset: (vs best single, vs multi)}``;
- :data:`SYNTHETIC`: Table 4 (SALAD on RobotCar, sunny and three augmentations of it);
- :data:`LANDMARKS`: supplementary Table 8 (SALAD on Google Landmarks v2 micro; the
  original references' dimension, printed 8488, is SALAD's 8448);
- :data:`IDENTIFICATION`: supplementary Table 9 (SALAD, accuracy per query set), as
  ``{method: {(dataset, query): accuracy}}``;
- :data:`AGGREGATION`: supplementary Table 10 (MixVPR on RobotCar, every aggregation rule).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

#: Where the numbers are: shipped with the package (``[tool.setuptools.package-data]``).
DATA_FILE = Path(__file__).with_name("paper.json")

_TABLES = json.loads(DATA_FILE.read_text(encoding="utf-8"))

MULTI_REFERENCE = _TABLES["multi_reference"]

WIN_COUNTS = {dataset: tuple(counts) for dataset, counts in _TABLES["win_counts"].items()}

SYNTHETIC = _TABLES["synthetic"]

LANDMARKS = _TABLES["landmarks"]

IDENTIFICATION = {
    method: {
        (dataset, query): value
        for dataset, cells in per_dataset.items()
        for query, value in cells.items()
    }
    for method, per_dataset in _TABLES["identification"].items()
}

AGGREGATION = _TABLES["aggregation"]

MULTI_ROWS = tuple(_TABLES["multi_rows"])


def single_reference_matrix(
    dataset: str, descriptor: str
) -> tuple[list[str], list[str], np.ndarray]:
    """The single-reference block of one of Tables 1-3 as a matrix.

    Parameters
    ----------
    dataset : {"robotcar", "nordland", "sfu"}
    descriptor : str
        A column group of the table, e.g. ``"NetVLAD"`` or ``"SALAD"``.

    Returns
    -------
    references : list of R str
        The rows (reference conditions), in the paper's order.
    queries : list of Q str
        The columns (query conditions), in the paper's order.
    recall : (R, Q) float64 array
        Recall@1 in percent; NaN where the paper has no value (reference = query).

    Examples
    --------
    >>> refs, queries, r = single_reference_matrix("nordland", "NetVLAD")
    >>> refs[:2], queries[:2], float(r[refs.index("summer"), queries.index("winter")])
    (['fall', 'spring'], ['fall', 'spring'], 15.5)
    """
    if dataset not in MULTI_REFERENCE:
        raise ValueError(f"dataset must be one of {sorted(MULTI_REFERENCE)}; got {dataset!r}")
    table = MULTI_REFERENCE[dataset]
    if descriptor not in table["recall"]:
        raise ValueError(f"descriptor must be one of {list(table['recall'])}; got {descriptor!r}")
    rows = table["recall"][descriptor]
    references = [r for r in rows if r not in MULTI_ROWS]
    queries = list(table["queries"])
    recall = np.array(
        [[np.nan if rows[r][q] is None else rows[r][q] for q in queries] for r in references],
        dtype=np.float64,
    )
    return references, queries, recall


def single_reference_rmse(
    measured, dataset: str, descriptor: str = "NetVLAD"
) -> tuple[float, int]:
    """Root-mean-square difference between measured and published single-reference Recall@1.

    Parameters
    ----------
    measured : mapping (reference, query) -> float
        Recall@1 in percent of one reference condition against one query condition.
    dataset, descriptor : as for :func:`single_reference_matrix`

    Returns
    -------
    rmse : float
        In percentage points, over the cells that both the paper and ``measured`` have.
    cells : int
        How many cells entered it.

    Examples
    --------
    >>> measured = {("summer", "winter"): 19.5, ("winter", "summer"): 7.9}  # paper: 15.5, 11.9
    >>> rmse, cells = single_reference_rmse(measured, "nordland")
    >>> round(rmse, 3), cells
    (4.0, 2)
    """
    references, queries, paper = single_reference_matrix(dataset, descriptor)
    diffs = [
        float(value) - paper[references.index(r), queries.index(q)]
        for (r, q), value in measured.items()
        if r in references
        and q in queries
        and not np.isnan(paper[references.index(r), queries.index(q)])
    ]
    if not diffs:
        raise ValueError(
            f"measured has no (reference, query) cell that {dataset} {descriptor} has; "
            f"the paper's references are {references}, its queries {queries}"
        )
    return float(np.sqrt(np.mean(np.square(diffs)))), len(diffs)
