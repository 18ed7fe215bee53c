"""Figures of the retrieval chapter (``book/vpr_retrieval.ipynb``).

Each function draws with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) and returns its figure (or, for a
panel, the image it drew); the chapter shows it with ``plt.show()``. Colours of
conditions and datasets are passed in, so that the chapter picks them once.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .._optional import optional_import
from .plotting import heatmap, show_matches

__all__ = [
    "similarity_panel",
    "similarity_figure",
    "offset_profile_figure",
    "tolerance_figure",
    "matrix_panel",
    "world_matrices_figure",
    "real_matrices_figure",
    "match_figure",
]


def _plt():
    return optional_import("matplotlib.pyplot")


def similarity_panel(ax, window, start: int, title: str):
    """A window of a similarity matrix (places ``start ..``) with its colour bar.

    The colour scale runs from the window's 1st to its 99.9th percentile.

    Returns
    -------
    The matplotlib ``AxesImage``.
    """
    window = np.asarray(window)
    lo, hi = np.percentile(window, [1, 99.9])
    end = start + len(window) - 0.5
    extent = (start - 0.5, end, end, start - 0.5)
    image = ax.imshow(window, cmap="magma", vmin=lo, vmax=hi, extent=extent)
    ax.set(title=title, xlabel="reference place index", ylabel="query place index")
    ax.grid(False)
    ax.figure.colorbar(image, ax=ax, label="cosine similarity", shrink=0.8)
    return image


def similarity_figure(windows: Mapping, start: int, *, figsize=(9, 4.2)):
    """One :func:`similarity_panel` per window, side by side.

    Parameters
    ----------
    windows : mapping of panel title -> (W, W) similarity window of places ``start ..``
    start : int
    figsize : the figure's size in inches

    Returns
    -------
    The matplotlib ``Figure``.
    """
    fig, axes = _plt().subplots(1, len(windows), figsize=figsize, squeeze=False)
    for ax, (title, window) in zip(axes[0], windows.items()):
        similarity_panel(ax, window, start, title)
    fig.tight_layout()
    return fig


def offset_profile_figure(profiles: Mapping, offsets, *, pairs: Mapping, colors: Mapping):
    """One line per dataset: its rescaled offset profile against the frame offset.

    Parameters
    ----------
    profiles : mapping of dataset -> profile (from
        :func:`hopslite.experiments.chapters.vpr_retrieval.offset_profiles`)
    offsets : the offsets of the profiles
    pairs : mapping of dataset -> (reference, query), named in the legend
    colors : mapping of dataset -> colour

    Returns
    -------
    The matplotlib ``Figure``.
    """
    fig, ax = _plt().subplots(figsize=(6.9, 4.6), layout="constrained")
    for name, profile in profiles.items():
        ref, query = pairs[name]
        label = f"{name}: {ref} vs {query}"
        ax.plot(offsets, profile, "o-", ms=3, color=colors[name], label=label)
    ax.set(
        xlabel="reference frame - query frame (frames)",
        ylabel="excess similarity\n(0 = average, 1 = same place)",
    )
    fig.legend(loc="outside lower center", ncol=2)
    return fig


def tolerance_figure(
    curves: Mapping,
    references: Mapping,
    tolerances,
    *,
    datasets: Mapping,
    colors,
    legend_y: Mapping | None = None,
):
    """One panel per dataset: Recall@1 against the frame tolerance, one line per query.

    Parameters
    ----------
    curves : mapping of (dataset, query) -> Recall@1 (%) per tolerance (from
        :func:`hopslite.experiments.chapters.vpr_retrieval.tolerance_curves`)
    references : mapping of dataset -> its reference condition (the panels, in order)
    tolerances : the tolerances of the curves
    datasets : mapping of name -> dataset; its ``tolerance`` (the one used elsewhere) is
        drawn as a dotted line
    colors : callable from a dataset's ``conditions`` to {condition: colour}
    legend_y : mapping of dataset -> height of the legend's lower edge (default 0)

    Returns
    -------
    The matplotlib ``Figure``.
    """
    legend_y = legend_y or {}
    fig, axes = _plt().subplots(1, len(references), figsize=(9, 4), sharey=True, squeeze=False)
    for ax, (name, ref) in zip(axes[0], references.items()):
        color = colors(datasets[name].conditions)
        for (dataset, q), curve in curves.items():
            if dataset == name:
                ax.plot(tolerances, curve, "o-", color=color[q], label=q)
        tol = datasets[name].tolerance
        ax.axvline(tol, color="0.5", ls=":", label=f"book tolerance ({tol})")
        ax.set(title=f"{name}: {ref} references", xlabel="tolerance (frames)", ylim=(0, 100))
        anchor = (1.0, legend_y.get(name, 0.0))
        ax.legend(title="query", loc="lower right", ncol=2, bbox_to_anchor=anchor)
    axes[0, 0].set_ylabel("Recall@1 (%)")
    fig.tight_layout()
    return fig


def matrix_panel(ax, matrix, title: str, *, fmt: str = "{:.0f}", colorbar: bool = True):
    """A single-reference Recall@1 matrix (rows references, columns queries), 0 to 100 %."""
    image = heatmap(
        matrix.values,
        matrix.index,
        matrix.columns,
        ax=ax,
        vmin=0,
        vmax=100,
        fmt=fmt,
        colorbar_label="Recall@1 (%)" if colorbar else None,
    )
    ax.set(title=title, xlabel="query condition", ylabel="reference condition")
    return image


def world_matrices_figure(matrices: Mapping, tolerances: Mapping):
    """The urban and railway matrices side by side, the forest's below (one colour bar).

    Parameters
    ----------
    matrices, tolerances : mappings with the keys ``urban``, ``railway`` and ``forest``

    Returns
    -------
    The matplotlib ``Figure``.
    """
    fig, axes = _plt().subplot_mosaic(
        [["urban", "railway"], ["forest", "forest"]],
        figsize=(9, 8.4),
        gridspec_kw={"width_ratios": [6, 4.6]},
    )
    for name, ax in axes.items():
        title = f"{name} (tolerance {tolerances[name]})"
        matrix_panel(ax, matrices[name], title, colorbar=name == "forest")
    fig.tight_layout()
    return fig


def real_matrices_figure(matrices: Mapping, tolerances: Mapping):
    """The matrices of the real datasets, at most two side by side, each with its colour bar.

    Returns
    -------
    The matplotlib ``Figure``.
    """
    if not matrices:
        raise ValueError("matrices is empty: no dataset to draw")
    ncols = min(2, len(matrices))
    nrows = -(-len(matrices) // ncols)
    size = (4.6 * ncols, 3.8 * nrows)
    fig, axes = _plt().subplots(nrows, ncols, figsize=size, squeeze=False)
    for ax, (name, matrix) in zip(axes.flat, matrices.items()):
        matrix_panel(ax, matrix, f"{name} (tolerance {tolerances[name]})", fmt="{:.1f}")
    for ax in axes.flat[len(matrices) :]:
        ax.remove()
    fig.tight_layout()
    return fig


def match_figure(dataset, reference: str, query: str, examples):
    """Queries of ``dataset``, their best match among the references and their true place.

    Parameters
    ----------
    dataset : a dataset with ``images(condition)``
    reference, query : condition names
    examples : (indices, matched, correct), from
        :func:`hopslite.experiments.chapters.vpr_retrieval.match_examples`

    Returns
    -------
    The matplotlib ``Figure`` of :func:`hopslite.report.plotting.show_matches`.
    """
    idx, matched, ok = examples
    q_img, r_img = dataset.images(query), dataset.images(reference)
    return show_matches(
        q_img[idx],
        r_img[matched],
        r_img[idx],
        ok,
        titles=(f"query ({query})", f"best match ({reference})", "ground truth"),
        row_labels=[f"place {i}\nmatched {m}" for i, m in zip(idx, matched)],
    )
