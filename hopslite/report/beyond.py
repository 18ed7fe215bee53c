"""Figures of the chapter beyond the paper (``beyond``).

Each function draws one figure from a table the chapter has computed, with the book's
style (call :func:`hopslite.report.plotting.use_book_style` first), and returns it; the
chapter shows it with ``plt.show()``. HOPS is drawn in ``HOPS_COLOR`` wherever a figure
has one line per method; where lines are datasets or scenarios, the same four colours
are used in order.
"""

from __future__ import annotations

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS

__all__ = ["compression_figure", "stacking_figure", "forgetting_figure", "forgetting_gain_figure"]

#: The rows of the compressed-signature table drawn as the best single reference.
BEST_ROW = "best single"


def _plt():
    return optional_import("matplotlib.pyplot")


def _colors(n: int) -> list[str]:
    """HOPS blue first, then the colours the chapter's figures use, ``n`` of them."""
    colors = [HOPS_COLOR] + [METHOD_COLORS[m] for m in ("pooling", "dmat mean", "dmat min")]
    if n > len(colors):
        raise ValueError(f"at most {len(colors)} lines per figure; got {n}")
    return colors[:n]


def compression_figure(compressed, datasets, single_only=("nordland-mini",)):
    """Mean Recall@1 against memory per place, one panel per dataset (three per row).

    ``compressed``: indexed by (format, method) with a ``bytes / place`` column and one
    column per dataset; ``single_only``: datasets with one reference set, drawn with the
    best single reference only.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    datasets = list(datasets)
    n_rows = -(-len(datasets) // 3)  # three panels per row
    fig, axes = plt.subplots(
        n_rows, 3, figsize=(9.4, 3.8 * n_rows + 0.4), squeeze=False, layout="constrained"
    )
    for ax in axes.flat[len(datasets) :]:
        ax.set_axis_off()
    axes = axes.flat
    styles = {
        BEST_ROW: (METHOD_COLORS["best single"], "s--"),
        "HOPS": (HOPS_COLOR, "o-"),
        "majority vote": (METHOD_COLORS["pooling"], "^"),
    }
    for ax, name in zip(axes, datasets):
        for method, (color, fmt) in styles.items():
            if name in single_only and method != BEST_ROW:
                continue
            rows = [r for r in compressed.index if r[1] == method]
            ax.plot(
                [compressed.loc[r, "bytes / place"] for r in rows],
                [compressed.loc[r, name] for r in rows],
                fmt,
                color=color,
                label=method,
            )
        ax.set_xscale("log", base=2)
        ax.set_xticks([320, 2560, 10240], ["320\n1 bit", "2560\nint8", "10240\nfloat32"])
        ax.set_title(name)
        ax.set_xlabel("memory per place (bytes)")
    axes[0].set_ylabel("mean Recall@1 (%)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=3)
    return fig


def stacking_figure(stack_table):
    """Mean Recall@1 against the number of maps superposed, one colour per dataset;
    solid: plain, dashed: key-bound (``stack_table`` as in :func:`stacking_summary`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.9, 5), layout="constrained")
    targets = list(dict.fromkeys(stack_table.index.get_level_values(0)))
    color = dict(zip(targets, _colors(len(targets))))
    for (target, kind), row in stack_table.iterrows():
        ax.plot(
            row.index,
            row.values,
            "o-" if kind == "plain" else "s--",
            color=color[target],
            label=f"{target}, {kind}",
        )
    ax.set_xticks(stack_table.columns)
    ax.set_xlabel("number of maps superposed into one")
    ax.set_ylabel("mean Recall@1 (%)")
    fig.legend(loc="outside lower center", ncol=2)
    return fig


def forgetting_figure(curves):
    """Recall@1 against the forgetting factor, one line per scenario (``curves``: one row
    per scenario, one column per factor).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.9, 4.6), layout="constrained")
    for (label, row), color, marker in zip(curves.iterrows(), _colors(len(curves)), "os^D"):
        ax.plot(row.index, row.values, marker + "-", color=color, label=label)
    ax.set_xlabel(r"forgetting factor $\lambda$ (1 = plain HOPS)")
    ax.set_ylabel("Recall@1 (%)")
    fig.legend(loc="outside lower center", ncol=2)
    return fig


def forgetting_gain_figure(points, gain_column: str, against: str):
    """The gain of a fixed forgetting factor over HOPS (``gain_column`` of ``points``)
    against the newest set's advantage (``against``), one colour and marker per world.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    worlds = list(dict.fromkeys(points["world"]))
    for world, color, marker in zip(worlds, _colors(len(worlds)), "os^"):
        p = points[points.world == world]
        ax.scatter(p[against], p[gain_column], color=color, marker=marker, label=world)
    ax.axhline(0, color="k", lw=0.8)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_xlabel("newest set's single-reference Recall@1 minus the mean (points)")
    ax.set_ylabel(r"Recall@1 gain, $\lambda=0.5$ vs HOPS (points)")
    ax.legend()
    fig.tight_layout()
    return fig
