"""Write student copies of the chapters: every exercise kept, every solution removed.

The chapters carry their solutions (``{solution-start}`` ... ``{solution-end}``, or a
single ``{solution}`` block), collapsed in the book but run by "Run all" in Jupyter. A
student copy drops each solution, markdown and code cells alike, and puts one empty
code cell where it was, so a class can work through a chapter and compare with the
book afterwards. Outputs and execution counts are cleared.

Usage: python tools/student.py [DEST]   (default: student/; `make student`)
"""

from __future__ import annotations

import copy
import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stage_book import chapter_notebooks  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
_OPEN = re.compile(r"^(`{3,}|:{3,})\{(solution|solution-start|solution-end)\}")
#: A line shown only in Jupyter that announces a solution (see tools/exercise fences).
_SOLUTION_NOTE = re.compile(r'^<span class="jupyter-only">\*\*Solution')
YOUR_SOLUTION = "# Your solution (the book has one, collapsed under the exercise).\n"


def _close(lines: list[str], start: int, fence: str) -> int:
    """Index of the line that closes the directive opened at ``start`` (its fence)."""
    char = fence[0]
    for j in range(start + 1, len(lines)):
        stripped = lines[j].strip()
        if stripped and set(stripped) == {char} and len(stripped) >= len(fence):
            return j
    raise ValueError(f"directive opened by {lines[start]!r} is never closed")


def strip_markdown(text: str, in_solution: bool) -> tuple[str, bool, int]:
    """Remove solution text from one Markdown cell.

    Returns the kept text, whether a solution is still open at the end of the cell,
    and how many solutions were opened (and removed) in this cell.
    """
    lines, kept, opened, i = text.split("\n"), [], 0, 0
    while i < len(lines):
        line = lines[i]
        match = _OPEN.match(line)
        if match:
            end = _close(lines, i, match.group(1))
            kind = match.group(2)
            if kind == "solution-start":
                in_solution, opened = True, opened + 1
            elif kind == "solution-end":
                in_solution = False
            else:
                opened += 1
            i = end + 1
            continue
        if not in_solution and not _SOLUTION_NOTE.match(line):
            kept.append(line)
        i += 1
    return "\n".join(kept).strip("\n"), in_solution, opened


def _lines(text: str) -> list[str]:
    parts = text.split("\n")
    return [p + "\n" for p in parts[:-1]] + ([parts[-1]] if parts[-1] else [])


def student_notebook(nb: dict) -> dict:
    """A copy of a chapter notebook without solutions, outputs or execution counts."""
    out = copy.deepcopy(nb)
    cells, in_solution, blanks = [], False, 0
    for cell in nb["cells"]:
        if cell["cell_type"] != "markdown":
            if not in_solution:
                cell = copy.deepcopy(cell)
                if cell["cell_type"] == "code":
                    cell["outputs"], cell["execution_count"] = [], None
                cells.append(cell)
            continue
        text, in_solution, opened = strip_markdown("".join(cell["source"]), in_solution)
        if text.strip():
            cells.append({**copy.deepcopy(cell), "source": _lines(text)})
        for _ in range(opened):
            blanks += 1
            cells.append(
                {
                    "cell_type": "code",
                    "execution_count": None,
                    "id": f"student-{blanks}",
                    "metadata": {},
                    "outputs": [],
                    "source": [YOUR_SOLUTION],
                }
            )
    if in_solution:
        raise ValueError(
            "a solution is opened ({solution-start}) but never closed ({solution-end})"
        )
    out["cells"] = cells
    return out


def main(dest: str = "student") -> None:
    dest_path = Path(dest)
    if not dest_path.is_absolute():
        dest_path = ROOT / dest_path
    dest_path.mkdir(parents=True, exist_ok=True)
    for path in chapter_notebooks(ROOT):
        nb = student_notebook(json.loads(path.read_text(encoding="utf-8")))
        (dest_path / path.name).write_text(
            json.dumps(nb, indent=1, ensure_ascii=False) + "\n", encoding="utf-8"
        )
    print(f"wrote student copies of {len(chapter_notebooks(ROOT))} chapters to {dest_path}")


if __name__ == "__main__":
    if len(sys.argv) > 2:
        raise SystemExit(__doc__)
    main(*sys.argv[1:])
