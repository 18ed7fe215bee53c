"""Figures and boxes of the fusion and regimes chapters (``hops_fusion``, ``hops_regimes``).

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) and returns it; the chapters
show it with ``plt.show()``. Every panel has its own legend unless all panels plot
the same groups, and no colour means two things in one figure.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS, PALETTE, palette

__all__ = [
    "fusion_curves_figure",
    "fusion_overview_figure",
    "error_density_figure",
    "variant_gaps_figure",
    "regime_model_figure",
    "regime_measured_figure",
    "pooling_repair_figure",
    "prediction_box",
]

#: Colours beyond :data:`PALETTE` for figures with more lines than it has (Tol's wine, indigo).
_EXTRA = ["#882255", "#332288"]
_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*", "h", "<", ">"]


def _plt():
    return optional_import("matplotlib.pyplot")


def fusion_curves_figure(progress: Mapping[str, object], queries: Sequence[str]):
    """One panel per query: HOPS of the first n sets, the best single among them, the set added."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(9.4, 6.6), sharey=True, layout="constrained")
    for ax, q in zip(axes.flat, queries):
        p = progress[q]
        ax.plot(p.index, p["hops"], "o-", color=HOPS_COLOR, label="HOPS of the first n sets")
        ax.plot(
            p.index,
            p["best_single"],
            "s--",
            color=METHOD_COLORS["best single"],
            ms=4,
            label="best single set among them",
        )
        ax.plot(
            p.index,
            p["single"],
            "x",
            color=METHOD_COLORS["single"],
            label="the set added at step n",
        )
        ax.set_xticks(p.index, [f"+{a}" for a in p["added"]], rotation=35, ha="right")
        ax.set_title(f"query: {q}")
    for ax in axes[:, 0]:
        ax.set_ylabel("Recall@1 (%)")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=3)
    return fig


def fusion_overview_figure(
    progress: Mapping[str, Mapping[str, object]], titles: Mapping[str, str]
):
    """One panel per world, one line per query condition; colours and markers never repeat."""
    plt = _plt()
    colors = PALETTE[1:] + [PALETTE[0]] + _EXTRA
    fig, axes = plt.subplots(
        1, len(progress), figsize=(9.2, 5.0), sharey=True, layout="constrained"
    )
    i = 0
    for ax, (world, curves) in zip(np.atleast_1d(axes), progress.items()):
        for q, p in curves.items():
            ax.plot(
                p.index,
                p["hops"],
                marker=_MARKERS[i % len(_MARKERS)],
                color=colors[i % len(colors)],
                ms=5,
                label=q,
            )
            i += 1
        ax.set_xticks(range(1, max(len(p) for p in curves.values()) + 1))
        ax.set_xlabel("reference sets fused (paper's order)")
        ax.set_title(titles.get(world, world))
        ax.legend(title="query", loc="upper left", ncol=2)
    np.atleast_1d(axes)[0].set_ylabel("HOPS Recall@1 (%)")
    return fig


def error_density_figure(errors: Mapping[str, Mapping[str, np.ndarray]], limit: int = 10):
    """Per query panel: the fraction of queries at each top-match error, log scale."""
    from ..experiments.frame_errors import error_histogram

    plt = _plt()
    fig, axes = plt.subplots(1, len(errors), figsize=(9.4, 4.0), sharey=True, layout="constrained")
    for ax, (q, pair) in zip(np.atleast_1d(axes), errors.items()):
        for (label, e), color, style in zip(
            pair.items(), [METHOD_COLORS["best single"], HOPS_COLOR], ["--", "-"]
        ):
            offsets, density, _ = error_histogram(e, limit=limit)
            ax.step(offsets, density, style, where="mid", color=color, label=label)
        ax.set_yscale("log")
        ax.set_ylim(5e-4, 8)  # room above the peak for the legend
        ax.set_title(f"query: {q}")
        ax.set_xlabel("top-match error (frames)")
        ax.legend(loc="upper left", fontsize=9)
    np.atleast_1d(axes)[0].set_ylabel("fraction of queries")
    return fig


def variant_gaps_figure(
    results, *, against: str = "pooling", variants: Sequence[str] | None = None
):
    """HOPS minus ``against`` per query condition (x) and world variant (marker), one panel per world.

    ``results`` is :func:`hopslite.experiments.identifiability.study`'s frame; the
    marks of a variant with several draws are its draws.
    """
    plt = _plt()
    worlds = list(dict.fromkeys(results["world"]))
    variants = list(variants or dict.fromkeys(results["variant"]))
    colors = palette(len(variants))
    fig, axes = plt.subplots(
        len(worlds), 1, figsize=(9.0, 2.9 * len(worlds) + 0.6), layout="constrained"
    )
    for ax, world in zip(np.atleast_1d(axes), worlds):
        rows = results[results["world"] == world]
        queries = list(dict.fromkeys(rows["query"]))
        for j, (variant, color) in enumerate(zip(variants, colors)):
            sel = rows[rows["variant"] == variant]
            x = (
                np.array([queries.index(q) for q in sel["query"]])
                + (j - (len(variants) - 1) / 2) * 0.11
            )
            ax.plot(
                x,
                sel["hops"] - sel[against],
                _MARKERS[j],
                color=color,
                ms=6,
                mfc="none",
                mew=1.5,
                label=variant,
            )
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(range(len(queries)), queries)
        ax.set_title(world)
        ax.set_ylabel(f"HOPS minus {against}\n(points)")
    fig.legend(
        *np.atleast_1d(axes)[0].get_legend_handles_labels(), loc="outside lower center", ncol=3
    )
    return fig


def regime_model_figure(model, spread, values: Mapping[str, Sequence], labels: Mapping[str, str]):
    """One panel per factor of the regime model: HOPS minus pooling with its spread over seeds."""
    plt = _plt()
    fig, axes = plt.subplots(2, 3, figsize=(9.4, 6.0), sharey=True, layout="constrained")
    for ax, factor in zip(axes.flat, values):
        gap = model.loc[factor, "hops - pooling"].sort_index()  # lines run along the x axis
        sd = spread.loc[factor, "hops - pooling"].reindex(gap.index)
        x = np.asarray(gap.index, dtype=float)
        ax.errorbar(x, gap.to_numpy(), yerr=sd.to_numpy(), fmt="o-", color=HOPS_COLOR, capsize=3)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xlabel(labels[factor])
        if factor == "d_eff":
            ax.set_xscale("log", base=2)
    for ax in axes[:, 0]:
        ax.set_ylabel("HOPS minus pooling\n(points of Recall@1)")
    return fig


def regime_measured_figure(model, points, axes_labels: Mapping[str, str]):
    """The model's sweep points (grey) and the worlds' query conditions on each diagnostic.

    ``points`` has columns ``label`` (world and variant), the diagnostics of
    ``axes_labels`` and ``"hops - pooling"``; every panel plots the same groups, so
    the figure has one legend.
    """
    plt = _plt()
    groups = list(dict.fromkeys(points["label"]))
    colors = (PALETTE + _EXTRA)[: len(groups)]
    fig, axes = plt.subplots(2, 2, figsize=(9.4, 7.8), sharey=True, layout="constrained")
    for ax, (col, label) in zip(axes.flat, axes_labels.items()):
        ax.plot(
            model[col],
            model["hops - pooling"],
            ".",
            color="0.6",
            label="model sweeps (all factors)",
        )
        for j, g in enumerate(groups):
            sel = points[points["label"] == g]
            ax.plot(
                sel[col],
                sel["hops - pooling"],
                _MARKERS[j % len(_MARKERS)],
                color=colors[j],
                label=g,
                mfc="none",
                mew=1.5,
            )
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xlabel(label)
    for ax in axes[:, 0]:
        ax.set_ylabel("HOPS minus pooling\n(points of Recall@1)")
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="outside lower center", ncol=2)
    return fig


def pooling_repair_figure(recall, methods: Sequence[str]):
    """Grouped bars: Recall@1 of ``methods`` (rows of ``recall``) per query condition (columns)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(9.0, 4.2), layout="constrained")
    queries = list(recall.columns)
    width = 0.8 / len(methods)
    colors = [
        METHOD_COLORS.get(m, c)
        for m, c in zip(methods, ["#999999", "#e69f00", "#cc79a7", HOPS_COLOR])
    ]
    for j, (m, color) in enumerate(zip(methods, colors)):
        ax.bar(
            np.arange(len(queries)) + (j - (len(methods) - 1) / 2) * width,
            recall.loc[m],
            width,
            color=color,
            label=m,
            hatch=["", "//", "..", ""][j % 4],
            edgecolor="white",
        )
    ax.set_xticks(range(len(queries)), queries)
    ax.set_xlabel("query condition")
    ax.set_ylabel("Recall@1 (%)")
    ax.legend(ncol=len(methods), loc="upper center", bbox_to_anchor=(0.5, -0.18))
    return fig


def prediction_box(
    predictions: Mapping[int, str],
    outcomes: Mapping[int, str],
    link: str,
    label: str | None = None,
) -> str:
    """MyST admonition: each prediction (as written) beside what was measured.

    ``link`` is the address of the file that holds the predictions, ``label`` its text
    (default: the address).

    Examples
    --------
    >>> print(prediction_box({1: "HOPS wins."}, {1: "HOPS won 3 of 4"}, "docs/p.md"))
    :::{admonition} Prediction, written before the computation
    The predictions of [docs/p.md](docs/p.md), and what came:
    <BLANKLINE>
    | prediction | measured |
    |---|---|
    | 1. HOPS wins. | HOPS won 3 of 4 |
    :::
    """
    rows = "\n".join(f"| {k}. {predictions[k]} | {outcomes[k]} |" for k in predictions)
    return (
        ":::{admonition} Prediction, written before the computation\n"
        f"The predictions of [{label or link}]({link}), and what came:\n\n"
        "| prediction | measured |\n|---|---|\n" + rows + "\n:::"
    )
