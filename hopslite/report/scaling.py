"""Figures of the scaling chapters: the descriptor model (``scaling``), the cost
(``scaling_cost``: capacity, query time, memory on paper) and the vector index
(``scaling_index``: recall against bytes per place).

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) from the tables that
:mod:`hopslite.experiments.chapters.scaling`,
:mod:`hopslite.experiments.chapters.scaling_cost` and
:func:`hopslite.experiments.scaling.extrapolate` return, and returns it; the chapter
shows it with ``plt.show()``. Nothing here computes a result.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from .._optional import optional_import
from .plotting import HOPS_COLOR, METHOD_COLORS

__all__ = [
    "shift_noise_figure",
    "snr_figure",
    "recall_figure",
    "dimension_figure",
    "capacity_figure",
    "timing_figure",
    "memory_figure",
    "index_bytes_figure",
]


def _plt():
    return optional_import("matplotlib.pyplot")


def shift_noise_figure(runs: Mapping[str, object]):
    """Recall@1 of HOPS against the condition shift (left) and the noise (right).

    Parameters
    ----------
    runs : mapping
        :func:`hopslite.experiments.chapters.scaling.shift_noise_runs`: three shift
        placements (left panel; the first drawn wide and underneath, as the centred case
        has the same theory curve; the one whose label says "centred" dashed, with open
        squares), then ``"noise"`` (right panel).

    Returns
    -------
    The matplotlib Figure (two panels sharing the Recall@1 axis).
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.4, 4.6), sharey=True, layout="constrained")
    shifts = [(label, r) for label, r in runs.items() if label != "noise"]
    colors = [HOPS_COLOR, METHOD_COLORS["pooling"], METHOD_COLORS["dmat mean"]]
    for i, ((label, r), color) in enumerate(zip(shifts, colors)):
        ls, mk = ("--", "s") if "centred" in label else ("-", "o")
        wide = dict(lw=5, alpha=0.45, zorder=1) if i == 0 else {}
        axes[0].plot(r["sigma"], r["theory"], ls, color=color, label=label, **wide)
        mfc = "none" if mk == "s" else color
        axes[0].plot(r["sigma"], r["simulated"], mk, color=color, mfc=mfc)
    noise = runs["noise"]
    axes[1].plot(noise["sigma"], noise["theory"], color=HOPS_COLOR, label="theory")
    axes[1].plot(noise["sigma"], noise["simulated"], "o", color=HOPS_COLOR, label="simulation")
    axes[0].set_xlabel(r"condition shift $\sigma_s$ (with $\sigma_e = 2$)")
    axes[1].set_xlabel(r"place-and-condition noise $\sigma_e$ (with $\sigma_s = 0$)")
    axes[0].set_ylabel("Recall@1 of HOPS (%)")
    axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.2))
    axes[1].legend()
    return fig


def snr_figure(curves: Mapping[str, object]):
    """SNR of K-view signatures against K, log-log: simulation, formula, ceiling, sqrt(K).

    Parameters
    ----------
    curves : mapping
        :func:`hopslite.experiments.chapters.scaling.snr_curves` (``points``, ``lines``,
        ``ceiling``, ``sqrt_k``); two noise levels, HOPS's colour then pooling's.

    Returns
    -------
    The matplotlib Figure (one panel, legend below).
    """
    plt = _plt()
    ticker = optional_import("matplotlib.ticker")
    fig, ax = plt.subplots(figsize=(6.9, 5.4), layout="constrained")
    points, lines = curves["points"], curves["lines"]
    styles = [(HOPS_COLOR, "o"), (METHOD_COLORS["pooling"], "s")]
    for (se, line), (color, marker) in zip(lines.groupby("sigma_noise", sort=False), styles):
        point = points[points["sigma_noise"] == se]
        ax.plot(line["n_sets"], line["snr"], color=color, label=rf"theory, $\sigma_e = {se:g}$")
        label = rf"simulation, $\sigma_e = {se:g}$"
        ax.plot(point["n_sets"], point["snr"], marker, ls="none", color=color, label=label)
        ax.axhline(curves["ceiling"][se], ls=":", color=color, label=r"ceiling $K \to \infty$")
    root = curves["sqrt_k"]
    ax.plot(
        root["n_sets"],
        root["snr"],
        "--",
        color=METHOD_COLORS["theory"],
        label=r"$\propto \sqrt{K}$",
    )
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.yaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1, 2, 5)))  # 1, 2, 5, 10, ...
    ax.yaxis.set_major_formatter(ticker.ScalarFormatter())
    ax.yaxis.set_minor_formatter(ticker.NullFormatter())
    ax.set_xlabel("K, reference views bundled")
    ax.set_ylabel("signal-to-noise ratio (own / impostor sd)")
    fig.legend(loc="outside lower center", ncol=2)
    return fig


def recall_figure(points, lines):
    """Recall@1 of HOPS against K, one panel per dimension, one colour per M.

    Parameters
    ----------
    points, lines : DataFrame
        :func:`hopslite.experiments.chapters.scaling.recall_curves` (columns ``dim``,
        ``n_places``, ``n_sets``, ``simulated``, ``theory``); at most three M, told
        apart by colour, line style and marker (curves that meet near 100 % stay apart).

    Returns
    -------
    The matplotlib Figure (panels sharing the Recall@1 axis, one legend below).
    """
    plt = _plt()
    dims = list(dict.fromkeys(lines["dim"]))
    fig, axes = plt.subplots(1, len(dims), figsize=(9.4, 4.6), sharey=True, layout="constrained")
    colors = [HOPS_COLOR, METHOD_COLORS["pooling"], METHOD_COLORS["dmat mean"]]
    for ax, n in zip(axes, dims):
        for m, color, ls, mk in zip(
            dict.fromkeys(lines["n_places"]), colors, ["-", "--", "-."], "os^"
        ):
            line = lines[(lines["dim"] == n) & (lines["n_places"] == m)]
            point = points[(points["dim"] == n) & (points["n_places"] == m)]
            ax.plot(line["n_sets"], line["theory"], ls, color=color, label=f"theory, M = {m:,}")
            label = f"simulation, M = {m:,}"
            ax.plot(point["n_sets"], point["simulated"], mk, color=color, mfc="none", label=label)
        ax.set_title(f"n = {n} dimensions")
        ax.set_xlabel("K, reference views bundled")
    axes[0].set_ylabel("Recall@1 (%)")
    fig.legend(*axes[-1].get_legend_handles_labels(), loc="outside lower center", ncol=3)
    return fig


def dimension_figure(sim, pred, *, n_sets: int = 4, marked: int = 512):
    """Single reference and HOPS against the dimension n (left) and HOPS's gain (right).

    Parameters
    ----------
    sim, pred : DataFrame
        :func:`hopslite.experiments.chapters.scaling.dimension_sweep` (index n, columns
        ``single`` and ``hops``, fractions): points and lines.
    n_sets : the K of HOPS, for the legend.
    marked : a dimension drawn as a dotted vertical in both panels.

    Returns
    -------
    The matplotlib Figure (two panels, the left one's legend below).
    """
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9.4, 4.6), layout="constrained")
    for method, color, label in [
        ("single", METHOD_COLORS["single"], "single reference"),
        ("hops", HOPS_COLOR, f"HOPS, K = {n_sets}"),
    ]:
        axes[0].plot(pred.index, 100 * pred[method], color=color, label=f"{label}, theory")
        axes[0].plot(sim.index, 100 * sim[method], "o", color=color, label=f"{label}, simulation")
    gain, sim_gain = pred["hops"] - pred["single"], sim["hops"] - sim["single"]
    axes[1].plot(pred.index, 100 * gain, color=HOPS_COLOR, label="theory")
    axes[1].plot(sim.index, 100 * sim_gain, "o", color=HOPS_COLOR, label="simulation")
    for ax in axes:
        ax.set_xscale("log", base=2)
        ax.set_xlabel("n, descriptor dimensions")
        ax.axvline(marked, ls=":", color="k")
    axes[0].set_ylabel("Recall@1 (%)")
    axes[1].set_ylabel("HOPS gain over single\nreference (points of R@1)")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2)
    return fig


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


def index_bytes_figure(model: Mapping[int, object], labels: Mapping[str, str]):
    """Recall@1 against the index bytes per place, one panel per number of places M.

    Parameters
    ----------
    model : mapping
        M -> the records of :func:`hopslite.experiments.index_recall.model_comparison`
        as a DataFrame (``method``, ``index``, ``bytes_per_place``, ``recall``).
    labels : mapping method -> legend label (``single``, ``pooling``, ``hops``).

    Returns
    -------
    The matplotlib Figure: one reference set (squares), pooling (triangles), HOPS
    (circles), a line joining each method's IVF-PQ indexes; one legend below.
    """
    plt = _plt()
    sizes = sorted(model)
    fig, axes = plt.subplots(
        1, len(sizes), figsize=(9.4, 4.2), sharey=True, layout="constrained", squeeze=False
    )
    styles = {
        "single": ("s", METHOD_COLORS.get("single", "tab:gray")),
        "pooling": ("^", METHOD_COLORS["pooling"]),
        "hops": ("o", HOPS_COLOR),
    }
    for ax, m in zip(axes[0], sizes):
        df = model[m]
        for method, (marker, color) in styles.items():
            d = df[df.method == method].sort_values("bytes_per_place")
            pq = d[d["index"].str.startswith("IVF-PQ")]
            ax.plot(pq.bytes_per_place, 100 * pq.recall, "-", color=color, alpha=0.6)
            ax.plot(
                d.bytes_per_place,
                100 * d.recall,
                marker,
                ls="none",
                color=color,
                ms=6,
                label=labels[method] if ax is axes[0][0] else None,
            )
        ax.set_xscale("log")
        ax.set_title(f"M = {m:,}")
        ax.set_xlabel("index bytes per place")
    axes[0][0].set_ylabel("Recall@1 (%)")
    fig.legend(loc="outside lower center", ncol=3)
    return fig
