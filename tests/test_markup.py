"""hl.report: numbered tables with an HTML view for Jupyter and a MyST view for the book."""

import numpy as np
import pandas as pd
import pytest

import hopslite as hl
from hopslite.report.markup import NumberedTable, pipe_table, table


def _frame():
    return pd.DataFrame(
        {"recall": [12.345, np.nan], "method": ["HOPS", "pooling"]},
        index=pd.Index(["urban", "forest"], name="world"),
    )


def test_markdown_is_a_named_myst_table_directive_with_formatted_cells():
    md = table(
        _frame(), "Recall@1 with $K$ references, `code`.", name="tab-x", fmt={"recall": "{:.1f}"}
    )._repr_markdown_()
    lines = md.splitlines()
    # a colon fence: a backtick fence's info string cannot hold the caption's backticks
    assert lines[0] == "::::{table} Recall@1 with $K$ references, `code`."
    assert lines[1] == ":name: tab-x"
    assert lines[3] == "| world | recall | method |"
    assert lines[4] == "|:---|---:|:---|"  # numbers right, text left
    assert lines[5] == "| urban | 12.3 | HOPS |"
    assert lines[6] == "| forest | - | pooling |"
    assert lines[-1] == "::::"


def test_html_shows_caption_and_the_same_digits():
    out = table(_frame(), "A caption.", name="tab-x", fmt={"recall": "{:.2f}"})._repr_html_()
    assert "A caption." in out and "12.35" in out and "12.345" not in out
    assert "<table" in out


def test_one_format_for_all_values_and_hidden_index():
    t = table(pd.DataFrame({"a": [1.0, 2.5]}), "c", name="tab-y", fmt="{:.0f}", index=False)
    assert t.header == ["a"] and t.rows == [["1"], ["2"]]  # format() rounds half to even


def test_multi_level_index_and_columns_are_flattened():
    frame = pd.DataFrame(
        [[1.0, 2.0]],
        columns=pd.MultiIndex.from_tuples([("S", "R@1"), ("S", "R@5")]),
        index=pd.MultiIndex.from_tuples([("urban", "night")], names=["world", "query"]),
    )
    t = table(frame, "c", name="tab-z")
    assert t.header == ["world", "query", "S / R@1", "S / R@5"]
    assert t.rows == [["urban", "night", "1.0", "2.0"]]


def test_columns_of_numbers_with_marks_are_right_aligned():
    md = pipe_table(
        ["m", "a", "b"], [["x", "**1.0**", "p"], ["y", "<u>2.5</u>", "-"], ["z", "*3*", "q"]]
    )
    assert md.splitlines()[1] == "|:---|---:|:---|"


def test_pipe_characters_in_cells_are_escaped():
    assert pipe_table(["a", "b"], [["x|y", "1"]]).splitlines()[2] == "| x\\|y | 1 |"


def test_multi_reference_table_keeps_the_paper_marks_and_hops_colour():
    rng = np.random.default_rng(0)
    place = rng.normal(size=(40, 32))
    descs = {c: hl.l2_normalize(place + 0.9 * rng.normal(size=place.shape)) for c in "abc"}
    mrt = hl.multi_reference_table(descs, tolerance=0)
    t = table(mrt, mrt.caption(), name="tab-mrt", oracle=True)
    header, rows = hl.report.markdown_cells(mrt, 1, oracle=True)
    assert t.header == header and len(t.rows) == len(rows)
    md = t.to_markdown()
    assert "**" in md and "<u>" in md  # best multi bold, best single underlined
    assert hl.report.plotting.HOPS_COLOR in md
    assert "| *oracle (any single)* |" in md  # italic, as in the styled HTML
    # the same cells as the package's own Markdown export
    assert hl.report.to_markdown(mrt, oracle=True).splitlines()[2:] == [
        line.replace('<span style="color: #1f77b4; font-weight: bold">HOPS</span>', "HOPS")
        for line in md.splitlines()[5:-1]
    ]


@pytest.mark.parametrize("name", ["Tab-x", "tab_x", "tab--x", "", "tab-x-", 3])
def test_bad_names_are_refused(name):
    with pytest.raises(ValueError, match="name"):
        table(_frame(), "c", name=name)


@pytest.mark.parametrize("caption", ["", "   ", "two\nlines", None])
def test_bad_captions_are_refused(caption):
    with pytest.raises(ValueError, match="caption"):
        table(_frame(), caption, name="tab-x")


def test_bad_data_is_refused_with_a_clear_message():
    with pytest.raises(TypeError, match="DataFrame"):
        table(np.zeros((2, 2)), "c", name="tab-x")
    with pytest.raises(ValueError, match="empty"):
        table(pd.DataFrame(), "c", name="tab-x")
    with pytest.raises(ValueError, match="not in the table"):
        table(_frame(), "c", name="tab-x", fmt={"nope": "{:.1f}"})
    with pytest.raises(ValueError, match="cells"):
        NumberedTable(["a", "b"], [["1"]], caption="c", name="tab-x")


def test_a_named_column_axis_heads_the_index_column():
    frame = pd.DataFrame(
        [[1, 0], [0, 1]],
        index=pd.Index(["a", "b"], name="true"),
        columns=pd.Index(["a", "b"], name="predicted"),
    )
    assert table(frame, "c", name="tab-c", fmt="{}").header == ["true \\ predicted", "a", "b"]


def test_numpy_nan_shows_as_na_rep():
    from hopslite.report.markup import _format_value

    for nan in (float("nan"), np.float32("nan"), np.float64("nan")):
        assert _format_value(nan, "{:.2f}", "-") == "-"
    assert _format_value(np.float32(0.5), "{:.2f}", "-") == "0.50"
