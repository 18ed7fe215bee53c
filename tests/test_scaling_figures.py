"""Figures of the cost chapter: one line per method or dimension, legible at the column."""

import numpy as np
import pandas as pd
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import hopslite as hl  # noqa: E402
from hopslite.report import scaling as figures  # noqa: E402
from hopslite.report.plotting import illegible_text, use_book_style  # noqa: E402


@pytest.fixture(autouse=True)
def style():
    import matplotlib.pyplot as plt

    plt.switch_backend("Agg")  # another test may have left the SVG backend behind
    use_book_style()
    yield
    plt.close("all")


def test_capacity_figure_draws_theory_simulation_and_capacity_per_dimension():
    k = np.array([1, 4, 16])
    frame = pd.concat(
        [pd.DataFrame({"dim": n, "n_sets": k, "recall": 1 / np.sqrt(k)}) for n in (64, 128)]
    )
    fig = figures.capacity_figure(frame, frame, {64: 5.0, 128: 10.0})
    ax = fig.axes[0]
    assert len(ax.get_lines()) == 6  # theory, points, capacity for each of two dimensions
    assert ax.get_xscale() == "log" and not illegible_text(fig)
    assert [t.get_text() for t in ax.get_legend().get_texts()][:2] == [
        "theory, n = 64",
        "simulation, n = 64",
    ]


def test_timing_figure_labels_the_fixed_size_of_each_panel():
    rows = [
        {"method": m, "n_places": p, "n_sets": s, "ms_per_query": 0.1 * s * p / 1000}
        for m in ("hops", "pooling", "dmat mean")
        for p, s in [(2000, 1), (2000, 2), (500, 4), (2000, 4)]
    ]
    t = pd.DataFrame(rows)
    names = {"hops": "HOPS", "pooling": "pooling", "dmat mean": "dmat mean"}
    fig = figures.timing_figure(t[t.n_places == 2000], t[t.n_sets == 4], names)
    left, right = fig.axes
    assert left.get_xlabel() == "K, reference sets (M = 2,000)"
    assert right.get_xlabel() == "M, places (K = 4)"
    assert len(left.get_lines()) == len(right.get_lines()) == 3 and not illegible_text(fig)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == list(names.values())


def test_memory_figure_one_line_per_method_and_dimension_and_the_machine_band():
    ext = hl.scaling.extrapolate(
        [10**6, 10**9], [1, 10], [512, 4096, 10752], flops_per_second=1e11, bytes_per_second=1e10
    )
    ext["method"] = ext.method.map({"hops": "HOPS (any K) / single", "pooling": "pooling or dmat"})
    fig = figures.memory_figure(ext)
    assert [ax.get_title() for ax in fig.axes] == ["float32", "1-bit"]
    assert all(len(ax.get_lines()) == 6 for ax in fig.axes) and not illegible_text(fig)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "pooling or dmat, K = 10, 4,096 D" in labels and "one machine, 24-64 GiB" in labels


def test_index_bytes_figure_one_panel_per_size_and_pq_lines():
    rows = [
        {"method": m, "index": i, "bytes_per_place": b * k, "recall": r}
        for m, k, r in (("single", 1, 0.4), ("pooling", 4, 0.6), ("hops", 1, 0.7))
        for i, b in (("exact", 512), ("IVF-PQ 8 B", 16), ("IVF-PQ 16 B", 24))
    ]
    model = {10**4: pd.DataFrame(rows), 3 * 10**4: pd.DataFrame(rows)}
    fig = figures.index_bytes_figure(
        model, {"single": "single", "pooling": "pooling", "hops": "HOPS"}
    )
    assert [ax.get_title() for ax in fig.axes] == ["M = 10,000", "M = 30,000"]
    assert all(len(ax.get_lines()) == 6 for ax in fig.axes) and not illegible_text(fig)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["single", "pooling", "HOPS"]


def test_model_figures_of_the_scaling_chapter():
    ch = hl.chapters.scaling
    runs = ch.shift_noise_runs(dim=16, n_places=20, shifts=(0, 2), noises=(0.5, 2))
    fig = figures.shift_noise_figure(runs)
    assert len(fig.axes[0].get_lines()) == 6 and len(fig.axes[1].get_lines()) == 2
    curves = ch.snr_curves((1, 4), dim=32, n_places=20, grid_points=10)
    fig = figures.snr_figure(curves)
    assert len(fig.axes[0].get_lines()) == 7  # theory, points, ceiling twice, sqrt(K)
    points, lines = ch.recall_curves(dims=(16, 32), n_places=(20,), ks=(1, 2), max_sets=2)
    fig = figures.recall_figure(points, lines)
    assert [ax.get_title() for ax in fig.axes] == ["n = 16 dimensions", "n = 32 dimensions"]
    sim, pred = ch.dimension_sweep((16, 32), n_places=20, grid_points=4)
    fig = figures.dimension_figure(sim, pred, marked=16)
    assert len(fig.axes[1].get_lines()) == 3 and not illegible_text(fig)
