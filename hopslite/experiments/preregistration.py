"""The predictions committed before any multi-reference result on Gardens Point.

``docs/preregistration/gardens_point.md`` in the repository holds them, written from the
single-reference matrices and the regime map before any multi-reference method was run on
`gardens-point`. A chapter that shows one of these results quotes the prediction beside
its outcome (:func:`hopslite.report.prose.prediction_box`); the texts are copied here
verbatim, one paragraph each, because an installed package does not ship the repository's
``docs`` folder (``tests/test_preregistration.py`` checks them against the file).
"""

from __future__ import annotations

__all__ = ["GARDENS_POINT", "GARDENS_POINT_URL", "gardens_point_prediction"]

#: Where the predictions are committed, on the repository's main branch.
GARDENS_POINT_URL = (
    "https://github.com/hopslite/hops-book/blob/main/docs/preregistration/gardens_point.md"
)

#: Item number -> the prediction, as committed (Markdown, whitespace joined to single spaces).
GARDENS_POINT = {
    1: (
        "**HOPS against the best single reference**: HOPS >= best single in all 6 cells, "
        "strictly higher in at least 4. The largest gain is on the `day_left` queries, for "
        "both descriptors (the lowest best single, the most room)."
    ),
    2: ("**HOPS against pooling**: HOPS >= pooling in at least 4 of the 6 cells."),
    3: ("**HOPS against dMat mean**: within 3 points in every cell."),
    4: (
        "**Pooling is the weakest multi-reference method** (below HOPS and dMat mean) in at "
        "least 4 of the 6 cells."
    ),
    5: (
        "**Significance**: of the 6 McNemar tests of HOPS against pooling, with Holm's "
        "correction over the 6, at least 1 is significant at 0.05 in favour of HOPS; none in "
        "favour of pooling."
    ),
    6: (
        "**Oracle** (per query, the better of the two single sets): above HOPS in at least 4 of 6."
    ),
    7: (
        "**Synthetic references from one real day traverse** (paper Table 4 on real images; "
        "default extractor): for the `night_right` queries, HOPS of `day_right` and its "
        "synthetic copies (the book's augmentations) gains at most 3 points over `day_right` "
        "alone, and less than HOPS of `day_right` with the real `day_left`."
    ),
    8: (
        "**Projection of a real 4096-D descriptor** (paper Fig. 4 question; HDC-DELF): for "
        "the `night_right` queries, the HOPS signature of `day_left` and `day_right` "
        "projected to 1024 dimensions is at least as good as the best single set projected to "
        "1024 dimensions, and at least as good as the best single set at its full 4096 "
        "dimensions."
    ),
    9: (
        "**Dataset identification** among the real sets (`gardens-point`, `nordland-mini`, "
        "`corridor`, default extractor, one signature per dataset bundled from its reference "
        "conditions, queries from another condition): accuracy at least 95 %."
    ),
}


def gardens_point_prediction(item: int) -> tuple[str, str]:
    """The committed prediction number ``item`` and a Markdown link to where it is committed.

    Examples
    --------
    >>> text, source = gardens_point_prediction(9)
    >>> text.startswith("**Dataset identification**")
    True
    >>> source.endswith("item 9")
    True
    """
    if isinstance(item, bool) or not isinstance(item, int) or item not in GARDENS_POINT:
        raise ValueError(f"item must be one of {sorted(GARDENS_POINT)}; got {item!r}")
    return GARDENS_POINT[
        item
    ], f"[docs/preregistration/gardens_point.md]({GARDENS_POINT_URL}), item {item}"
