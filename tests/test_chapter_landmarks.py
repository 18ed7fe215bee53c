"""The landmarks chapter's exercises: the memory sweep, its sentences and the toy's findings."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

lmk = hl.chapters.landmarks


def _landmark_data(rng, n_labels=30, dim=64, noise=2.5):
    centres = rng.standard_normal((n_labels, dim)).astype(np.float32)
    ref_labels = np.repeat(np.arange(n_labels), 8)
    refs = centres[ref_labels] + noise * rng.standard_normal((len(ref_labels), dim))
    queries = centres + noise * rng.standard_normal((n_labels, dim))
    return refs.astype(np.float32), ref_labels, queries.astype(np.float32), np.arange(n_labels)


def test_memory_sweep_is_the_projection_row_of_the_compression_table(rng):
    data = _landmark_data(rng)
    points = lmk.memory_sweep(*data, [8, 64], seed=0)
    assert list(points.index) == [8, 64] and list(points.columns) == ["memory_mib", "recall@1"]
    row = hl.experiments.landmarks.compression_table(
        *data, seeds=[0], projected_dim=8, one_per_landmark=False, pca=False
    ).iloc[-1]
    assert points.loc[8, "recall@1"] == row["recall@1"]
    assert points.loc[64, "memory_mib"] == pytest.approx(8 * points.loc[8, "memory_mib"])
    with pytest.raises(ValueError, match="dims is empty"):
        lmk.memory_sweep(*data, [])


def _table(hops=50.0, full=80.0):
    return pd.DataFrame(
        {"recall@1": [full, hops], "memory_mib": [8.0, 1.0]},
        index=["all references", "HOPS, one per landmark"],
    )


def test_memory_text_finds_the_first_dimension_that_reaches_hops():
    points = pd.DataFrame(
        {"memory_mib": [0.25, 0.5, 2.0], "recall@1": [40.0, 55.0, 79.0]},
        index=pd.Index([16, 32, 128], name="dim"),
    )
    text = lmk.memory_text(points, _table(), figure="{numref}`fig-lmk-memory`")
    assert text.startswith("\nIn {numref}`fig-lmk-memory` the projected references go from 79.0 %")
    assert "from 32 dimensions on (0.5 MiB, 50 % of the memory HOPS needs)" in text
    assert "At 128 dimensions" in text and "within 1.0 points of the full set (80.0 %)" in text
    never = lmk.memory_text(points, _table(hops=90.0), figure="Fig. 1")
    assert "stays below HOPS (90.0 %) at every dimension tried, up to the full 128" in never


def test_toy_findings_count_wins_and_find_where_the_full_set_leads():
    toy = pd.DataFrame(
        {
            "all references": [10.0, 20.0, 30.0, 35.0, 60.0],
            "HOPS, one per landmark": [15, 25, 28, 40, 50],
        },
        index=[
            "rho 0.005, beta 0",
            "rho 0.01, beta 0",
            "rho 0.02, beta 0",
            "rho 0.01, beta 0.01",
            "rho 0.01, beta 0.05",
        ],
    )
    f = lmk.toy_findings(toy)
    assert f == {
        "lmk_toy_wins": 2,
        "lmk_toy_settings": 3,
        "lmk_toy_lead": "from β = 0.05 the full set leads",
    }
    f = lmk.toy_findings(toy.iloc[:4])
    assert f["lmk_toy_lead"] == "even at β = 0.01 the full set does not lead"
    with pytest.raises(ValueError, match="beta > 0"):
        lmk.toy_findings(toy.iloc[:3])


def test_the_figures_show_the_landmarks_and_the_memory_points():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images = np.zeros((12, 4, 6, 3), dtype=np.uint8)
    labels = np.repeat([0, 1], 6)
    fig = hl.report.landmarks.examples_figure(images, labels, images[:2], np.array([0, 1]), [0, 1])
    assert len(fig.axes) == 12 and fig.get_size_inches()[1] == pytest.approx(3.2)
    assert [ax.get_title() for ax in fig.axes[:6]][-1] == "query"
    points = pd.DataFrame({"memory_mib": [0.5, 1.0], "recall@1": [40.0, 60.0]}, index=[16, 32])
    fig = hl.report.landmarks.memory_figure(points, _table())
    (ax,) = fig.axes
    assert ax.get_xscale() == "log" and len(ax.get_legend().get_texts()) == 3
    plt.close("all")
