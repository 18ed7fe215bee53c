"""Sentences and the figure of the synthetic-references chapter (``synthetic``).

The computations are in :mod:`hopslite.experiments.chapters.synthetic`; these functions
put their results into the words of the chapter (:func:`nordland_sentence`,
:func:`gardens_point_sentence`, :func:`summary_bullets`) and draw its figures: one place
under each augmentation (:func:`augmentations_figure`) and the factors behind the book's
disagreements with the paper (:func:`why_figure`).
"""

from __future__ import annotations

from .._optional import optional_import
from .plotting import palette
from .prose import count_of, listed, signed

__all__ = [
    "nordland_sentence",
    "gardens_point_sentence",
    "summary_bullets",
    "augmentations_figure",
    "why_figure",
]


def _plt():
    return optional_import("matplotlib.pyplot")


def nordland_sentence(tables) -> str:
    """What HOPS of one nordland-mini season and its copies does against the season alone.

    ``tables``: reference season -> :class:`MultiReferenceTable` with that season's single
    row, a HOPS row and one query column; None when nordland-mini is not installed.

    Returns
    -------
    str
        The change of Recall@1 (points) per direction, or what the section would show.
    """
    if tables is None:
        return (
            "With nordland-mini installed, this section runs the experiment on real seasons: "
            "one season and its augmented copies as references, the other season as queries."
        )
    change = {r: t.recall.iloc[:, 0]["HOPS"] - t.recall.iloc[:, 0][r] for r, t in tables.items()}
    return (
        "On nordland-mini, HOPS of one season and its three copies changes Recall@1 against the "
        "season alone by "
        + listed(f"{signed(v)} points ({r} references)" for r, v in change.items())
        + ". None of the copies imitates snow."
    )


def gardens_point_sentence(change: dict) -> str:
    """What Gardens Point's night queries gave, for the box of the committed prediction.

    ``change``: :func:`hopslite.experiments.chapters.synthetic.gardens_point_change`.

    Returns
    -------
    str
        The original's Recall@1, the change HOPS makes with the copies and with
        ``day_left``, and whether the prediction holds.
    """
    return (
        f"`{change['original']}` alone finds {change['alone']:.1f} % of the night queries; HOPS "
        f"changes that by {signed(change['with_copies'])} points with the copies and by "
        f"{signed(change['with_real'])} with `day_left`: the prediction {change['verdict']}."
    )


def summary_bullets(wins: int, n_queries: int, paper_wins: int, gardens=None) -> str:
    """The summary's bullets on HOPS of one traverse and its copies against the traverse.

    ``wins`` of ``n_queries`` urban query conditions (``paper_wins`` of the paper's five);
    ``gardens``: :func:`gardens_point_change`'s dict, or None without Gardens Point.

    Returns
    -------
    str
        One Markdown bullet, two with ``gardens``.
    """
    bullet = (
        "- HOPS of sunny and its three copies beats the real sunny traverse alone on "
        f"{count_of(wins, n_queries)} urban query conditions; the paper's beats it on "
        f"{paper_wins} of its five."
    )
    if gardens is not None:
        bullet += (
            "\n- On the real Gardens Point night, the copies change HOPS against `day_right` "
            f"alone by {signed(gardens['with_copies'])} points, the real `day_left` by "
            f"{signed(gardens['with_real'])}."
        )
    return bullet


def augmentations_figure(row):
    """One place's images side by side, each under its title: ``row`` is a sequence of
    ``(title, (H, W, 3) uint8 image)`` pairs (five in the chapter). Returns the figure."""
    fig, axes = _plt().subplots(1, len(row), figsize=(9, 2.3), squeeze=False)
    for ax, (title, image) in zip(axes[0], row):
        ax.imshow(image)
        ax.set_title(title)
        ax.set_axis_off()
    fig.tight_layout()
    return fig


def why_figure(by_k, margin_corr, copies, real):
    """Left: HOPS minus the original against the number of copies fused, one line per
    query condition (``by_k``: query x k); right: each reference set's margin correlation
    with the original (``margin_corr``: query x set), ``copies`` as dots, the ``real``
    traverses as squares (a query condition is never its own reference).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    queries = list(by_k.index)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), layout="constrained")
    for q, colour in zip(queries, palette(len(queries))):
        axes[0].plot(by_k.columns, by_k.loc[q], "o-", color=colour, label=q)
        others = [c for c in real if c != q]
        axes[1].scatter(margin_corr.loc[q, copies], [q] * len(copies), color=colour, s=36)
        axes[1].scatter(
            margin_corr.loc[q, others],
            [q] * len(others),
            facecolors="none",
            edgecolors=colour,
            marker="s",
            s=36,
        )
    axes[0].axhline(0, color="0.4", lw=1)
    axes[0].set(
        xlabel="augmented copies fused with sunny",
        ylabel="HOPS minus sunny alone (points)",
        xticks=list(by_k.columns),
        title="Number of copies (mean over subsets)",
    )
    axes[1].set(
        xlabel="correlation of per-query margins with sunny's",
        title="copies (dots), real traverses (squares)",
    )
    axes[1].invert_yaxis()
    fig.legend(
        *axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=len(queries)
    )
    return fig
