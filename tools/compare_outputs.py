"""Compare the text outputs of two sets of executed notebooks, cell by cell.

Usage: python tools/compare_outputs.py BEFORE_DIR AFTER_DIR [--context N]

For every notebook (``*.ipynb``) in either folder, the code cells are paired by their
``id`` (by position when a notebook has no cell ids) and, in each pair, the outputs
are compared in order: ``stream`` text (with its name, stdout or stderr; consecutive
chunks of one stream are joined, as their split depends on timing), the
``text/plain``, ``text/markdown`` and ``text/html`` of ``execute_result`` and
``display_data``, and ``error`` outputs (name, value). Images are not compared (they
are counted). Every difference is printed as a unified diff; a cell whose outputs are
equal but for ``stderr`` (warnings, progress bars) is marked "only stderr differs".
The last lines are a summary, and the exit status is 1 when anything differs, else 0.

Outputs that legitimately change between two runs are masked by the explicit rules
below, never by skipping a cell. Each rule names the text it replaces with
``<masked>``; the summary counts every replacement, per rule and notebook (per cell
for the timing cells), so a mask that stops matching (or starts matching too much)
is visible.

- ``ADDRESS``, everywhere: object addresses in reprs (``at 0x7f...``), which change
  with every process.
- ``STYLER_ID``, everywhere: the id pandas gives every Styler's HTML table
  (``T_`` and five random hex digits, from ``uuid4``: ``id="T_3fa1c"``,
  ``#T_3fa1c_row0_col1``); the cells, values and styles around it are compared.
- ``TIMING_CELLS``: the cells that print wall-clock measurements (query times,
  GFLOP/s, seconds); in them every number is masked, and their words, captions,
  column and row labels are still compared. A cell is listed by notebook and cell id,
  with the reason.
"""

from __future__ import annotations

import argparse
import difflib
import itertools
import json
import re
import sys
from collections import Counter
from pathlib import Path

TEXT_MIMES = ("text/plain", "text/markdown", "text/html")

#: Object addresses in reprs: ``<Figure ... at 0x7f3a...>``, ``<...Styler at 0x...>``.
ADDRESS = re.compile(r"\bat 0x[0-9a-fA-F]+")

#: pandas Styler's random table id (``Styler(uuid=None)`` draws ``uuid4().hex[:5]``).
STYLER_ID = re.compile(r"\bT_[0-9a-f]{5}(?=[_\"\s])")

#: A number as printed: digits with optional thousands separators, decimals, exponent.
NUMBER = re.compile(r"[-+\u2212]?(?:\d{1,3}(?:,\d{3})+|\d+)(?:\.\d+)?(?:[eE][-+]?\d+)?")

#: (notebook file name, cell id) -> why its numbers depend on the wall clock.
TIMING_CELLS: dict[tuple[str, str], str] = {
    ("scaling_cost.ipynb", "9b2e4f17"): "slopes fitted to measured query times",
    ("scaling_cost.ipynb", "a8d57cf5"): "says the slopes fitted to measured query times",
    ("scaling_cost.ipynb", "5f29b208"): "measured ms per query, time ratios and GFLOP/s, GB/s",
    ("scaling_cost.ipynb", "676528d6"): "says the measured time ratios at K = 8",
    ("scaling_cost.ipynb", "a2c83e1e"): "extrapolated from the measured rates",
    ("scaling_cost.ipynb", "f2c4d8b6"): "the answer: measured slopes and time ratios",
    ("scaling_cost.ipynb", "2a98d6e2"): "one query's time from the measured streaming rate",
}


def _text(value) -> str:
    return "".join(value) if isinstance(value, list) else str(value)


def output_texts(output: dict) -> list[tuple[str, str]]:
    """The comparable (kind, text) items of one notebook output, in a fixed order."""
    kind = output.get("output_type")
    if kind == "stream":
        return [(f"stream {output.get('name', '')}", _text(output.get("text", "")))]
    if kind in ("execute_result", "display_data"):
        data = output.get("data", {})
        return [(mime, _text(data[mime])) for mime in TEXT_MIMES if mime in data]
    if kind == "error":
        return [("error", f"{output.get('ename')}: {output.get('evalue')}")]
    return []


def cell_texts(outputs: list) -> list[tuple[str, str]]:
    """The (kind, text) items of a cell's outputs, consecutive text of one stream joined.

    How a kernel splits one stream into output chunks depends on timing (two prints
    may arrive as one chunk or two), so consecutive ``stream`` outputs of the same
    name are compared as one text.
    """
    items: list[tuple[str, str]] = []
    for output in outputs:
        for kind, text in output_texts(output):
            if kind.startswith("stream") and items and items[-1][0] == kind:
                items[-1] = (kind, items[-1][1] + text)
            else:
                items.append((kind, text))
    return items


def count_images(output: dict) -> int:
    return sum(1 for mime in output.get("data", {}) if mime.startswith("image/"))


class Masker:
    """Applies the masking rules and counts every replacement."""

    def __init__(self, timing_cells=None):
        self.timing_cells = TIMING_CELLS if timing_cells is None else timing_cells
        self.counts: Counter = Counter()

    def __call__(self, notebook: str, cell_id: str, text: str) -> str:
        text, n = ADDRESS.subn("at <masked>", text)
        if n:
            self.counts[("ADDRESS", notebook, cell_id)] += n
        text, n = STYLER_ID.subn("T_<masked>", text)
        if n:
            self.counts[("STYLER_ID", notebook, cell_id)] += n
        if (notebook, cell_id) in self.timing_cells:
            text, n = NUMBER.subn("<masked>", text)
            if n:
                self.counts[("TIMING_CELLS", notebook, cell_id)] += n
        return text


def _code_cells(path: Path) -> list[tuple[str, list]]:
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    code = [c for c in cells if c.get("cell_type") == "code"]
    return [(c.get("id") or f"#{i}", c.get("outputs", [])) for i, c in enumerate(code)]


def compare_notebook(before: Path, after: Path, masker: Masker, out, context: int = 2) -> dict:
    """Compare one notebook's outputs; print the differences to ``out``; return counts."""
    name = before.name
    stats = Counter()
    cells_b, cells_a = _code_cells(before), _code_cells(after)
    ids_b, ids_a = [i for i, _ in cells_b], [i for i, _ in cells_a]
    if ids_b != ids_a:
        only_b = [i for i in ids_b if i not in ids_a]
        only_a = [i for i in ids_a if i not in ids_b]
        print(
            f"{name}: code cells differ: only before {only_b}, only after {only_a}"
            + ("" if only_b or only_a else " (same ids, other order)"),
            file=out,
        )
        stats["cell mismatches"] += 1
    outputs_a = dict(cells_a)
    for cell_id, outs_b in cells_b:
        if cell_id not in outputs_a:
            continue
        outs_a = outputs_a[cell_id]
        stats["cells"] += 1
        stats["images before"] += sum(map(count_images, outs_b))
        stats["images after"] += sum(map(count_images, outs_a))
        items_b = [(k, masker(name, cell_id, t)) for k, t in cell_texts(outs_b)]
        items_a = [(k, masker(name, cell_id, t)) for k, t in cell_texts(outs_a)]
        stats["text outputs"] += len(items_b)
        if items_b == items_a:
            continue
        stats["differing cells"] += 1
        rest_b = [item for item in items_b if item[0] != "stream stderr"]
        rest_a = [item for item in items_a if item[0] != "stream stderr"]
        if rest_b == rest_a:  # still a difference, reported as its own kind
            stats["stderr only"] += 1
            items_b = [item for item in items_b if item[0] == "stream stderr"]
            items_a = [item for item in items_a if item[0] == "stream stderr"]
            print(
                f"--- {name} cell {cell_id}: only stderr differs (every other output equal)",
                file=out,
            )
        else:
            print(f"--- {name} cell {cell_id}: outputs differ", file=out)
        kinds_b, kinds_a = [k for k, _ in items_b], [k for k, _ in items_a]
        if kinds_b != kinds_a:
            print(f"    output kinds: before {kinds_b}, after {kinds_a}", file=out)
        for j, ((kb, tb), (ka, ta)) in enumerate(
            itertools.zip_longest(items_b, items_a, fillvalue=("(none)", ""))
        ):
            if (kb, tb) == (ka, ta):
                continue
            diff = difflib.unified_diff(
                tb.splitlines(),
                ta.splitlines(),
                f"before [{j}] {kb}",
                f"after [{j}] {ka}",
                n=context,
                lineterm="",
            )
            for line in diff:
                print("    " + line, file=out)
    return stats


def compare_folders(
    before_dir: Path, after_dir: Path, out=sys.stdout, context: int = 2, timing_cells=None
) -> int:
    """Compare every notebook of two folders; print the differences and a summary.

    Returns the number of differences (differing cells, mismatched cell lists and
    notebooks present on one side only); 0 means the text outputs agree.
    """
    masker = Masker(timing_cells)
    names_b = {p.name for p in before_dir.glob("*.ipynb")}
    names_a = {p.name for p in after_dir.glob("*.ipynb")}
    total, problems = Counter(), 0
    for name in sorted(names_b ^ names_a):
        print(f"{name}: only in {'before' if name in names_b else 'after'}", file=out)
        problems += 1
    lines = []
    for name in sorted(names_b & names_a):
        stats = compare_notebook(before_dir / name, after_dir / name, masker, out, context)
        total.update(stats)
        bad = stats["differing cells"] + stats["cell mismatches"]
        problems += bad
        lines.append(
            f"  {name}: {stats['cells']} code cells, {stats['text outputs']} text outputs, "
            f"{stats['differing cells']} differing cells"
            + (f" ({stats['stderr only']} of them in stderr only)" if stats["stderr only"] else "")
            + (", cell lists differ" if stats["cell mismatches"] else "")
            + (
                f", images {stats['images before']} before / {stats['images after']} after"
                " (not compared)"
            )
        )
    print("summary:", file=out)
    for line in lines:
        print(line, file=out)
    per_notebook = Counter()  # ADDRESS and STYLER_ID: summed per notebook
    for (rule, name, cell_id), n in sorted(masker.counts.items()):
        if rule == "TIMING_CELLS":
            print(f"  masked by {rule}: {n} in {name} cell {cell_id}", file=out)
        else:
            per_notebook[(rule, name)] += n
    for (rule, name), n in sorted(per_notebook.items()):
        print(f"  masked by {rule}: {n} in {name}", file=out)
    listed = set(masker.timing_cells)
    unused = sorted(c for c in listed if ("TIMING_CELLS",) + c not in masker.counts)
    for name, cell_id in unused:
        print(f"  TIMING_CELLS rule for {name} cell {cell_id} masked nothing", file=out)
    print(
        f"  {problems} difference(s) in {len(names_b & names_a)} common notebooks "
        f"({total['cells']} cells, {total['text outputs']} text outputs compared)",
        file=out,
    )
    return problems


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path, help="folder of executed notebooks (before)")
    parser.add_argument("after", type=Path, help="folder of executed notebooks (after)")
    parser.add_argument("--context", type=int, default=2, help="lines of context in the diffs")
    args = parser.parse_args(argv)
    for folder in (args.before, args.after):
        if not folder.is_dir():
            parser.error(f"{folder} is not a folder")
    return 1 if compare_folders(args.before, args.after, context=args.context) else 0


if __name__ == "__main__":
    sys.exit(main())
