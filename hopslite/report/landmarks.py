"""Figures of the landmarks chapter (``landmarks``): the landmarks' photographs, memory.

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) and returns it; the chapter
shows it with ``plt.show()``. The numbers come from
:mod:`hopslite.experiments.landmarks` and :mod:`hopslite.experiments.chapters.landmarks`.
"""

from __future__ import annotations

from collections.abc import Sequence

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS

__all__ = ["examples_figure", "memory_figure"]


def examples_figure(ref_images, ref_labels, query_images, query_labels, landmarks: Sequence[int]):
    """A few landmarks, one per row: five of their references and their query.

    Parameters
    ----------
    ref_images, query_images : (N, H, W, 3) and (Q, H, W, 3) images
    ref_labels, query_labels : (N,) and (Q,) landmark labels
    landmarks : the labels to show (each with five references and a query)

    Returns
    -------
    The matplotlib figure: one row per landmark, six panels (the query's title in the
    HOPS colour), 9.4 in wide and 1.6 in high per row.
    """
    plt = optional_import("matplotlib.pyplot")
    fig, axes = plt.subplots(
        len(landmarks), 6, figsize=(9.4, round(1.6 * len(landmarks), 2)), squeeze=False
    )
    for ax_row, label in zip(axes, landmarks):
        views = list(ref_images[ref_labels == label][:5]) + [
            query_images[query_labels == label][0]
        ]
        for j, (ax, image) in enumerate(zip(ax_row, views)):
            ax.imshow(image)
            ax.set_title(
                "query" if j == 5 else f"reference {j + 1}",
                color=HOPS_COLOR if j == 5 else "black",
            )
            ax.set_axis_off()
        ax_row[0].text(
            -0.1,
            0.5,
            f"landmark {label}",
            transform=ax_row[0].transAxes,
            rotation=90,
            va="center",
            ha="right",
        )
    fig.tight_layout()
    return fig


def memory_figure(points, table):
    """Recall@1 against memory: the projected references, the HOPS set and the full set.

    Parameters
    ----------
    points : DataFrame from :func:`hopslite.experiments.chapters.landmarks.memory_sweep`
    table : DataFrame from :func:`hopslite.experiments.landmarks.compression_table`, with the
        rows ``HOPS, one per landmark`` and ``all references``

    Returns
    -------
    The matplotlib figure: one panel, memory on a log axis, one legend.
    """
    plt = optional_import("matplotlib.pyplot")
    fig, ax = plt.subplots()
    ax.semilogx(
        points["memory_mib"],
        points["recall@1"],
        "o-",
        color=METHOD_COLORS["single"],
        label="all references, Gaussian projection",
    )
    for name, color, marker in [
        ("HOPS, one per landmark", HOPS_COLOR, "s"),
        ("all references", "black", "^"),
    ]:
        ax.plot(
            table.loc[name, "memory_mib"],
            table.loc[name, "recall@1"],
            marker,
            color=color,
            ms=9,
            label=name,
        )
    ax.set_xlabel("memory of the reference set (MiB, float32)")
    ax.set_ylabel("Recall@1 (%)")
    ax.legend()
    fig.tight_layout()
    return fig
