"""Figures of the chapter on random vectors (``book/hdc_basics.ipynb``).

Each function draws one figure with the book's style (call
:func:`hopslite.report.plotting.use_book_style` first) from the chapter's simulated
cosines, beside the closed forms of :mod:`hopslite.experiments.theory`, and returns it;
the chapter shows it with ``plt.show()``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from .._optional import optional_import
from ..experiments import theory
from .plotting import METHOD_COLORS, palette

__all__ = ["cosine_density_figure", "tail_bound_figure", "bundle_cosine_figure"]


def _plt():
    return optional_import("matplotlib.pyplot")


def cosine_density_figure(cosines: Mapping):
    """One panel per dimension (at most five): histogram of the cosines, exact density, normal law.

    Parameters
    ----------
    cosines : mapping of dimension n -> the cosines of random pairs in n dimensions

    Returns
    -------
    The matplotlib ``Figure``; each panel spans ``+-5/sqrt(n)``, the sixth slot holds the
    legend.
    """
    if not 1 <= len(cosines) <= 5:
        raise ValueError(f"cosines must hold 1 to 5 dimensions; got {len(cosines)}")
    fig, axes = _plt().subplots(2, 3, figsize=(9, 5.2), layout="constrained")
    for ax, (n, c) in zip(axes.flat, cosines.items()):
        half = 5 / np.sqrt(n)
        grid = np.linspace(-half, half, 200)
        hist = {"bins": 60, "range": (-half, half), "density": True, "alpha": 0.6}
        ax.hist(c, color=METHOD_COLORS["single"], label="simulation", **hist)
        exact = theory.random_cosine_pdf(grid, n)
        ax.plot(grid, exact, color=METHOD_COLORS["HOPS"], label="exact density")
        sd = theory.random_cosine_std(n)
        normal = np.exp(-(grid**2) / (2 * sd**2)) / (sd * np.sqrt(2 * np.pi))
        ax.plot(grid, normal, "--", color=METHOD_COLORS["theory"], label=r"$\mathcal{N}(0, 1/n)$")
        ax.set_title(f"n = {n:,}")
        ax.set_xlabel("cosine similarity")
    for ax in axes[:, 0]:
        ax.set_ylabel("density")
    for ax in axes.flat[len(cosines) :]:
        ax.set_axis_off()
    axes[1, 2].legend(*axes[0, 0].get_legend_handles_labels(), loc="center")  # clear of data
    return fig


def tail_bound_figure(cosines: Mapping, dims: Sequence[int], eps):
    """The simulated tail ``P(|cos| >= eps)`` against the concentration bound, per dimension.

    Parameters
    ----------
    cosines : mapping of dimension n -> the cosines of random pairs
    dims : up to three dimensions of ``cosines`` to draw
    eps : array of thresholds

    Returns
    -------
    The matplotlib ``Figure`` (log scale, down to one pair of the first dimension).
    """
    if not 1 <= len(dims) <= 3:
        raise ValueError(f"dims must hold 1 to 3 dimensions; got {list(dims)}")
    fig, ax = _plt().subplots()
    for n, color, marker in zip(dims, palette(4)[1:], ["o", "s", "^"]):
        tail = [(np.abs(cosines[n]) >= e).mean() for e in eps]
        ax.semilogy(
            eps, tail, color=color, marker=marker, markevery=8, label=f"simulated, n = {n}"
        )
        bound = theory.cosine_tail_bound(n, eps)
        ax.semilogy(eps, bound, "--", color=color, alpha=0.8, label=f"bound, n = {n}")
    ax.set_ylim(1 / len(cosines[dims[0]]), 2)
    ax.set_xlabel(r"threshold $\varepsilon$ on |cosine|")
    ax.set_ylabel(r"P(|cosine| $\geq \varepsilon$)")
    ax.legend(ncol=2)
    fig.tight_layout()
    return fig


def bundle_cosine_figure(ks, bundle_cosines: Mapping):
    """One panel per dimension: a member's and an outsider's cosine to a bundle of K vectors.

    Parameters
    ----------
    ks : the bundle sizes K
    bundle_cosines : mapping of dimension n -> (member, nonmember) cosines, each of shape
        (len(ks), trials)

    Returns
    -------
    The matplotlib ``Figure``: the member's mean and 5-95 % band, the outsider's band, and
    the theory (``bundle_member_cosine`` and ``+-1.645`` outsider standard deviations).
    """
    hops, single, model = METHOD_COLORS["HOPS"], METHOD_COLORS["single"], METHOD_COLORS["theory"]
    fig, axes = _plt().subplots(
        1, len(bundle_cosines), figsize=(9, 4.4), sharey=True, layout="constrained", squeeze=False
    )
    for ax, (n, (member, nonmember)) in zip(axes[0], bundle_cosines.items()):
        ax.plot(ks, member.mean(1), "o", color=hops, label="member, simulated mean")
        band = np.percentile(member, [5, 95], axis=1)
        ax.fill_between(ks, *band, color=hops, alpha=0.2, label="member, 5-95 %")
        ax.plot(ks, theory.bundle_member_cosine(ks, n), color=model, label="member, theory")
        band = np.percentile(nonmember, [5, 95], axis=1)
        ax.fill_between(ks, *band, color=single, alpha=0.3, label="non-member, 5-95 %")
        spread = 1.645 * theory.bundle_nonmember_std(ks, n)
        label = r"non-member, theory $\pm 1.645/\sqrt{n}$"
        ax.plot(ks, spread, ":", color=model, label=label)
        ax.plot(ks, -spread, ":", color=model)
        ax.set_xscale("log", base=2)
        ax.set_title(f"n = {n:,} dimensions")
        ax.set_xlabel("K, vectors in the bundle")
    axes[0, 0].set_ylabel("cosine similarity to the bundle")
    handles = axes[0, 0].get_legend_handles_labels()
    fig.legend(*handles, loc="outside lower center", ncol=3)
    return fig
