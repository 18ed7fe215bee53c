"""tools/compare_outputs.py: executed notebooks' text outputs compared cell by cell."""

import io
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

import compare_outputs  # noqa: E402


def _cell(cell_id, *outputs):
    return {"cell_type": "code", "id": cell_id, "source": ["x"], "outputs": list(outputs)}


def _stream(text, name="stdout"):
    return {"output_type": "stream", "name": name, "text": [text]}


def _result(**mimes):
    data = {k.replace("_", "/"): [v] for k, v in mimes.items()}
    return {"output_type": "execute_result", "data": data, "execution_count": 1}


def _write(folder: Path, name: str, cells) -> None:
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(json.dumps({"cells": cells, "nbformat": 4, "nbformat_minor": 5}))


def _run(tmp_path, before, after, timing=None):
    _write(tmp_path / "b", "ch.ipynb", before)
    _write(tmp_path / "a", "ch.ipynb", after)
    out = io.StringIO()
    n = compare_outputs.compare_folders(
        tmp_path / "b", tmp_path / "a", out=out, timing_cells={} if timing is None else timing
    )
    return n, out.getvalue()


def test_identical_outputs_report_no_difference(tmp_path):
    cells = [
        _cell(
            "c1",
            _stream("Recall@1 = 45.9 %\n"),
            _result(text_plain="0.25", text_html="<b>0.25</b>"),
        )
    ]
    n, text = _run(tmp_path, cells, cells)
    assert n == 0
    assert "0 difference(s) in 1 common notebooks (1 cells, 3 text outputs compared)" in text


def test_a_changed_last_digit_is_printed_with_its_cell(tmp_path):
    n, text = _run(
        tmp_path,
        [_cell("c1", _stream("Recall@1 = 45.9 %\n"))],
        [_cell("c1", _stream("Recall@1 = 45.8 %\n"))],
    )
    assert n == 1
    assert "ch.ipynb cell c1: outputs differ" in text
    assert "-Recall@1 = 45.9 %" in text and "+Recall@1 = 45.8 %" in text


def test_a_stream_split_into_other_chunks_is_the_same_text(tmp_path):
    n, _ = _run(
        tmp_path,
        [_cell("c1", _stream("a\nb\n"), _stream("c\n"))],
        [_cell("c1", _stream("a\n"), _stream("b\nc\n"))],
    )
    assert n == 0
    n, _ = _run(
        tmp_path,
        [_cell("c1", _stream("a\n"), _stream("b\n", "stderr"))],
        [_cell("c1", _stream("b\n", "stderr"), _stream("a\n"))],
    )
    assert n == 1  # stdout and stderr are not merged with each other


def test_each_mime_type_is_compared(tmp_path):
    for mime in ("text_plain", "text_markdown", "text_html"):
        n, text = _run(
            tmp_path,
            [_cell("c1", _result(**{mime: "a 1"}))],
            [_cell("c1", _result(**{mime: "a 2"}))],
        )
        assert n == 1, mime
        assert mime.replace("_", "/") in text


def test_stderr_and_errors_are_compared(tmp_path):
    n, text = _run(
        tmp_path,
        [_cell("c1", _stream("warn\n", "stderr"), _stream("1\n"))],
        [_cell("c1", _stream("1\n"))],
    )
    assert n == 1
    assert (
        "cell c1: only stderr differs" in text
        and "-warn" in text
        and "(1 of them in stderr only)" in text
    )
    err = {"output_type": "error", "ename": "ValueError", "evalue": "bad", "traceback": []}
    n, text = _run(tmp_path, [_cell("c1")], [_cell("c1", err)])
    assert n == 1 and "ValueError: bad" in text


def test_object_addresses_are_masked_and_counted(tmp_path):
    n, text = _run(
        tmp_path,
        [_cell("c1", _result(text_plain="<Styler at 0x7f00aa>"))],
        [_cell("c1", _result(text_plain="<Styler at 0x7f11bb>"))],
    )
    assert n == 0
    assert "masked by ADDRESS: 2 in ch.ipynb" in text


def test_styler_ids_are_masked_but_their_cells_compared(tmp_path):
    html = '<style>#T_{0}_row0_col0 {{color: red}}</style><table id="T_{0}"><td id="T_{0}_row0_col0">{1}</td>'
    n, text = _run(
        tmp_path,
        [_cell("c1", _result(text_html=html.format("3fa1c", "45.9")))],
        [_cell("c1", _result(text_html=html.format("b0e27", "45.9")))],
    )
    assert n == 0 and "masked by STYLER_ID: 6 in ch.ipynb" in text
    n, _ = _run(
        tmp_path,
        [_cell("c1", _result(text_html=html.format("3fa1c", "45.9")))],
        [_cell("c1", _result(text_html=html.format("b0e27", "45.8")))],
    )
    assert n == 1


def test_timing_cells_mask_numbers_only(tmp_path):
    timing = {("ch.ipynb", "t"): "prints seconds"}
    n, text = _run(
        tmp_path,
        [_cell("t", _stream("3 tables in 1.2 s\n")), _cell("u", _stream("1.2\n"))],
        [_cell("t", _stream("3 tables in 2.9 s\n")), _cell("u", _stream("1.2\n"))],
        timing,
    )
    assert n == 0
    assert "masked by TIMING_CELLS: 4 in ch.ipynb cell t" in text
    # the words of a timing cell are still compared, and other cells are not masked
    n, _ = _run(
        tmp_path,
        [_cell("t", _stream("3 tables in 1.2 s\n"))],
        [_cell("t", _stream("3 maps in 1.2 s\n"))],
        timing,
    )
    assert n == 1
    n, _ = _run(tmp_path, [_cell("u", _stream("1.2\n"))], [_cell("u", _stream("1.3\n"))], timing)
    assert n == 1


def test_a_timing_rule_that_masks_nothing_is_reported(tmp_path):
    _, text = _run(tmp_path, [_cell("c1")], [_cell("c1")], {("ch.ipynb", "gone"): "old cell"})
    assert "TIMING_CELLS rule for ch.ipynb cell gone masked nothing" in text


def test_missing_cells_and_notebooks_are_differences(tmp_path):
    n, text = _run(tmp_path, [_cell("c1"), _cell("c2")], [_cell("c1")])
    assert n == 1 and "only before ['c2']" in text
    _write(tmp_path / "b", "other.ipynb", [])
    out = io.StringIO()
    assert (
        compare_outputs.compare_folders(tmp_path / "b", tmp_path / "a", out=out, timing_cells={})
        == 2
    )
    assert "other.ipynb: only in before" in out.getvalue()


def test_timing_cells_name_existing_chapter_cells():
    book = Path(__file__).resolve().parents[1] / "book"
    for (name, cell_id), reason in compare_outputs.TIMING_CELLS.items():
        ids = [c.get("id") for c in json.loads((book / name).read_text())["cells"]]
        assert cell_id in ids, (name, cell_id, reason)


def test_command_line_exit_status(tmp_path):
    _write(tmp_path / "b", "ch.ipynb", [_cell("c1", _stream("1\n"))])
    _write(tmp_path / "a", "ch.ipynb", [_cell("c1", _stream("1\n"))])
    assert compare_outputs.main([str(tmp_path / "b"), str(tmp_path / "a")]) == 0
    _write(tmp_path / "a", "ch.ipynb", [_cell("c1", _stream("2\n"))])
    assert compare_outputs.main([str(tmp_path / "b"), str(tmp_path / "a")]) == 1
