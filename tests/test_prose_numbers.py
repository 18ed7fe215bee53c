"""tools/prose_numbers.py: the maintainer's check of numbers quoted in chapter prose."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))

import prose_numbers  # noqa: E402


def _notebook(markdown, printed):
    return {"cells": [
        {"cell_type": "markdown", "source": [markdown]},
        {"cell_type": "code", "source": ["print(...)"],
         "outputs": [{"output_type": "stream", "text": [printed]},
                     {"output_type": "execute_result", "data": {"text/plain": ["0.4567"]}}]},
    ]}


def test_lists_only_numbers_no_output_shows():
    text = "Recall 44.9 %, a share of 45.7 %, a cosine of 0.46, stale 12.3 and −1.5. $$x = 9.99$$"
    found = prose_numbers.unmatched_numbers(_notebook(text, "recall 0.4489, delta -1.52"))
    assert [number for _, number, _ in found] == ["12.3"]
    assert found[0][0] == 0 and "stale 12.3" in found[0][2]


def test_refuses_a_notebook_without_outputs(tmp_path):
    path = tmp_path / "chapter.ipynb"
    nb = _notebook("44.9", "")
    del nb["cells"][1]["outputs"]
    path.write_text(json.dumps(nb))
    with pytest.raises(SystemExit, match="no outputs"):
        prose_numbers.main([str(path)])
