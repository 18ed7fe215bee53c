"""The projection chapter's verdicts follow from the statistics they read."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl

proj = hl.chapters.projection


def test_implementations_text_agrees_only_when_every_t_is_below_two():
    agree = proj.implementations_text(pd.Series([0.5, -1.2, 1.9], index=[64, 128, 256]))
    assert agree.startswith("\n{numref}`tab-proj-sklearn-recall`: Recall@1 in %")
    assert "is less than two standard errors at every dimension\n(largest magnitude 1.90" in agree
    assert "signs +, -, + for 64, 128, 256\ndimensions" in agree
    assert "the two implementations agree within their seed-to-seed spread." in agree
    differ = proj.implementations_text(pd.Series([2.5, -0.3, -2.0], index=[64, 128, 256]))
    assert "two standard errors or more at 64, 256 dimensions" in differ
    assert "differ by more than their spread would explain at some dimension." in differ
    with pytest.raises(ValueError, match="empty"):
        proj.implementations_text(pd.Series([], dtype=float))


def _mean(hops):
    index = pd.MultiIndex.from_tuples(
        [("night_right", "HOPS", 1024), ("night_right", "best single", 1024)]
        + [("night_right", "best single", 4096)]
    )
    return pd.Series([hops, 40.0, 45.0], index=index)


def test_gardens_point_outcome_needs_hops_above_both_single_recalls():
    held = proj.gardens_point_outcome(_mean(45.0))
    assert held["verdict"] == "holds"
    assert held["outcome"] == (
        "HOPS at 1024 D finds 45.0 % of the `night_right` queries. The best single set finds "
        "40.0 % at the same dimension and 45.0 % at 4096 D: the prediction holds."
    )
    assert proj.gardens_point_outcome(_mean(44.9))["verdict"] == "does not hold"
    missing = proj.gardens_point_outcome(None)
    assert missing["verdict"] is None and "With Gardens Point installed" in missing["outcome"]


def _sweep(dataset, query, full_dim=64):
    rows = []
    for method, reference in (("HOPS", "all others"), ("best single", "sunny")):
        for dim in (16, 32, full_dim):
            for seed in (0, 1):
                rows.append(
                    {
                        "dataset": dataset,
                        "query": query,
                        "method": method,
                        "reference": reference,
                        "dim": dim,
                        "seed": seed,
                        "recall": 0.5 + dim / 200 + seed / 100,
                        "full_dim": full_dim,
                        "projected": dim < full_dim,
                    }
                )
    return pd.DataFrame(rows)


def test_the_figures_have_a_panel_per_query_set_and_one_legend_panel():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sweep = pd.concat([_sweep("urban", "dusk"), _sweep("forest", "wet")], ignore_index=True)
    fig = hl.report.projection.sweep_figure(sweep, ticks=[16, 32, 64])
    assert len(fig.axes) == 9 and tuple(fig.get_size_inches()) == pytest.approx((7.2, 9))
    assert fig.axes[1].get_title() == "forest: wet queries\n(best single: sunny)"
    assert fig.axes[-1].get_legend() is not None and not fig.axes[-1].axison
    many = pd.concat([_sweep("urban", f"q{i}") for i in range(9)], ignore_index=True)
    assert len(hl.report.projection.sweep_figure(many, ticks=[16, 64]).axes) == 12
    gp = pd.concat([_sweep("gp", q) for q in ("a", "b")], ignore_index=True)
    fig = hl.report.projection.gardens_point_figure(gp, ["a", "b"], ticks=[16, 32, 64])
    assert [ax.get_title() for ax in fig.axes] == ["a queries", "b queries"]
    assert all(ax.get_legend() is not None for ax in fig.axes)
    assert np.isclose(fig.get_size_inches()[0], 6)
    plt.close("all")
