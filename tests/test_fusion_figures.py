"""Figures of the fusion and regimes chapters: legible, one legend per panel, no colour reused."""

import numpy as np
import pandas as pd
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

from hopslite.report import fusion as figures  # noqa: E402
from hopslite.report.plotting import illegible_text, use_book_style  # noqa: E402


def curve(n, start):
    return pd.DataFrame(
        {
            "hops": np.linspace(start, start + 20, n),
            "best_single": np.full(n, start),
            "single": np.full(n, start - 5),
            "added": [f"c{i}" for i in range(n)],
        },
        index=pd.RangeIndex(1, n + 1, name="n_fused"),
    )


@pytest.fixture(autouse=True)
def style():
    use_book_style()
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def test_fusion_figures_are_legible_and_never_reuse_a_colour():
    six = [f"q{i}" for i in range(6)]
    fig = figures.fusion_curves_figure({q: curve(5, 10 * i) for i, q in enumerate(six)}, six)
    assert len(fig.axes) == 6 and not illegible_text(fig)
    overview = {
        "railway": {q: curve(3, i) for i, q in enumerate("abcd")},
        "forest": {q: curve(5, i) for i, q in enumerate("efghij")},
    }
    fig = figures.fusion_overview_figure(overview, {"railway": "railway"})
    colours = [line.get_color() for ax in fig.axes for line in ax.get_lines()]
    assert len(colours) == 10 == len(set(colours))  # fall and dry never share a colour
    assert all(ax.get_legend() is not None for ax in fig.axes) and not illegible_text(fig)


def test_error_and_variant_figures():
    rng = np.random.default_rng(0)
    errors = {
        q: {"best single (a)": rng.integers(-20, 20, 200), "HOPS": rng.integers(-3, 3, 200)}
        for q in ("dusk", "night", "rain")
    }
    fig = figures.error_density_figure(errors)
    assert [len(ax.get_legend().get_texts()) for ax in fig.axes] == [2, 2, 2]
    rows = [
        {"world": w, "variant": v, "draw": 0, "query": q, "hops": 50.0, "pooling": 40.0 + i}
        for w in ("urban", "forest")
        for i, v in enumerate(["book's world", "norm scales"])
        for q in ("x", "y")
    ]
    fig = figures.variant_gaps_figure(pd.DataFrame(rows))
    assert len(fig.axes) == 2 and not illegible_text(fig)
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == 2


def test_prediction_box_is_one_admonition_with_a_row_per_prediction():
    box = figures.prediction_box(
        {1: "a", 2: "b"}, {1: "x", 2: "y"}, "https://e/p.md", label="p.md"
    )
    assert box.startswith(":::{admonition} Prediction, written before the computation")
    assert box.endswith(":::") and "[p.md](https://e/p.md)" in box
    assert "| 1. a | x |" in box and "| 2. b | y |" in box
