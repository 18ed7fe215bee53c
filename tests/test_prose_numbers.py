"""tools/prose_numbers.py: every decimal of a chapter's prose is an output, the paper's, or explained."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

import prose_numbers  # noqa: E402


def _notebook(markdown, printed, markdown_output=None):
    outputs = [
        {"output_type": "stream", "name": "stdout", "text": [printed]},
        {"output_type": "execute_result", "data": {"text/plain": ["0.4567"]}},
    ]
    if markdown_output is not None:
        outputs.append(
            {
                "output_type": "display_data",
                "data": {"text/markdown": [markdown_output], "text/plain": ["<Markdown>"]},
            }
        )
    return {
        "cells": [
            {"cell_type": "markdown", "source": [markdown]},
            {"cell_type": "code", "source": ["print(...)"], "outputs": outputs},
        ]
    }


def _numbers(found):
    return [number for _, number, _ in found]


def test_lists_only_numbers_no_output_shows():
    text = "Recall 44.9 %, a share of 45.7 %, a cosine of 0.46, stale 12.3 and −1.5. $$x = 9.99$$"
    found = prose_numbers.unmatched_numbers(_notebook(text, "recall 0.4489, delta -1.52"))
    assert _numbers(found) == ["12.3"]
    assert found[0][0] == 0 and "stale 12.3" in found[0][2]


def test_markdown_rendered_by_a_code_cell_counts_as_shown():
    nb = _notebook("as computed above, 71.3 %", "", markdown_output="HOPS reaches **71.3 %** here")
    assert prose_numbers.unmatched_numbers(nb) == []
    assert _numbers(
        prose_numbers.unmatched_numbers(_notebook("as computed above, 71.3 %", ""))
    ) == ["71.3"]


def test_paper_numbers_count_only_where_the_paragraph_names_the_paper():
    paper = {69.7, 59.7}
    text = "The paper reports 69.7 % (Table 8).\n\nOur map reaches 59.7 %."
    found = prose_numbers.unmatched_numbers(_notebook(text, ""), paper)
    assert _numbers(found) == ["59.7"]
    found = prose_numbers.unmatched_numbers(_notebook("Table 3 gives 59.7 and 12.5.", ""), paper)
    assert _numbers(found) == ["12.5"]


def test_allow_list_explains_a_number_only_with_its_words():
    explained = {r"\\lambda = 0\.7": "a parameter fixed in advance"}
    text = r"We fix $\lambda = 0.7$ in advance; recall moves by 0.7 points."
    found = prose_numbers.unmatched_numbers(_notebook(text, ""), explained=explained)
    assert len(found) == 1 and "moves by 0.7" in found[0][2]


def test_allow_list_entries_name_converted_chapters_and_give_a_reason():
    for (chapter, pattern), reason in prose_numbers.EXPLAINED.items():
        assert chapter == "*" or chapter in prose_numbers.CONVERTED, chapter
        assert len(reason.split()) >= 3, (chapter, pattern)
    assert set(prose_numbers.CONVERTED) >= {"scaling", "beyond"}


def test_section_and_exercise_numbers_are_explained_in_every_chapter():
    text = (
        "As the paper says (sections 4.2 and 4.4; its section 4.7), see **Exercise 4.1**. "
        "The section reached 81.3 %."
    )
    found = prose_numbers.unmatched_numbers(
        _notebook(text, ""), explained=prose_numbers.explained_for("any")
    )
    assert _numbers(found) == ["81.3"]


def test_paper_numbers_read_the_package_tables_and_the_tex(tmp_path):
    numbers = prose_numbers.paper_numbers(None)
    assert 69.7 in numbers  # supplementary Table 8, all references (hopslite.experiments.paper)
    tex = tmp_path / "paper.tex"
    tex.write_text(r"accuracy above 99.83\% in section 4.7")
    assert {99.83, 4.7} <= prose_numbers.paper_numbers(tex)
    assert 99.83 not in numbers


def _write(tmp_path, name, nb):
    path = tmp_path / f"{name}.ipynb"
    path.write_text(json.dumps(nb))
    return str(path)


def test_strict_fails_only_on_converted_chapters(tmp_path, capsys):
    stale = _notebook("a stale result, 12.3 %", "nothing")
    converted = _write(tmp_path, prose_numbers.CONVERTED[0], stale)
    other = _write(tmp_path, "not_a_converted_chapter", stale)
    assert prose_numbers.main(["--strict", "--tex", "none", other]) == 0
    assert "reported only" in capsys.readouterr().out
    assert prose_numbers.main(["--strict", "--tex", "none", converted, other]) == 1
    assert "12.3" in capsys.readouterr().out
    assert prose_numbers.main(["--tex", "none", converted]) == 0  # without --strict: a report
    clean = _write(tmp_path, prose_numbers.CONVERTED[0], _notebook("the result, 12.3 %", "12.3"))
    assert prose_numbers.main(["--strict", "--tex", "none", clean]) == 0


def test_refuses_a_notebook_without_outputs(tmp_path):
    path = tmp_path / "chapter.ipynb"
    nb = _notebook("44.9", "")
    del nb["cells"][1]["outputs"]
    path.write_text(json.dumps(nb))
    with pytest.raises(SystemExit, match="no outputs"):
        prose_numbers.main([str(path)])
