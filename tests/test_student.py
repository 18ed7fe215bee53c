"""tools/student.py: student copies keep every exercise and drop every solution."""

import json
import re
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

from stage_book import chapter_notebooks  # noqa: E402
from student import YOUR_SOLUTION, main, student_notebook  # noqa: E402


def _md(text):
    return {"cell_type": "markdown", "id": "m", "metadata": {}, "source": text}


def _code(text, outputs=()):
    return {
        "cell_type": "code",
        "id": "c",
        "metadata": {},
        "execution_count": 3,
        "outputs": list(outputs),
        "source": text,
    }


def _src(cell):
    return "".join(cell["source"])


def test_solutions_are_removed_and_exercises_kept():
    nb = {
        "cells": [
            _md("# Title"),
            _code("x = 1", outputs=[{"output_type": "stream", "name": "stdout", "text": "1"}]),
            _md(
                "Prose before.\n\n```{exercise}\n:label: ex-a\n\nDo A.\n```\n\n"
                "```{solution-start} ex-a\n:class: dropdown\n```\n\nThe answer to A is"
            ),
            _code("answer_a()"),
            _md(
                "more of A.\n\n```{solution-end}\n```\n\n```{exercise}\n:label: ex-b\n\nDo B.\n```\n\n"
                "````{solution} ex-b\n:class: dropdown\n\nB is ```b```.\n````\n\nAfter B."
            ),
            _code("y = 2"),
        ]
    }
    out = student_notebook(nb)
    text = "\n".join(_src(c) for c in out["cells"])
    assert "Do A." in text and "Do B." in text and "Prose before." in text and "After B." in text
    assert (
        "answer" not in text
        and "B is" not in text
        and "solution" not in text.replace(YOUR_SOLUTION, "")
    )
    codes = [_src(c) for c in out["cells"] if c["cell_type"] == "code"]
    assert codes == ["x = 1", YOUR_SOLUTION, YOUR_SOLUTION, "y = 2"]
    assert all(
        c["outputs"] == [] and c["execution_count"] is None
        for c in out["cells"]
        if c["cell_type"] == "code"
    )
    assert len({c["id"] for c in out["cells"] if c["cell_type"] == "code"}) == 3  # blanks get ids
    assert nb["cells"][1]["outputs"], "the input notebook is not modified"


def test_an_unclosed_solution_is_an_error():
    nb = {"cells": [_md("```{exercise}\nDo.\n```\n```{solution-start} ex\n```"), _code("z")]}
    with pytest.raises(ValueError, match="never closed"):
        student_notebook(nb)


@pytest.mark.parametrize("path", chapter_notebooks(REPO_ROOT), ids=lambda p: p.name)
def test_student_copy_of_each_chapter(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    out = student_notebook(nb)
    source_md = "\n".join(_src(c) for c in nb["cells"] if c["cell_type"] == "markdown")
    student_md = "\n".join(_src(c) for c in out["cells"] if c["cell_type"] == "markdown")
    exercises = re.findall(r":label: (ex-[\w-]+)", source_md)
    assert exercises and re.findall(r":label: (ex-[\w-]+)", student_md) == exercises
    assert "{solution" not in student_md
    blanks = [c for c in out["cells"] if _src(c) == YOUR_SOLUTION]
    assert len(blanks) == len(exercises)
    kept = [_src(c) for c in out["cells"] if c["cell_type"] == "code" and _src(c) != YOUR_SOLUTION]
    originals = [_src(c) for c in nb["cells"] if c["cell_type"] == "code"]
    assert kept == originals[: len(kept)], (
        "the chapter's code before the exercises is kept, in order"
    )
    assert len(kept) < len(originals), "the solutions' code cells are dropped"


def test_main_writes_every_chapter(tmp_path):
    main(str(tmp_path))
    written = sorted(p.name for p in tmp_path.glob("*.ipynb"))
    assert written == sorted(p.name for p in chapter_notebooks(REPO_ROOT))
