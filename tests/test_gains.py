"""hopslite.report.gains (the multi-reference figures) and hopslite.report.glued."""

import sys

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

from hopslite.experiments.tables import multi_reference_table  # noqa: E402
from hopslite.experiments.verdicts import paired_differences  # noqa: E402
from hopslite.report import gains, glued  # noqa: E402
from hopslite.report.plotting import HOPS_COLOR, illegible_text, use_book_style  # noqa: E402


def _table(seed):
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((80, 16))
    d = {c: places + s * rng.standard_normal((80, 16)) for c, s in zip("abc", (0.9, 1.0, 1.5))}
    return multi_reference_table(d, methods=["single", "dmat mean", "pooling", "hops"])


def test_recall_bars_one_panel_per_table_a_bar_per_row_and_query():
    use_book_style()
    tabs = {"one": _table(0), "two": _table(1)}
    fig = gains.recall_bars(tabs)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == ["one", "two"]
    for ax, t in zip(axes, tabs.values()):
        heights = sorted(round(p.get_height(), 6) for p in ax.patches)
        want = [
            t.best_single,
            t.recall.loc["dMat mean"],
            t.recall.loc["Pooling"],
            t.recall.loc["HOPS"],
        ]
        assert heights == sorted(round(float(v), 6) for s in want for v in s)
    assert len(fig.legends) == 1  # one legend for the panels, which share their colours
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["best single", "dMat mean", "Pooling", "HOPS", "oracle"]
    assert illegible_text(fig) == []
    matplotlib.pyplot.close(fig)
    with pytest.raises(ValueError, match="1 to 4"):
        gains.recall_bars({})


def test_difference_dots_fill_only_what_holm_keeps_significant():
    use_book_style()
    frame = pd.DataFrame(
        {"points": [5.0, -2.0, 1.0], "p": [0.001, 0.03, 0.5]}, index=["w: a", "w: b", "w: c"]
    )
    fig = gains.difference_dots({"vs pooling": frame})
    ax = fig.axes[0]
    filled, hollow = ax.collections[0], ax.collections[1]
    # Holm over 3: 0.003, 0.06, 0.5: only the first stays below 0.05
    assert filled.get_offsets().tolist() == [[5.0, 0.0]]
    assert sorted(hollow.get_offsets()[:, 0].tolist()) == [-2.0, 1.0]
    assert matplotlib.colors.to_hex(filled.get_facecolor()[0]) == HOPS_COLOR
    assert [t.get_text() for t in ax.get_yticklabels()] == list(frame.index)
    assert illegible_text(fig) == []
    matplotlib.pyplot.close(fig)
    with pytest.raises(ValueError, match="same rows"):
        gains.difference_dots({"a": frame, "b": frame.iloc[:2]})


def test_difference_dots_accept_paired_differences():
    d = paired_differences(_table(2), against=["Pooling"]).droplevel("side")
    fig = gains.difference_dots({"pooling": d})
    assert len(fig.axes[0].get_yticklabels()) == 3
    matplotlib.pyplot.close(fig)


def test_plain_turns_numpy_scalars_into_python_numbers():
    assert type(glued.plain(np.float32(1.5))) is float and type(glued.plain(np.int64(2))) is int
    assert glued.plain(True) is True and glued.plain("x") == "x"


def test_glue_without_myst_nb_writes_what_myst_nb_reads(monkeypatch):
    shown = []
    import IPython.display

    monkeypatch.setitem(sys.modules, "myst_nb", None)  # import fails
    monkeypatch.setattr(IPython.display, "display", lambda obj, **kw: shown.append((obj, kw)))
    glued.glue("gain", np.float64(2.5))
    ((bundle, kw),) = shown
    assert bundle == {"application/papermill.record/text/plain": "2.5"}
    assert kw["raw"] is True and kw["metadata"]["scrapbook"]["name"] == "gain"
    with pytest.raises(ValueError, match="name"):
        glued.glue("", 1)


@pytest.mark.parametrize("value", [2.5, 3, "ahead", [1, 2]])
def test_glue_writes_what_myst_nb_glue_writes(monkeypatch, value):
    """The same display call as myst-nb's own glue (display=False), without importing it."""
    myst_glue = pytest.importorskip("myst_nb.ext.glue")
    import IPython.display

    shown = []
    record = lambda obj, **kw: shown.append((obj, kw))  # noqa: E731
    monkeypatch.setattr(IPython.display, "display", record)
    monkeypatch.setattr(myst_glue, "ipy_display", record)
    glued.glue("gain", value)
    myst_glue.glue("gain", value, display=False)
    ours, theirs = shown
    assert ours == theirs


def test_book_and_paper_gains_plots_both_sources_in_both_panels():
    from hopslite.experiments.chapters.findings import paper_comparison

    use_book_style()
    t = _table(3)
    t.recall.columns = ["spring", "summer", "fall"]
    t.recall.index = ["spring", "summer", "fall", "dMat mean", "Pooling", "HOPS"]
    t.single_rows = ["spring", "summer", "fall"]
    comparison = paper_comparison({"railway": t})
    fig = gains.book_and_paper_gains(comparison)
    assert [len(ax.collections) for ax in fig.axes] == [2, 2] and len(fig.legends) == 1
    book = comparison["book"]
    assert sorted(fig.axes[0].collections[0].get_offsets()[:, 0].round(6).tolist()) == sorted(
        (book["HOPS"] - book["best single"]).round(6).tolist()
    )
    assert illegible_text(fig) == []
    matplotlib.pyplot.close(fig)


def test_scrolling_table_wraps_the_frames_html_in_a_scrolling_box():
    frame = pd.DataFrame({"paper": ["87 of 90"], "worlds": ["16 of 16 <all>"]}, index=["claim"])
    obj = glued.scrolling_table(frame)
    html = obj._repr_html_()
    assert html.startswith('<div style="overflow-x: auto;') and html.endswith("</div>")
    assert "<table" in html and "87 of 90" in html and "&lt;all&gt;" in html  # escaped
    assert "16 of 16 <all>" in repr(obj)
