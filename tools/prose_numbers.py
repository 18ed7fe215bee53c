"""List the decimal numbers a chapter's prose quotes that nothing on its page explains.

The book's convention (docs/writing_chapters.md, "Numbers in the prose"): a measured
number in a chapter's text is produced by the code cell that computes it (a cell that
ends with ``Markdown(f"...")``), so it is an *output* of the chapter. A number typed
in a Markdown cell is explained only when

1. an output of the same chapter shows it (stdout, ``text/plain``, ``text/html`` or
   ``text/markdown``, including the sentences that code cells render as Markdown); a
   number agrees when an output number rounds to it, also as a percentage or a
   fraction; or
2. it is one of the paper's numbers (every number of ``hopslite.experiments.paper``,
   and every decimal of the paper's LaTeX source when one is given with ``--tex`` or
   ``$HOPSLITE_PAPER_TEX``; the repository does not ship it) *and* its
   paragraph says it is the paper's (it names the paper, the authors, a table, a
   figure or the supplementary material); or
3. it is on the small allow-list :data:`EXPLAINED` below: a section number, a model
   parameter, a constant; never a result. Each entry carries its reason.

Display equations are skipped; integers are not checked (too many are counts and
indices). After executing the chapters (``make test`` leaves executed copies in
``_test_book/book``), run

    python tools/prose_numbers.py _test_book/book/*.ipynb            # report
    python tools/prose_numbers.py --strict _test_book/book/*.ipynb   # fail on any

``--strict`` exits with status 1 when a chapter listed in :data:`CONVERTED` (the
chapters whose prose has been bound to their computations) quotes an unexplained
number; the other chapters are reported but do not fail. ``tests/outputs`` runs the
same check on the executed copy of the book.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The paper's LaTeX source, when ``$HOPSLITE_PAPER_TEX`` names it (not part of the repository).
DEFAULT_TEX = os.environ.get("HOPSLITE_PAPER_TEX") or None

# Chapters (notebook stems) whose prose quotes no measured number by hand: --strict and
# tests/outputs fail on them. Extend the tuple as chapters are converted.
CONVERTED = (
    "scaling",
    "scaling_cost",
    "beyond",
    "hdc_basics",
    "vpr_retrieval",
    "synthetic",
    "identification",
    "hops",
    "hops_fusion",
    "hops_regimes",
    "findings",
    "landmarks",
    "projection",
)

# Numbers that are neither outputs nor the paper's, and are explained: section numbers,
# parameters fixed before anything is run, constants. Each entry is (chapter stem, or
# "*" for every chapter; a regular expression that matches the number *with the words
# that say what it is*) -> reason; a number is explained when it lies inside a match.
# Keep it small: a measured value never belongs here.
EXPLAINED = {
    (
        "*",
        r"\bsections? \d+\.\d+(?:(?:,| and| to| or)\s+\d+\.\d+)*",
    ): "the paper's section numbers (section 4.7, sections 4.2 and 4.4)",
    (
        "*",
        r"\bExercise \d+\.\d+",
    ): "exercise numbers, chapter.k (the Jupyter-only exercise headings)",
    (
        "synthetic",
        r"about\s+\d+\.\d+\s+stops|\*gamma\*\s+of\s+\d+\.\d+|\\sqrt\{30\}\s+\\approx\s+\d+\.\d+",
    ): "the darkening's exposure in stops, its tone gamma and the Poisson SNR at white: the "
    "augmentation parameters, fixed before any result was computed",
    (
        "landmarks",
        r"zoom\s+\d+\.\d+\s+to\s+\d+\.\d+(?:\s+or\s+\d+\.\d+\s+to\s+\d+\.\d+)?",
    ): "the landmark generator's zoom ranges (of every view now, of the queries of its earlier "
    "version): parameters of the generator, fixed before anything was run",
    (
        "landmarks",
        r"offsets\s+of\s+\d+\.\d+\s+to\s+\d+\.\d+\s+of\s+a\s+view",
    ): "the horizontal offsets of the earlier generator's queries, a parameter of that generator",
    (
        "projection",
        r"factors\s+of\s+2\s+\(\d+\.\d+\s+at\s+the\s+top\)",
    ): "the coarse grid's top step, 2560 / 1024: a parameter of the sweep, fixed before it is run",
    (
        "projection",
        r"possible\s+answers\s+would\s+be\s+[\d.,\s]+and\s+\d+\.\d+\s+%",
    ): "the reductions 1 - o / 2560 that the coarse grid's dimensions can give: set by the grid, "
    "fixed before anything is run",
    (
        "projection",
        r"\$2\^\{1/16\}\$,\s+about\s+\d+\.\d+\s+%",
    ): "2^(1/16) - 1, the fine grid's step (16 dimensions per factor of 2): a constant",
    (
        "findings",
        r"by\s+at\s+least\s+\d+\.\d+,\s+\d+\.\d+\s+and\s+\d+\.\d+\s+points",
    ): "the paper's own words (supplementary Sec. A): AnyLoc's smallest gains over the best "
    "single set; its AnyLoc tables are not among the tables the package stores",
    (
        "findings",
        r"Recall@1\s+on\s+Nordland\s+by\s+\d+\.\d+\s+points\s+on\s+average",
    ): "the paper's own words (Sec. 4.3), set against its Table 2, whose mean the page computes",
}

# A paragraph that says its numbers are the paper's.
_PAPER_WORDS = re.compile(
    r"\bpaper|\bauthors\b|\bTables?\s+\d|\bFig(?:ure|s?\.)\s*\d|supplementary", re.I
)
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
    value = abs(_float(quoted))
    decimals = len(quoted.split(".")[1])
    return any(
        abs(round(abs(s) * f, decimals) - value) < 1e-9 for s in shown for f in (1, 100, 0.01)
    )


def _flatten_numbers(obj) -> set[float]:
    if isinstance(obj, dict):
        return (
            set().union(*(_flatten_numbers(k) | _flatten_numbers(v) for k, v in obj.items()))
            if obj
            else set()
        )
    if isinstance(obj, (list, tuple, set)):
        return set().union(*(_flatten_numbers(v) for v in obj)) if obj else set()
    if isinstance(obj, bool):
        return set()
    if isinstance(obj, (int, float)):
        return {float(obj)}
    if isinstance(obj, str):
        return _values(obj)  # e.g. the win counts "28/30" carry no decimals; ratios do
    return set()


def paper_numbers(tex: str | Path | None = DEFAULT_TEX) -> set[float]:
    """Every number the paper publishes: the tables of ``hopslite.experiments.paper``
    and, when ``tex`` exists, every decimal of the paper's LaTeX source."""
    sys.path.insert(0, str(ROOT))
    from hopslite.experiments import paper

    numbers = set()
    for name in (
        "MULTI_REFERENCE",
        "WIN_COUNTS",
        "SYNTHETIC",
        "LANDMARKS",
        "IDENTIFICATION",
        "AGGREGATION",
    ):
        numbers |= _flatten_numbers(getattr(paper, name))
    if tex is not None and Path(tex).is_file():
        numbers |= _values(Path(tex).read_text(encoding="utf-8"))
    return numbers


def unmatched_numbers(
    notebook: dict, paper: set[float] = frozenset(), explained: dict[str, str] | None = None
) -> list[tuple[int, str, str]]:
    """(cell index, number, context) for each decimal of the Markdown cells that no
    output of the notebook shows, that is not one of the ``paper`` numbers in a
    paragraph naming the paper, and that lies in no match of the ``explained``
    patterns (regular expression -> reason)."""
    patterns = [re.compile(p) for p in (explained or {})]
    cells = notebook["cells"]
    shown = _values("\n".join(_output_text(c) for c in cells if c["cell_type"] == "code"))
    found = []
    for index, cell in enumerate(cells):
        if cell["cell_type"] != "markdown":
            continue
        source = cell["source"]
        text = _DISPLAY_MATH.sub("", "".join(source) if isinstance(source, list) else source)
        offset = 0
        for paragraph in re.split(r"(\n\s*\n)", text):
            cites_paper = bool(_PAPER_WORDS.search(paragraph))
            allowed = [m.span() for p in patterns for m in p.finditer(paragraph)]
            for match in _NUMBER.finditer(paragraph):
                number = match.group()
                if any(a <= match.start() and match.end() <= b for a, b in allowed):
                    continue
                if _agrees(number, shown):
                    continue
                if cites_paper and _agrees(number, paper):
                    continue
                start = offset + match.start()
                context = text[max(0, start - 50) : start + len(number) + 30].replace("\n", " ")
                found.append((index, number, context))
            offset += len(paragraph)
    return found


def explained_for(chapter: str) -> dict[str, str]:
    """The allow-list entries of one chapter (notebook stem): pattern -> reason."""
    return {
        pattern: reason for (stem, pattern), reason in EXPLAINED.items() if stem in (chapter, "*")
    }


def check_notebook(path: str | Path, paper: set[float]) -> list[tuple[int, str, str]]:
    """The unexplained numbers of one executed notebook (see :func:`unmatched_numbers`)."""
    path = Path(path)
    notebook = json.loads(path.read_text(encoding="utf-8"))
    if not any(c.get("outputs") for c in notebook["cells"] if c["cell_type"] == "code"):
        raise SystemExit(f"{path} has no outputs: execute it first (make test)")
    return unmatched_numbers(notebook, paper, explained_for(path.stem))


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("notebooks", nargs="+", help="executed chapter notebooks (.ipynb)")
    parser.add_argument(
        "--strict",
        action="store_true",
        help=f"exit 1 when a converted chapter ({', '.join(CONVERTED)}) has an unexplained number",
    )
    parser.add_argument(
        "--tex",
        default=DEFAULT_TEX,
        help="the paper's LaTeX source (default: $HOPSLITE_PAPER_TEX, else none)",
    )
    args = parser.parse_args(argv)
    paper = paper_numbers(args.tex)
    failing = []
    for path in args.notebooks:
        found = check_notebook(path, paper)
        converted = Path(path).stem in CONVERTED
        print(
            f"== {path}: {len(found)} unexplained numbers in the prose"
            + ("" if converted else " (not yet converted: reported only)")
        )
        for index, number, context in found:
            print(f"  cell {index}: {number}   ...{context}...")
        if found and converted:
            failing.append(path)
    if args.strict and failing:
        print(f"unexplained numbers in converted chapters: {', '.join(failing)}")
        return 1
    return 0


if __name__ == "__main__":
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    raise SystemExit(main(sys.argv[1:]))
