"""Figures of the multi-reference comparison: recall per method, and HOPS's differences.

- :func:`recall_bars`: one panel per table (e.g. per descriptor), Recall@n of the best
  single reference set, dMat mean, pooling and HOPS per query condition, as grouped
  bars, with the oracle ceiling as a tick (:data:`ORACLE_COLOR`);
- :func:`difference_dots`: one panel per compared side, HOPS minus that side per cell
  (points), filled where the difference is significant after Holm's correction over
  the panel's cells, hollow where not;
- :func:`book_and_paper_gains`: HOPS's two gains per query condition, the book's (filled
  circles) beside the paper's (open squares), from
  :func:`hopslite.experiments.chapters.findings.paper_comparison`.

Colours come from :data:`hopslite.report.plotting.METHOD_COLORS`; the data from
:mod:`hopslite.experiments.tables` and :mod:`hopslite.experiments.verdicts`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .._optional import optional_import
from .plotting import BEST_SINGLE, HOPS_COLOR, METHOD_COLORS, PALETTE

__all__ = ["recall_bars", "difference_dots", "book_and_paper_gains", "BAR_ROWS", "ORACLE_COLOR"]

#: Colour of the oracle ticks (vermillion: no method of the bars has it).
ORACLE_COLOR = PALETTE[3]

#: The bars of :func:`recall_bars`, in order: the paper's rows, the best single set first.
BAR_ROWS = (BEST_SINGLE, "dMat mean", "Pooling", "HOPS")


def recall_bars(
    tables: Mapping[str, object], *, rows=BAR_ROWS, oracle: bool = True, ylabel: str | None = None
):
    """Grouped bars of Recall@n per query condition, one panel per table.

    Parameters
    ----------
    tables : mapping {panel title: MultiReferenceTable}
        One to four tables; panels are laid out in rows of two.
    rows : sequence of str
        The bars: ``BEST_SINGLE`` (``"best single"``) or rows of the tables.
    oracle : bool
        Mark each query's oracle (a perfect per-query choice of one reference set).
    ylabel : str, optional
        Default ``"Recall@n (%)"``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = optional_import("matplotlib.pyplot")

    if not 1 <= len(tables) <= 4:
        raise ValueError(f"tables must hold 1 to 4 tables; got {len(tables)}")
    ncols = min(2, len(tables))
    nrows = -(-len(tables) // ncols)
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(6.9, 3.0 * nrows + 0.6),
        sharey=True,
        layout="constrained",
        squeeze=False,
    )
    width = 0.8 / len(rows)
    for ax, (title, table) in zip(axes.flat, tables.items()):
        queries = list(table.recall.columns)
        x = np.arange(len(queries))
        for k, row in enumerate(rows):
            values = table.best_single if row == BEST_SINGLE else table.recall.loc[row]
            ax.bar(
                x + (k - (len(rows) - 1) / 2) * width,
                values[queries].to_numpy(),
                width,
                color=METHOD_COLORS.get(row, PALETTE[k]),
                label=row,
                edgecolor="white",
                linewidth=0.5,
            )
        if oracle:
            ax.scatter(
                x,
                table.oracle[queries].to_numpy(),
                marker="_",
                s=600,
                color=ORACLE_COLOR,
                linewidths=2.5,
                label="oracle",
                zorder=3,
            )
        ax.set_xticks(x, [q.replace("_", " ") for q in queries])
        ax.set_title(title)
        ax.set_ylim(0, 100)
        ax.grid(axis="x", visible=False)
    for ax in list(axes.flat)[len(tables) :]:
        ax.set_visible(False)
    # the panels share their bars' colours and meaning: one legend, below them all
    handles = dict(zip(*reversed(axes.flat[0].get_legend_handles_labels())))
    order = [r for r in rows] + (["oracle"] if oracle else [])
    fig.legend([handles[k] for k in order], order, loc="outside lower center", ncols=len(order))
    n = next(iter(tables.values())).n
    for ax in axes[:, 0]:
        ax.set_ylabel(ylabel or f"Recall@{n} (%)")
    return fig


def difference_dots(
    panels: Mapping[str, object], *, alpha: float = 0.05, xlabel: str = "Recall@1 points"
):
    """HOPS minus the compared side per cell, significant cells filled (Holm per panel).

    Parameters
    ----------
    panels : mapping {panel title: DataFrame}
        Rows of :func:`hopslite.experiments.verdicts.paired_differences`, one per cell,
        with a label per row in the index (e.g. ``"urban: night"``); every panel the
        same rows in the same order (they share the y axis). Holm's correction runs
        over each panel's cells.
    alpha : float
        Family-wise level for the filled markers.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = optional_import("matplotlib.pyplot")
    from ..metrics import holm

    if not 1 <= len(panels) <= 3:
        raise ValueError(f"panels must hold 1 to 3 panels; got {len(panels)}")
    frames = list(panels.values())
    labels = [str(i) for i in frames[0].index]
    if any([str(i) for i in f.index] != labels for f in frames):
        raise ValueError(
            "every panel must have the same rows in the same order (they share the y axis)"
        )
    height = max(3.0, 0.26 * len(labels) + 2.0)
    fig, axes = plt.subplots(
        1, len(panels), figsize=(6.9, height), sharey=True, layout="constrained", squeeze=False
    )
    y = np.arange(len(labels))
    for ax, (title, frame) in zip(axes[0], panels.items()):
        points = frame["points"].to_numpy(dtype=float)
        significant = holm(frame["p"].to_numpy(dtype=float)) < alpha
        ax.axvline(0, color="0.4", lw=1)
        ax.scatter(
            points[significant],
            y[significant],
            color=HOPS_COLOR,
            s=40,
            zorder=3,
            label=f"significant (Holm, {int(np.isfinite(frame['p']).sum())} tests)",
        )
        ax.scatter(
            points[~significant],
            y[~significant],
            facecolors="none",
            edgecolors=HOPS_COLOR,
            s=40,
            zorder=3,
            label="not significant",
        )
        ax.set_title(title)
        ax.set_xlabel(xlabel)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), fontsize=9, ncols=1)
    axes[0, 0].set_yticks(y, labels)
    axes[0, 0].invert_yaxis()
    return fig


def book_and_paper_gains(comparison, *, paper_label: str = "paper (NetVLAD)"):
    """HOPS minus the best single set and minus the best other multi-reference method.

    Parameters
    ----------
    comparison : pandas.DataFrame
        :func:`hopslite.experiments.chapters.findings.paper_comparison`: index (world, query),
        columns (source, method) with sources ``"book"`` and ``"paper"``.
    paper_label : str
        Legend entry of the paper's points.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels sharing the rows; one legend below them (same markers in both).
    """
    plt = optional_import("matplotlib.pyplot")

    labels = [f"{w} {q}" for w, q in comparison.index]
    y = np.arange(len(labels))
    fig, axes = plt.subplots(
        1, 2, figsize=(6.9, max(3.0, 0.26 * len(labels) + 1.6)), sharey=True, layout="constrained"
    )
    panels = (
        (["best single"], "HOPS minus best single"),
        (["dMat mean", "Pooling"], "HOPS minus best other\nmulti-reference method"),
    )
    for ax, (other, title) in zip(axes, panels):
        for source, marker, colour, face, label in (
            ("book", "o", HOPS_COLOR, HOPS_COLOR, "book (world)"),
            ("paper", "s", PALETTE[1], "none", paper_label),
        ):
            side = comparison[source]
            gain = side["HOPS"] - side[other].max(axis=1)
            ax.scatter(
                gain, y, marker=marker, edgecolors=colour, facecolors=face, s=36, label=label
            )
        ax.axvline(0, color="0.4", lw=1)
        ax.set_title(title)
        ax.set_xlabel("Recall@1 points")
    axes[0].set_yticks(y, labels)
    axes[0].invert_yaxis()
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncols=2)
    return fig
