"""List the decimal numbers a chapter's prose quotes that none of its outputs shows.

The chapters' text quotes measured numbers by hand. After a change that moves results
(the world generator, the default extractor, a seed), execute the chapters (``make
test`` leaves executed copies in ``_test_book/book``) and run

    python tools/prose_numbers.py _test_book/book/*.ipynb

Every number printed is a place to read: a section number of the paper, a derived
value (a difference, a range) or a parameter is fine; a result that no longer
appears in the outputs is stale prose. A number agrees when an output number rounds
to it (also as a percentage or a fraction). Display equations are skipped; integers
are not checked (too many are counts and indices).
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

_NUMBER = re.compile(r"(?<![\w.])[-−]?\d+\.\d+")
_DISPLAY_MATH = re.compile(r"\$\$.*?\$\$", flags=re.S)


def _float(number: str) -> float:
    return float(number.replace("−", "-"))  # the prose writes minus signs as U+2212


def _values(text: str) -> set[float]:
    return {_float(m) for m in _NUMBER.findall(text)}


def _output_text(cell: dict) -> str:
    parts = []
    for out in cell.get("outputs", []):
        parts.append("".join(out.get("text", "")))
        for mime, data in out.get("data", {}).items():
            if mime.startswith("text/"):
                parts.append("".join(data))
    return "\n".join(parts)


def _agrees(quoted: str, shown: set[float]) -> bool:
    value = _float(quoted)
    decimals = len(quoted.split(".")[1])
    return any(abs(round(s * f, decimals) - value) < 1e-9 for s in shown for f in (1, 100, 0.01))


def unmatched_numbers(notebook: dict) -> list[tuple[int, str, str]]:
    """(cell index, number, context) for each decimal in markdown no output shows."""
    cells = notebook["cells"]
    shown = _values("\n".join(_output_text(c) for c in cells if c["cell_type"] == "code"))
    found = []
    for index, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        text = _DISPLAY_MATH.sub("", "".join(cell["source"]))
        for match in _NUMBER.finditer(text):
            if not _agrees(match.group(), shown):
                context = text[max(0, match.start() - 50): match.end() + 30].replace("\n", " ")
                found.append((index, match.group(), context))
    return found


def main(paths: list[str]) -> None:
    for path in paths:
        notebook = json.loads(Path(path).read_text(encoding="utf-8"))
        if not any(c.get("outputs") for c in notebook["cells"] if c["cell_type"] == "code"):
            raise SystemExit(f"{path} has no outputs: execute it first (make test)")
        found = unmatched_numbers(notebook)
        print(f"== {path}: {len(found)} quoted numbers not in the outputs")
        for index, number, context in found:
            print(f"  cell {index}: {number}   ...{context}...")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    main(sys.argv[1:])
