"""The converted chapters' prose quotes no number that their page does not explain.

Runs `tools/prose_numbers.py` on the executed copy of the book that `make test` writes
(`_test_book`, or HOPSLITE_EXECUTED_BOOK): every decimal of a Markdown cell must be
shown by an output of its chapter, be one of the paper's numbers in a paragraph that
says so, or be on the tool's allow-list of explained non-results. Only the chapters in
`prose_numbers.CONVERTED` fail; the others are still being converted (run the tool on
them to read their list). Without an executed copy the check is skipped, saying so.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO_ROOT / "tools"))
import prose_numbers  # noqa: E402

BOOK = Path(os.environ.get("HOPSLITE_EXECUTED_BOOK", REPO_ROOT / "_test_book"))


def _executed(stem: str) -> Path | None:
    path = BOOK / "book" / f"{stem}.ipynb"
    if not path.is_file():
        return None
    nb = json.loads(path.read_text(encoding="utf-8"))
    return path if any(c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code") else None


@pytest.mark.parametrize("stem", prose_numbers.CONVERTED)
def test_converted_chapter_explains_every_number_of_its_prose(stem):
    path = _executed(stem)
    if path is None:
        pytest.skip(
            f"no executed copy of {stem}.ipynb in {BOOK} (make test writes one; "
            "or set HOPSLITE_EXECUTED_BOOK)"
        )
    found = prose_numbers.check_notebook(path, prose_numbers.paper_numbers())
    assert not found, (
        f"{stem}.ipynb quotes numbers that none of its outputs shows, that are not "
        "the paper's, and that the allow-list does not explain:\n"
        + "\n".join(f"  cell {i}: {n}   ...{c}..." for i, n, c in found)
    )
