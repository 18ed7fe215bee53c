"""One figure style for the whole book.

The paper draws HOPS in RGB(31, 119, 180), matplotlib's ``tab:blue``; every chapter
keeps HOPS that colour and gives the other methods the colours below.
"""

from __future__ import annotations

from .._optional import optional_import
from ..maps import BEST_SINGLE, METHOD_LABELS

__all__ = ["METHOD_COLORS", "HOPS_COLOR", "CORRECT_COLOR", "WRONG_COLOR", "use_book_style", "heatmap", "show_matches"]

#: The paper's HOPS colour, RGB(31, 119, 180).
HOPS_COLOR = "#1f77b4"

_KEY_COLORS = {
    "hops": HOPS_COLOR,
    "single": "#7f7f7f",  # tab:gray
    "pooling": "#ff7f0e",  # tab:orange
    "dmat mean": "#2ca02c",  # tab:green
    "dmat min": "#9467bd",  # tab:purple
    "dmat max": "#8c564b",  # tab:brown
    "dmat median": "#e377c2",  # tab:pink
}

#: Colour per method, shared by every figure of the book: by the method's key and by
#: its label in :data:`hopslite.maps.METHOD_LABELS` (``"hops"`` and ``"HOPS"``), plus
#: the best single reference and theory curves.
METHOD_COLORS = {
    **_KEY_COLORS,
    **{METHOD_LABELS[k]: c for k, c in _KEY_COLORS.items()},
    BEST_SINGLE: "#2c2c2c",
    "theory": "#d62728",  # tab:red
}

_STYLE = {
    "figure.figsize": (6.4, 3.6),
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titlesize": "medium",
    "axes.labelsize": "medium",
    "legend.frameon": False,
    "legend.fontsize": "small",
    "font.size": 10,
}


def use_book_style() -> None:
    """Apply the book's matplotlib style (call once in a chapter's setup cell)."""
    mpl = optional_import("matplotlib")

    mpl.rcParams.update(_STYLE)
    mpl.rcParams["axes.prop_cycle"] = mpl.cycler(
        color=[HOPS_COLOR, "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"]
    )


#: Border colours of the qualitative figures: a correct match, a wrong one.
CORRECT_COLOR = "#2ca02c"
WRONG_COLOR = "#d62728"


def heatmap(values, row_labels, col_labels, *, ax=None, fmt="{:.1f}", cmap="viridis",
            vmin=None, vmax=None, colorbar_label=None):
    """Annotated heat map of a (R, C) table (NaN cells left blank).

    Parameters
    ----------
    values : array-like (R, C)
    row_labels, col_labels : sequences of R and C strings
    fmt : format of the number written in each cell ("" writes none)

    Returns
    -------
    The matplotlib ``AxesImage``.
    """
    plt = optional_import("matplotlib.pyplot")
    import numpy as np

    values = np.asarray(values, dtype=float)
    if values.shape != (len(row_labels), len(col_labels)):
        raise ValueError(
            f"values has shape {values.shape}; expected ({len(row_labels)}, {len(col_labels)}) "
            "from the labels"
        )
    ax = ax if ax is not None else plt.gca()
    image = ax.imshow(np.ma.masked_invalid(values), cmap=cmap, vmin=vmin, vmax=vmax, aspect="auto")
    ax.set_xticks(range(len(col_labels)), col_labels, rotation=30, ha="right")
    ax.set_yticks(range(len(row_labels)), row_labels)
    ax.grid(False)
    if fmt:
        lo, hi = image.get_clim()
        for (r, c), v in np.ndenumerate(values):
            if np.isfinite(v):
                light = (v - lo) / (hi - lo + 1e-12) < 0.5
                ax.text(c, r, fmt.format(v), ha="center", va="center", fontsize="small",
                        color="white" if light else "black")
    if colorbar_label is not None:
        ax.figure.colorbar(image, ax=ax, label=colorbar_label)
    return image


def show_matches(queries, matches, truths, correct, *, titles=("query", "best match", "ground truth"),
                 row_labels=None, figsize_per_image=(2.2, 1.5)):
    """Qualitative figure: one row per query with its best match and its true place.

    The best-match image gets a green border when the match is correct, red otherwise.

    Parameters
    ----------
    queries, matches, truths : sequences of Q uint8 images (H, W, 3) or (H, W)
    correct : sequence of Q bools
    row_labels : optional sequence of Q strings shown left of each row

    Returns
    -------
    The matplotlib ``Figure``.
    """
    plt = optional_import("matplotlib.pyplot")

    n = len(queries)
    if not (len(matches) == len(truths) == len(correct) == n) or n == 0:
        raise ValueError(
            f"queries, matches, truths and correct must have one equal, nonzero length; got "
            f"{n}, {len(matches)}, {len(truths)} and {len(correct)}"
        )
    fig, axes = plt.subplots(
        n, 3, figsize=(3 * figsize_per_image[0], n * figsize_per_image[1]), squeeze=False
    )
    for i in range(n):
        for j, image in enumerate((queries[i], matches[i], truths[i])):
            ax = axes[i, j]
            ax.imshow(image, cmap="gray" if getattr(image, "ndim", 3) == 2 else None)
            ax.set_xticks([])
            ax.set_yticks([])
            ax.grid(False)
            for spine in ax.spines.values():
                spine.set_visible(j == 1)
                spine.set_linewidth(4)
                spine.set_color(CORRECT_COLOR if correct[i] else WRONG_COLOR)
            if i == 0:
                ax.set_title(titles[j])
        if row_labels is not None:
            axes[i, 0].set_ylabel(row_labels[i], fontsize="small")
    fig.tight_layout()
    return fig
