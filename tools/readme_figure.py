"""Draw the README's headline figure, docs/img/headline.svg, from the library.

Usage: python tools/readme_figure.py [--out docs/img/headline.svg]

The figure is the comparison of the book's closing chapter (``book/findings.ipynb``):
on each of the three procedural worlds (seed 0, the default extractor), the mean
Recall@1 over the query conditions of the best single reference set, distance-matrix
averaging, pooling and HOPS, beside the same means of the paper's NetVLAD results on
the data set each world stands for (``hopslite.experiments.paper``). The worlds and
their descriptors come from the cache (``make cache``), or are computed on first use.
"""

from __future__ import annotations

import argparse
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "img" / "headline.svg"


def comparison():
    """The findings chapter's table: book and paper Recall@1 per (world, query)."""
    from hopslite.data.corpus import book_worlds, dataset_descriptors
    from hopslite.experiments.chapters.findings import paper_comparison
    from hopslite.experiments.tables import multi_reference_table

    tables = {}
    for name, ds in book_worlds().items():
        # the paper's protocol: SFU-Mountain's Table 3 has no night row or column
        conditions = [c for c in ds.conditions if not (name == "forest" and c == "night")]
        descriptors = dataset_descriptors(ds, "default", conditions)
        tables[name] = multi_reference_table(
            descriptors, ds.tolerance, methods=["single", "dmat mean", "pooling", "hops"]
        )
    return paper_comparison(tables)


def draw(table, out: Path) -> None:
    """Grouped bars: one group per world, book filled and paper outlined, per method."""
    import matplotlib.pyplot as plt  # savefig writes SVG from any backend
    import numpy as np

    from hopslite.experiments.chapters.findings import WORLD_DATASET
    from hopslite.maps import BEST_SINGLE
    from hopslite.report.plotting import METHOD_COLORS, use_book_style

    use_book_style()
    plt.rcParams["svg.hashsalt"] = "hopslite"  # the same file for the same figures
    means = table.groupby(level="world", sort=False).mean()
    methods = list(table["book"].columns)
    colours = {m: METHOD_COLORS[BEST_SINGLE if m == "best single" else m] for m in methods}
    worlds = list(means.index)
    fig, ax = plt.subplots(figsize=(6.9, 3.2), layout="constrained")
    width = 0.9 / (2 * len(methods))
    for i, method in enumerate(methods):
        for j, source in enumerate(("book", "paper")):
            x = np.arange(len(worlds)) - 0.45 + width * (2 * i + j + 0.5)
            filled = source == "book"
            ax.bar(
                x,
                means[(source, method)],
                width,
                color=colours[method] if filled else "white",
                edgecolor=colours[method],
                linewidth=1.2,
                label=f"{method}" if filled else None,
            )
    ax.set_xticks(np.arange(len(worlds)), [f"{w} world / {WORLD_DATASET[w]}" for w in worlds])
    ax.set_ylabel("mean Recall@1 (%)")
    ax.set_ylim(0, 100)
    ax.set_title(
        "filled: this book (procedural worlds, seed 0, default extractor)\n"
        "outlined: the paper (NetVLAD, the real data set)",
        fontsize="medium",
    )
    ax.legend(ncols=len(methods), loc="upper left", frameon=False, fontsize="small")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="svg", metadata={"Date": None, "Creator": None})
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    draw(comparison(), args.out)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
