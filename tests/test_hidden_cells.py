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
LONG_CELLS: dict[tuple[str, str], int] = {
    ("beyond", "bbdc41cf"): 12,
    ("beyond", "664651a6"): 31,
    ("beyond", "0e2122a8"): 14,
    ("beyond", "1b4c8101"): 12,
    ("beyond", "ade93dbc"): 25,
    ("beyond", "44ebe469"): 16,
    ("beyond", "0327a932"): 27,
    ("beyond", "9e8846eb"): 13,
    ("hdc_basics", "1e6f84c3"): 32,
    ("hdc_basics", "c1ec3ab0"): 19,
    ("hdc_basics", "ee4e69a3"): 38,
    ("hdc_basics", "acac1f62"): 14,
    ("hdc_basics", "7f1b78fe"): 17,
    ("hdc_basics", "5de9613e"): 15,
    ("hops", "8be65912"): 13,
    ("hops_fusion", "fusion-16"): 19,
    ("hops_fusion", "fusion-26"): 15,
    ("hops_fusion", "fusion-32"): 15,
    ("hops_fusion", "fusion-36"): 12,
    ("hops_fusion", "fusion-39"): 19,
    ("hops_regimes", "regimes-12"): 14,
    ("hops_regimes", "regimes-17"): 11,
    ("hops_regimes", "regimes-23"): 13,
    ("hops_regimes", "regimes-26"): 12,
    ("identification", "96458d65"): 19,
    ("identification", "5911c993"): 17,
    ("identification", "a7483dd7"): 14,
    ("identification", "8c93f2a8"): 18,
    ("identification", "2d486a5a"): 22,
    ("identification", "6e7a9456"): 19,
    ("identification", "cd8d7abc"): 15,
    ("identification", "d702b4d1"): 21,
    ("identification", "19703aa4"): 19,
    ("identification", "17e1828e"): 11,
    ("identification", "02797c9e"): 16,
    ("identification", "b2f31780"): 15,
    ("landmarks", "d933ea2d"): 27,
    ("landmarks", "c4a1e7d2"): 11,
    ("landmarks", "192cf961"): 39,
    ("landmarks", "5b203e32"): 16,
    ("landmarks", "bbed7b16"): 20,
    ("projection", "9fb31cea"): 11,
    ("projection", "a45eb82e"): 23,
    ("projection", "0564a93f"): 15,
    ("projection", "31df4ac4"): 13,
    ("projection", "07256103"): 20,
    ("scaling", "1b34b17e"): 56,
    ("scaling", "a325a424"): 18,
    ("scaling", "8146ed2d"): 42,
    ("scaling", "538e454c"): 40,
    ("scaling", "89965803"): 28,
    ("scaling", "98009f64"): 15,
    ("scaling", "dbe653ba"): 29,
    ("scaling_cost", "b40dc463"): 27,
    ("scaling_cost", "1431708b"): 35,
    ("scaling_cost", "ff2942b8"): 38,
    ("scaling_cost", "a8d57cf5"): 11,
    ("scaling_cost", "676528d6"): 13,
    ("scaling_cost", "50d3461d"): 36,
    ("scaling_cost", "6b19d4f0"): 71,
    ("scaling_index", "b698984b"): 15,
    ("scaling_index", "258bdd64"): 11,
    ("scaling_index", "d9f837a0"): 29,
    ("scaling_index", "a0a42caf"): 12,
    ("scaling_index", "91e85f5a"): 16,
    ("scaling_index", "ff2a88f3"): 19,
    ("scaling_index", "5fe9ad38"): 11,
    ("synthetic", "synth-why-02"): 30,
    ("synthetic", "21978440"): 16,
    ("synthetic", "5f49e5b1"): 18,
    ("synthetic", "cfabc405"): 11,
    ("synthetic", "a0400b7e"): 17,
    ("vpr_retrieval", "5bda9b18"): 20,
    ("vpr_retrieval", "53de0f16"): 11,
    ("vpr_retrieval", "44a6a017"): 31,
    ("vpr_retrieval", "b031e8c1"): 16,
    ("vpr_retrieval", "8be3b24a"): 13,
    ("vpr_retrieval", "9f63b7fd"): 13,
    ("vpr_retrieval", "700b20ec"): 13,
    ("vpr_retrieval", "bb5fe341"): 26,
    ("vpr_retrieval", "b7d5dcd3"): 29,
    ("vpr_retrieval", "9822e623"): 27,
    ("vpr_retrieval", "3869b64a"): 18,
    ("vpr_retrieval", "5e748a11"): 16,
    ("vpr_retrieval", "fcdab8ef"): 16,
    ("vpr_retrieval", "0edc6e45"): 16,
    ("vpr_retrieval", "a9f807b7"): 20,
    ("vpr_retrieval", "aeebefac"): 13,
    ("vpr_retrieval", "34c6ab77"): 17,
    ("vpr_retrieval", "1f4cdf14"): 11,
}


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
