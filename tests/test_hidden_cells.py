"""Hidden code cells are plumbing of at most ten lines (docs/writing_chapters.md).

A reader of the HTML does not see a cell tagged ``remove-input``, ``remove-cell``,
``hide-input`` or ``hide-cell``, but a student who opens the chapter in Jupyter meets it
between the paragraphs: what it computes belongs in a tested library function, and the
cell calls it. The setup cell (id ``hopslite-setup``) is exempt.

:data:`LONG_CELLS` lists the hidden cells that are longer today, by chapter and cell id
with their length; the list must shrink: a cell not listed fails when it is long, a listed
one fails when it grows and when it is no longer long (remove it from the list).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = sorted((ROOT / "book").glob("*.ipynb"))
HIDDEN_TAGS = {"remove-input", "remove-cell", "hide-input", "hide-cell"}
EXEMPT = {"hopslite-setup"}
MAX_LINES = 10

#: (chapter, cell id) -> non-blank lines today, of the hidden cells over MAX_LINES (to shorten).
LONG_CELLS: dict[tuple[str, str], int] = {}


def long_hidden_cells(notebook: dict, max_lines: int = MAX_LINES) -> dict[str, int]:
    """{cell id: non-blank source lines} of the hidden code cells longer than ``max_lines``."""
    out = {}
    for i, cell in enumerate(notebook["cells"]):
        tags = set(cell.get("metadata", {}).get("tags", []))
        cell_id = cell.get("id", f"#{i}")
        if cell["cell_type"] != "code" or not tags & HIDDEN_TAGS or cell_id in EXEMPT:
            continue
        source = "".join(cell["source"])
        lines = sum(1 for line in source.splitlines() if line.strip())
        if lines > max_lines:
            out[cell_id] = lines
    return out


def test_the_count_sees_hidden_code_only():
    def cell(kind, lines, tags=(), cell_id="c"):
        return {
            "cell_type": kind,
            "id": cell_id,
            "metadata": {"tags": list(tags)},
            "source": ["x = 1\n", "\n"] * lines,
        }

    nb = {
        "cells": [
            cell("code", 11, ["remove-input"], "a"),
            cell("code", 11, [], "b"),
            cell("markdown", 20, ["remove-cell"], "m"),
            cell("code", 10, ["hide-input"], "t"),
            cell("code", 30, ["remove-cell"], "hopslite-setup"),
            cell("code", 12, ["hide-cell", "other"], "h"),
        ]
    }
    assert long_hidden_cells(nb) == {"a": 11, "h": 12}  # blank lines do not count


def test_listed_cells_name_existing_chapters():
    assert {chapter for chapter, _ in LONG_CELLS} <= {p.stem for p in CHAPTERS}


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_hidden_cells_are_short(path):
    found = long_hidden_cells(json.loads(path.read_text()))
    listed = {cell_id: n for (chapter, cell_id), n in LONG_CELLS.items() if chapter == path.stem}
    new = {c: n for c, n in found.items() if c not in listed}
    assert not new, (
        f"{path.name}: hidden cells over {MAX_LINES} lines {new}: move the computation into "
        "hopslite (a tested function) and call it from a short cell"
    )
    grown = {c: (listed[c], n) for c, n in found.items() if n > listed[c]}
    assert not grown, f"{path.name}: listed hidden cells grew (listed, now): {grown}"
    gone = sorted(set(listed) - set(found))
    assert not gone, f"{path.name}: {gone} are short or gone now: remove them from LONG_CELLS"
