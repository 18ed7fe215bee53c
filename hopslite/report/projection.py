"""Figures of the projection chapter (``projection``): Recall@1 against the projected dimension.

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) from the rows of
:func:`hopslite.experiments.reduction.projection_sweep` (or ``refined_sweep``), one
panel per query set drawn by :func:`hopslite.report.plotting.plot_projection_sweep`,
and returns it; the chapter shows it with ``plt.show()``.
"""

from __future__ import annotations

from collections.abc import Sequence

from .._optional import optional_import
from .plotting import plot_projection_sweep

__all__ = ["sweep_figure", "gardens_point_figure"]


def sweep_figure(sweep, *, ticks: Sequence[int] = (32, 128, 512, 2560)):
    """One panel per (dataset, query) of ``sweep``, three per row, and one legend panel.

    Parameters
    ----------
    sweep : DataFrame with the columns ``dataset``, ``query``, ``method``, ``reference``
        (the best single set's name), ``dim``, ``seed`` and ``recall``
    ticks : the dimensions labelled on every panel's x axis

    Returns
    -------
    The matplotlib figure: at least three rows of three panels (2.4 x 3 in each), each
    titled with its query set and best single set, the legend in the last panel, the
    panels left over blank.
    """
    plt = optional_import("matplotlib.pyplot")
    panels = list(sweep.groupby(["dataset", "query"], sort=False).groups)
    rows = max(3, -(-(len(panels) + 1) // 3))  # one panel kept free for the legend
    fig, axes = plt.subplots(rows, 3, figsize=(7.2, 3 * rows), layout="constrained")
    for ax, (dataset, query) in zip(axes.flat, panels):
        part = sweep[(sweep["dataset"] == dataset) & (sweep["query"] == query)]
        plot_projection_sweep(ax, part, ticks=list(ticks))
        best = part.loc[part["method"] == "best single", "reference"].iloc[0]
        ax.set_title(f"{dataset}: {query} queries\n(best single: {best})")
    for ax in axes.flat[len(panels) :]:
        ax.set_axis_off()
    # one legend, clear of data
    axes.flat[-1].legend(*axes.flat[0].get_legend_handles_labels(), loc="center")
    fig.supylabel("Recall@1 (%)")
    fig.supxlabel("projected dimension o")
    return fig


def gardens_point_figure(
    sweep, queries: Sequence[str], *, ticks: Sequence[int] = (64, 256, 1024, 4096)
):
    """One panel per query condition of a single dataset's sweep, side by side.

    Parameters
    ----------
    sweep : DataFrame of one dataset (columns ``query``, ``method``, ``dim``, ``seed``,
        ``recall``, ``full_dim``)
    queries : the query conditions, one panel each (in this order)
    ticks : the dimensions labelled on the x axes; the last is the native dimension

    Returns
    -------
    The matplotlib figure: one row of panels (9 x 3.6 in for three) sharing the y axis,
    each with its own legend.
    """
    plt = optional_import("matplotlib.pyplot")
    queries = list(queries)
    fig, axes = plt.subplots(
        1,
        len(queries),
        figsize=(3 * len(queries), 3.6),
        sharey=True,
        layout="constrained",
        squeeze=False,
    )
    for ax, query in zip(axes[0], queries):
        plot_projection_sweep(
            ax,
            sweep[sweep["query"] == query],
            ticks=list(ticks),
            full_label=f"best single, {ticks[-1]} D",
        )
        ax.set(title=f"{query} queries", xlabel="projected dimension o")
        ax.legend(loc="lower right", fontsize=9)
    axes[0, 0].set_ylabel("Recall@1 (%)")
    return fig
