"""The projection chapter's verdicts: two implementations compared, the real descriptor's test.

Each function reads what the chapter has computed and returns the words (and numbers)
its prose quotes, so that every sentence stays true when the worlds change:

- :func:`implementations_text`: whether `hopslite`'s and scikit-learn's Gaussian
  projections give the same Recall@1, from the difference of their means in standard
  errors per dimension;
- :func:`gardens_point_outcome`: HOPS and the best single set of the stored HDC-DELF
  descriptors of Gardens Point at a reduced dimension, against the committed prediction.
"""

from __future__ import annotations

__all__ = ["implementations_text", "gardens_point_outcome"]


def implementations_text(z) -> str:
    """The sentences on the two implementations' Recall@1 after projection.

    Parameters
    ----------
    z : pandas Series indexed by the projected dimension
        The difference of the two implementations' mean Recall@1 divided by its standard
        error (a :math:`t` statistic), one per dimension.

    Returns
    -------
    str: Markdown (between two newlines) citing the table ``tab-proj-sklearn-recall``:
    the dimensions at which ``|z|`` reaches 2 (or that none does), the largest magnitude,
    the signs, and the verdict ("agree within their seed-to-seed spread" when ``|z| < 2``
    everywhere, else "differ by more than their spread would explain at some dimension").
    """
    if len(z) == 0:
        raise ValueError("z is empty: give one t statistic per projected dimension")
    within = bool((z.abs() < 2).all())
    where = (
        "less than two standard errors at every dimension"
        if within
        else "two standard errors or more at "
        + ", ".join(str(o) for o in z.index[z.abs() >= 2])
        + " dimensions"
    )
    signs = ", ".join("+" if v > 0 else "-" for v in z)
    dims = ", ".join(str(o) for o in z.index)
    verdict = (
        "agree within their seed-to-seed spread"
        if within
        else "differ by more than their spread would explain at some dimension"
    )
    return (
        "\n{numref}`tab-proj-sklearn-recall`: Recall@1 in % (`urban`, `dusk` queries, `sunny` "
        f"references, default\ndescriptor). The difference of the means is {where}\n(largest "
        f"magnitude {z.abs().max():.2f}; signs {signs} for {dims}\ndimensions). Two samples of "
        "one distribution give a $t$ statistic of magnitude above 2 about one time in twenty, "
        f"so\nthe two implementations {verdict}.\nFrom here on we use `hl.gaussian_projection`, "
        "as the paper does.\n"
    )


def gardens_point_outcome(
    mean_recall=None, *, query: str = "night_right", dim: int = 1024, full: int = 4096
) -> dict:
    """HOPS at ``dim`` dimensions against the best single set, on Gardens Point's HDC-DELF.

    Parameters
    ----------
    mean_recall : pandas Series indexed by (query, method, dim), Recall@1 in % (mean over
        the seeds of :func:`~hopslite.experiments.reduction.projection_sweep`), or None
        when Gardens Point is not installed
    query : the query condition the prediction is about
    dim, full : the reduced and the native dimension

    Returns
    -------
    dict with ``outcome`` (two sentences: HOPS at ``dim``, then the best single set at
    ``dim`` and at ``full`` and the verdict; without data, what the section would show)
    and ``verdict`` ("holds" when HOPS at ``dim`` reaches both, "does not hold", or None).
    """
    if mean_recall is None:
        outcome = (
            "With Gardens Point installed (`python -m data_scripts.get_dataset gardens-point`), "
            "this section projects its stored 4096-D HDC-DELF descriptors and compares HOPS with "
            "a single set."
        )
        return {"outcome": outcome, "verdict": None}
    hops, single, single_full = (
        mean_recall[(query, m, o)]
        for m, o in [("HOPS", dim), ("best single", dim), ("best single", full)]
    )
    verdict = "holds" if hops >= max(single, single_full) else "does not hold"
    outcome = (
        f"HOPS at {dim} D finds {hops:.1f} % of the `{query}` queries. The best single set finds "
        f"{single:.1f} % at the same dimension and {single_full:.1f} % at {full} D: the "
        f"prediction {verdict}."
    )
    return {"outcome": outcome, "verdict": verdict}
