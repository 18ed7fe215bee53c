"""Figures of the identification chapter (``identification``): where the queries go.

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) and returns it; the chapter
shows it with ``plt.show()``. The numbers come from
:mod:`hopslite.experiments.chapters.identification`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS, heatmap

__all__ = ["confusion_figure", "cosine_violins"]


def confusion_figure(assigned):
    """The confusion of the signature classifier as an annotated heat map.

    Parameters
    ----------
    assigned : DataFrame
        % of each query set's descriptors (rows) assigned to each dataset (columns), as
        :func:`hopslite.experiments.chapters.identification.signature_confusion` gives it.

    Returns
    -------
    The matplotlib figure: one row per query set, one column per dataset signature, at
    least 6.5 in high and 0.3 in per row.
    """
    plt = optional_import("matplotlib.pyplot")
    fig, ax = plt.subplots(figsize=(6.5, max(6.5, 0.3 * len(assigned) + 1.5)))
    heatmap(
        assigned.to_numpy(),
        list(assigned.index),
        list(assigned.columns),
        ax=ax,
        fmt="{:.0f}",
        vmin=0,
        vmax=100,
        colorbar_label="queries assigned (%)",
    )
    ax.set_xlabel("predicted dataset (most similar signature)")
    ax.set_ylabel("query set (left out of its signature)")
    fig.tight_layout()
    return fig


def cosine_violins(pooled: Mapping[str, object], names: Sequence[str]):
    """The cosines of every query to every signature, one panel per query dataset.

    Parameters
    ----------
    pooled : dataset -> (queries, S) cosines to the S signatures of ``names``, as
        :func:`hopslite.experiments.chapters.identification.cosines_by_dataset` gives them
    names : the datasets, in the order of the cosines' columns

    Returns
    -------
    The matplotlib figure: three panels per row, one violin per signature, the query's
    own dataset in the HOPS colour and the others in the single-reference grey.
    """
    plt = optional_import("matplotlib.pyplot")
    names = list(names)
    n_rows = -(-len(names) // 3)  # three panels per row
    fig, axes = plt.subplots(n_rows, 3, figsize=(9, 3.9 * n_rows), sharey=True, squeeze=False)
    for ax in axes.flat[len(names) :]:
        ax.set_axis_off()
    for ax, name in zip(axes.flat, names):
        c = pooled[name]
        parts = ax.violinplot([c[:, s] for s in range(len(names))], showextrema=False, widths=0.8)
        for s, body in enumerate(parts["bodies"]):
            body.set_facecolor(HOPS_COLOR if names[s] == name else METHOD_COLORS["single"])
            body.set_alpha(0.7)
        ax.set_xticks(range(1, len(names) + 1), names, rotation=60, ha="right")
        ax.set_title(f"queries from {name}")
        ax.set_xlabel("signature of")
    for ax in axes[:, 0]:
        ax.set_ylabel("cosine similarity")
    fig.tight_layout()
    return fig
