"""One figure style for the whole book.

The paper draws HOPS in RGB(31, 119, 180), matplotlib's ``tab:blue``; every chapter
keeps HOPS that colour and gives the other methods the colours below, taken from the
colour-blind-safe palette of Okabe and Ito (without its blue, which HOPS replaces).

Figures are read in the book's text column, about :data:`COLUMN_PX` = 690 pixels wide:
a wider figure is shrunk to it, and its text with it. :func:`use_book_style` sets font
sizes and a default width (:data:`COLUMN_IN` inches at 100 dpi, one pixel per dot) such
that text stays at least :data:`MIN_TEXT_PX` pixels high; :func:`illegible_text` lists
the texts of a figure that would not, and in IPython every figure shown is checked and
a :class:`IllegibleFigureWarning` names the culprits (the book's tests fail on it).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping

from .._optional import optional_import
from ..maps import BEST_SINGLE, METHODS

__all__ = [
    "METHOD_COLORS",
    "HOPS_COLOR",
    "CORRECT_COLOR",
    "WRONG_COLOR",
    "PALETTE",
    "COLUMN_PX",
    "COLUMN_IN",
    "MIN_TEXT_PX",
    "IllegibleFigureWarning",
    "use_book_style",
    "palette",
    "illegible_text",
    "heatmap",
    "show_matches",
    "plot_projection_sweep",
]

#: The paper's HOPS colour, RGB(31, 119, 180) (its entry in :data:`hopslite.maps.METHODS`).
HOPS_COLOR = METHODS["hops"].color

#: Distinguishable colours for the lines of one figure, HOPS's first: Okabe-Ito's orange,
#: bluish green, vermillion, reddish purple, sky blue, yellow-brown, black and grey.
PALETTE = [
    HOPS_COLOR,
    "#e69f00",
    "#009e73",
    "#d55e00",
    "#cc79a7",
    "#56b4e9",
    "#a08000",
    "#000000",
    "#999999",
]

#: Colours of the lines that are no method.
_OTHER_COLORS = {
    BEST_SINGLE: "#000000",
    "theory": "#d55e00",  # vermillion
}


class _MethodColors(Mapping):
    """The live view of every method's colour (:data:`hopslite.maps.METHODS`), by key and label."""

    def _table(self) -> dict[str, str]:
        by_key = {key: m.color for key, m in METHODS.items()}
        return {**by_key, **{m.label: m.color for m in METHODS.values()}, **_OTHER_COLORS}

    def __getitem__(self, name: str) -> str:
        return self._table()[name]

    def __iter__(self):
        return iter(self._table())

    def __len__(self) -> int:
        return len(self._table())

    def __repr__(self) -> str:
        return repr(self._table())


#: Colour per method, shared by every figure of the book: by the method's key and by
#: its label (``"hops"`` and ``"HOPS"``), as registered in :data:`hopslite.maps.METHODS`
#: (:func:`hopslite.maps.register_method` gives a new method its colour), plus the best
#: single reference and theory curves.
METHOD_COLORS: Mapping[str, str] = _MethodColors()

#: Width of the book's text column in CSS pixels, and the smallest text height wanted there.
COLUMN_PX = 690
MIN_TEXT_PX = 9.0
#: The default figure width in inches: at ``figure.dpi`` = 100 it fills the column 1:1.
COLUMN_IN = COLUMN_PX / 100

_STYLE = {
    "figure.figsize": (COLUMN_IN, 3.6),
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "font.size": 11,
    "axes.titlesize": 11,
    "axes.labelsize": 11,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 10,
    "legend.title_fontsize": 10,
    "legend.frameon": True,
    "legend.framealpha": 0.85,
    "legend.edgecolor": "none",
    "figure.titlesize": 12,
}


class IllegibleFigureWarning(UserWarning):
    """A figure has text smaller than MIN_TEXT_PX pixels at the book's column width."""


def use_book_style() -> None:
    """Apply the book's matplotlib style (call once in a chapter's setup cell).

    In IPython it also shows figures as PNG at twice their pixel density (sharp on any
    screen, at the same displayed size) and checks every figure it shows (see
    :func:`illegible_text`).
    """
    mpl = optional_import("matplotlib")

    mpl.rcParams.update(_STYLE)
    mpl.rcParams["axes.prop_cycle"] = mpl.cycler(color=PALETTE[:-1])
    _check_figures_on_display()


def palette(n: int) -> list[str]:
    """``n`` distinguishable colours (HOPS's blue first); at most ``len(PALETTE)``."""
    if not isinstance(n, int) or not 1 <= n <= len(PALETTE):
        raise ValueError(f"n must be an integer from 1 to {len(PALETTE)}; got {n!r}")
    return PALETTE[:n]


def illegible_text(fig, *, column_px: float = COLUMN_PX, min_px: float = MIN_TEXT_PX):
    """Texts of a figure smaller than ``min_px`` pixels once it is shown in the column.

    The figure is measured as Jupyter draws it (``bbox_inches="tight"`` at the figure's
    dpi); an image wider than ``column_px`` is shrunk to it, and its text with it.

    Returns
    -------
    list of (text, pixels) pairs, smallest first; empty when every text is legible.
    """
    from matplotlib.text import Text

    # get_tightbbox() finds a renderer for any canvas (Agg, SVG, inline), unlike get_renderer()
    width_px = (fig.get_tightbbox().width + 0.2) * fig.dpi  # 0.1 in padding each side
    scale = min(1.0, column_px / width_px)
    found = []
    for text in fig.findobj(Text):
        if text.get_visible() and text.get_text().strip() and text.get_figure(root=True) is fig:
            px = text.get_fontsize() * fig.dpi / 72 * scale
            if px < min_px:
                found.append((text.get_text(), round(px, 1)))
    return sorted(set(found), key=lambda item: item[1])


def _at_twice_the_density(render):
    """The inline backend's PNG renderer of figures, at twice the pixels (IPython's retina).

    The PNG carries its displayed size (half its pixels) in the output's metadata, so a
    figure takes the same room in a notebook and in the book and stays sharp when zoomed
    or on a dense screen. Any other renderer is returned unchanged.
    """
    from functools import partial

    from IPython.core.pylabtools import print_figure, retina_figure

    keywords = dict(getattr(render, "keywords", None) or {})
    if getattr(render, "func", None) is not print_figure or keywords.pop("fmt", None) != "png":
        return render
    return partial(retina_figure, *getattr(render, "args", ()), **keywords)


def _check_figures_on_display() -> None:
    """Wrap IPython's PNG formatter of figures so that every figure shown is checked."""
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython is a dependency of the book only
        return
    shell = get_ipython()
    if shell is None:
        return
    import matplotlib.pyplot  # noqa: F401  (activates the inline backend's formatters)
    from matplotlib.figure import Figure

    formatter = shell.display_formatter.formatters["image/png"]
    try:
        original = formatter.lookup_by_type(Figure)
    except KeyError:
        return
    if getattr(original, "_hopslite_checked", False):
        return
    original = _at_twice_the_density(original)

    def checked(fig, *args, **kwargs):
        small = illegible_text(fig)
        if small:
            shown = ", ".join(f"{t[:30]!r} {px} px" for t, px in small[:6])
            warnings.warn(
                f"{len(small)} text(s) below {MIN_TEXT_PX:g} px at the book's {COLUMN_PX} px "
                f"column: {shown}; make the figure narrower or its fonts larger, or split it",
                IllegibleFigureWarning,
                stacklevel=2,
            )
        return original(fig, *args, **kwargs)

    checked._hopslite_checked = True
    formatter.for_type(Figure, checked)


#: Border colours of the qualitative figures: a correct match, a wrong one.
CORRECT_COLOR = "#009e73"
WRONG_COLOR = "#d55e00"


def heatmap(
    values,
    row_labels,
    col_labels,
    *,
    ax=None,
    fmt="{:.1f}",
    cmap="viridis",
    vmin=None,
    vmax=None,
    colorbar_label=None,
):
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
                ax.text(
                    c,
                    r,
                    fmt.format(v),
                    ha="center",
                    va="center",
                    color="white" if light else "black",
                )
    if colorbar_label is not None:
        ax.figure.colorbar(image, ax=ax, label=colorbar_label)
    return image


def show_matches(
    queries,
    matches,
    truths,
    correct,
    *,
    titles=("query", "best match", "ground truth"),
    row_labels=None,
    figsize_per_image=(2.2, 1.5),
):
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


def plot_projection_sweep(ax, sweep, *, ticks=None, full_label: str = "best single, full size"):
    """Recall@1 against the projected dimension for one query set of a projection sweep.

    Draws, for each method of ``sweep`` ("HOPS" in :data:`HOPS_COLOR`, "best single" in
    grey), the mean over seeds (line and markers) and the range (band), and a dashed line
    at the best single set's recall at full dimension.

    Parameters
    ----------
    ax : matplotlib Axes
    sweep : DataFrame
        Rows of :func:`hopslite.experiments.reduction.projection_sweep` (or
        ``refined_sweep``) for one (dataset, query); columns ``method``, ``dim``,
        ``seed``, ``recall`` (fraction) and ``full_dim``.
    ticks : sequence of int, optional
        Dimensions labelled on the log-2 x axis (default: those of the sweep).
    full_label : str
        Legend label of the dashed line.

    Returns
    -------
    dict method -> (M, 3) DataFrame of the mean, min and max recall in % per dimension.
    """
    if len(sweep) == 0:
        raise ValueError("sweep is empty: select the rows of one (dataset, query)")
    keys = [c for c in ("dataset", "query") if c in sweep]
    if keys and len(sweep[keys].drop_duplicates()) > 1:
        raise ValueError("sweep must hold the rows of one (dataset, query); select them first")
    styles = {"HOPS": (HOPS_COLOR, "o"), BEST_SINGLE: (METHOD_COLORS["single"], "s")}
    stats = {}
    for method, (color, marker) in styles.items():
        part = sweep[sweep["method"] == method]
        if part.empty:
            continue
        s = 100 * part.groupby("dim")["recall"].agg(["mean", "min", "max"])
        ax.plot(s.index, s["mean"], "-", color=color, label=method)
        ax.plot(s.index, s["mean"], marker, color=color, ms=4)
        ax.fill_between(s.index, s["min"], s["max"], color=color, alpha=0.2)
        stats[method] = s
    if BEST_SINGLE not in stats:
        raise ValueError("sweep has no 'best single' rows: the dashed full-size line needs them")
    full = int(sweep["full_dim"].iloc[0])
    ax.axhline(stats[BEST_SINGLE].loc[full, "mean"], ls="--", color="0.3", lw=1, label=full_label)
    ax.set_xscale("log", base=2)
    ticks = sorted(set(sweep["dim"])) if ticks is None else list(ticks)
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.minorticks_off()
    return stats
