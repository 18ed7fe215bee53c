"""Reading time of each chapter, for the table on the landing page (book/intro.md).

An estimate, not a measurement of readers: 150 words of prose per minute plus one
minute per 15 lines of code (read and run), rounded to 5 minutes. The code of cells the
book does not show (tags ``remove-input``, ``remove-cell``: the setup cell, the cells that
only write a sentence) is not read; a ``remove-input`` cell's words count as prose (it writes a sentence of
about that length). tests/test_book.py
checks that the landing page's table says what this computes.

Usage: python tools/reading_time.py   (prints the rows of the table)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stage_book import ROOT, chapter_notebooks  # noqa: E402

WORDS_PER_MINUTE = 150
CODE_LINES_PER_MINUTE = 15
#: Cell tags whose code the book's reader never sees.
HIDDEN = {"remove-input", "remove-cell"}


def reading_minutes(nb: dict) -> int:
    """Estimated minutes to read a chapter notebook and run its cells (multiple of 5, >= 5)."""

    def tags(cell):
        return set(cell.get("metadata", {}).get("tags", []))

    words = sum(
        len("".join(c["source"]).split())
        for c in nb["cells"]
        if c["cell_type"] == "markdown" or "remove-input" in tags(c)
    )
    code = sum(
        len("".join(c["source"]).splitlines())
        for c in nb["cells"]
        if c["cell_type"] == "code" and not HIDDEN.intersection(tags(c))
    )
    minutes = words / WORDS_PER_MINUTE + code / CODE_LINES_PER_MINUTE
    return max(5, 5 * round(minutes / 5))


def rows(root: Path = ROOT) -> list[tuple[str, str, int]]:
    """(file stem, title, minutes) of every chapter, in the order of the table of contents."""
    out = []
    for path in chapter_notebooks(root):
        nb = json.loads(path.read_text(encoding="utf-8"))
        title = "".join(nb["cells"][0]["source"]).split("\n")[0].lstrip("# ").strip()
        out.append((path.stem, title, reading_minutes(nb)))
    return out


if __name__ == "__main__":
    for stem, title, minutes in rows():
        print(f"| {title} | {minutes} min |  ({stem})")
