"""Figures of the cost chapter (``scaling_cost``): capacity, query time, memory on paper.

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) from the tables that
:mod:`hopslite.experiments.chapters.scaling_cost` and
:func:`hopslite.experiments.scaling.extrapolate` return, and returns it; the chapter
shows it with ``plt.show()``. Nothing here computes a result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS

__all__ = ["capacity_figure", "timing_figure", "memory_figure"]


def _plt():
    return optional_import("matplotlib.pyplot")


def capacity_figure(points, lines, capacity: Mapping[int, float], colors: Sequence[str] = ()):
    """Members recognised by their bundle against K: theory (lines), simulation (points).

    Parameters
    ----------
    points, lines : DataFrame
        Columns ``dim``, ``n_sets``, ``recall`` (a fraction), as returned by
        :func:`hopslite.experiments.chapters.scaling_cost.capacity_curves`.
    capacity : mapping dim -> K*, drawn as a dotted vertical per dimension.
    colors : one colour per dimension (default: pooling's colour, then HOPS's).

    Returns
    -------
    The matplotlib Figure (one panel, log-2 K axis).
    """
    plt = _plt()
    colors = list(colors) or [METHOD_COLORS["pooling"], HOPS_COLOR]
    fig, ax = plt.subplots()
    for (n, line), color in zip(lines.groupby("dim", sort=False), colors):
        point = points[points["dim"] == n]
        ax.plot(line["n_sets"], 100 * line["recall"], color=color, label=f"theory, n = {n}")
        ax.plot(
            point["n_sets"], 100 * point["recall"], "o", color=color, label=f"simulation, n = {n}"
        )
        ax.axvline(capacity[n], ls=":", color=color)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("K, unrelated vectors per bundle")
    ax.set_ylabel("members recognised among 100 bundles (%)")
    ax.legend()
    fig.tight_layout()
    return fig


#: Marker, line style and marker size of each timed method: the baselines' times are
#: close, so pooling's open squares are drawn around dmat's triangles.
_TIMING_STYLES = {
    "hops": ("o-", 6, None),
    "pooling": ("s--", 10, "none"),
    "dmat mean": ("^:", 6, None),
}


def timing_figure(by_k, by_m, names: Mapping[str, str]):
    """Query time against K (left) and against M (right), log-log, one line per method.

    Parameters
    ----------
    by_k, by_m : DataFrame
        Rows of :func:`hopslite.experiments.scaling.time_maps` (``method``, ``n_sets``,
        ``n_places``, ``ms_per_query``), at one M (left) and at one K (right).
    names : mapping method -> label, in the legend's order; the label is also the key
        of :data:`~hopslite.report.plotting.METHOD_COLORS`.

    Returns
    -------
    The matplotlib Figure (two panels sharing the time axis, one legend below).
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.4, 4.4), sharey=True, layout="constrained")
    for method, label in names.items():
        fmt, ms, mfc = _TIMING_STYLES[method]
        color = METHOD_COLORS[label]
        for ax, df, x in [(axes[0], by_k, "n_sets"), (axes[1], by_m, "n_places")]:
            d = df[df["method"] == method]
            ax.plot(
                d[x],
                d["ms_per_query"],
                fmt,
                ms=ms,
                mfc=mfc or color,
                color=color,
                label=label if ax is axes[0] else None,
            )
    m = by_k["n_places"].iloc[0]
    axes[0].set_xlabel(f"K, reference sets (M = {m:,})")
    axes[1].set_xlabel(f"M, places (K = {by_m['n_sets'].iloc[0]})")
    for ax in axes:
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
    axes[0].set_ylabel("query time (ms per query)")
    fig.legend(loc="outside lower center", ncol=3)
    return fig


def memory_figure(
    ext,
    *,
    dims: Sequence[int] = (512, 4096, 10752),
    pooled_sets: int = 10,
    machine_gib: tuple[float, float] = (24, 64),
    hops: str = "HOPS (any K) / single",
    pooled: str = "pooling or dmat",
):
    """Extrapolated memory against M, float32 (left) and 1-bit codes (right).

    Colour is the method (HOPS at K = 1, the pooled map at ``pooled_sets``), line style
    the dimension (dotted, dashed, solid for ``dims``); the grey band is the memory of
    one machine, ``machine_gib``.

    Parameters
    ----------
    ext : DataFrame
        :func:`hopslite.experiments.scaling.extrapolate`'s rows, its ``method`` column
        renamed to ``hops`` and ``pooled``.

    Returns
    -------
    The matplotlib Figure (two panels sharing the memory axis, one legend below).
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.4, 5.2), sharey=True, layout="constrained")
    dash = dict(zip(dims, [":", "--", "-"]))
    for ax, code in zip(axes, ["float32", "1-bit"]):
        for method, color in [(hops, HOPS_COLOR), (pooled, METHOD_COLORS["pooling"])]:
            k = 1 if method == hops else pooled_sets
            for d, ls in dash.items():
                sel = ext[
                    (ext.method == method)
                    & (ext.code == code)
                    & (ext.n_sets == k)
                    & (ext.dim == d)
                ]
                label = f"{method.split(' (')[0]}{'' if k == 1 else f', K = {k}'}, {d:,} D"
                ax.plot(
                    sel.n_places,
                    sel.memory_gib,
                    ls=ls,
                    lw=2,
                    color=color,
                    label=label if ax is axes[0] else None,
                )
        lo, hi = machine_gib
        band = f"one machine, {lo:g}-{hi:g} GiB" if ax is axes[0] else None
        ax.axhspan(lo, hi, color="k", alpha=0.1, label=band)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(code)
        ax.set_xlabel("M, places")
    axes[0].set_ylabel("stored descriptors (GiB)")
    fig.legend(loc="outside lower center", ncol=2)
    return fig
