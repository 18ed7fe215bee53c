"""Write docs/performance.md from the benchmarks' results (benchmarks/results/*.json).

Usage: python tools/performance_page.py [--results benchmarks/results] [--out docs/performance.md]
       python tools/performance_page.py --check     # exit 1 when the page differs from the results

Every ``*.json`` file of the results folder becomes one section, in the order of
``ORDER`` and then by name; the schema is described in ``benchmarks/_results.py``. A
benchmark that writes a file of that form joins the page without a change here. The
page has no figure that is not in a results file: to update it, run the benchmark with
``--json`` and then this script.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "benchmarks" / "results"
PAGE = REPO / "docs" / "performance.md"
SCHEMA = 1

#: The project's benchmarks, first in this order (any other result follows by name), and
#: the command that records each; the page lists those not recorded yet.
ORDER = {
    "chapter_times": "python benchmarks/chapter_times.py --json",
    "chapter_times_mirror": "python -m hopslite publish-cache /tmp/pub && "
    "python benchmarks/chapter_times.py --mirror /tmp/pub --json",
    "chapter_times_warm": "python benchmarks/chapter_times.py --warm-only --json",
    "extractor_speed": "python benchmarks/extractor_speed.py --json",
    "bench_top_k": "python benchmarks/bench_top_k.py --json",
    "bench_timings": "python benchmarks/bench_timings.py --json",
}
REQUIRED = {
    "schema": int,
    "benchmark": str,
    "title": str,
    "date": str,
    "machine": dict,
    "command": str,
    "settings": dict,
    "tables": list,
}

HEADER = """\
# Performance

Measured figures of the book and the library, each with the date, the machine and the
command that produced it. This page is generated: `python tools/performance_page.py`
(`make performance`) writes it from the JSON files in `benchmarks/results/`, which the
benchmarks write when run with `--json`. Nothing here is typed by hand; to update a
section, run its command again and then the script. Absolute seconds depend on the
machine and on what else ran beside the benchmark (the load average says how busy it
was); the ratios, each against a baseline measured in the same run, carry over better.
"""

FOOTER = """\
## Adding a benchmark

A script joins this page by writing `benchmarks/results/<name>.json` in the form that
`benchmarks/_results.py` documents (title, date, machine, command, settings and
tables; `_results.write` does it), then running `python tools/performance_page.py`.
`tests/test_performance_page.py` checks that this page is what the script writes from
the committed results.
"""


def load(path: Path) -> dict:
    """One results file, checked against the schema (errors name the file and the key)."""
    try:
        result = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not valid JSON ({err})") from None
    if not isinstance(result, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(result).__name__}")
    for key, kind in REQUIRED.items():
        if key not in result:
            raise ValueError(f"{path}: missing key {key!r}")
        if not isinstance(result[key], kind):
            raise ValueError(
                f"{path}: {key!r} should be a {kind.__name__}, got {type(result[key]).__name__}"
            )
    if result["schema"] != SCHEMA:
        raise ValueError(f"{path}: schema {result['schema']}; this script reads schema {SCHEMA}")
    for i, table in enumerate(result["tables"]):
        where = f"{path}: tables[{i}]"
        if not isinstance(table, dict) or not {"columns", "rows"} <= set(table):
            raise ValueError(f"{where} needs 'columns' and 'rows'")
        for j, row in enumerate(table["rows"]):
            if len(row) != len(table["columns"]):
                raise ValueError(
                    f"{where}.rows[{j}] has {len(row)} cells; "
                    f"expected {len(table['columns'])} like its columns"
                )
    return result


def cell(value) -> str:
    """A table cell: numbers to three significant digits, text as it is."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        if value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3):
            return f"{value:.2e}"
        text = f"{value:.3g}" if abs(value) < 1000 else f"{value:,.0f}"
        return text
    return str(value).replace("|", "\\|")


def _table(table: dict) -> list[str]:
    lines = []
    if table.get("caption"):
        lines += [f"*{table['caption']}*", ""]
    numeric = [
        all(isinstance(r[c], (int, float)) and not isinstance(r[c], bool) for r in table["rows"])
        and table["rows"]
        for c in range(len(table["columns"]))
    ]
    lines.append("| " + " | ".join(cell(c) for c in table["columns"]) + " |")
    lines.append("|" + "|".join("---:" if n else "---" for n in numeric) + "|")
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table["rows"]]
    return lines + [""]


def section(result: dict) -> list[str]:
    """The Markdown of one result: heading, description, when/where/how, tables, notes."""
    m = result["machine"]
    where = f"{m.get('cpu', 'unknown CPU')}, {m.get('cores', '?')} cores"
    if m.get("platform"):
        where += f", {m['platform']}"
    if m.get("python"):
        where += f", Python {m['python']}"
    if m.get("load_average") is not None:
        where += f"; load average {m['load_average']} at the end"
    lines = [f"## {result['title']}", ""]
    if result.get("description"):
        lines += [result["description"], ""]
    lines += [
        f"- date: {result['date']}",
        f"- machine: {where}",
        f"- command: `{result['command']}`",
    ]
    lines += [f"- {key}: {cell(value)}" for key, value in result["settings"].items()]
    lines.append("")
    for table in result["tables"]:
        lines += _table(table)
    for note in result.get("notes") or []:
        lines += [note, ""]
    return lines


def render(results_dir: Path = RESULTS) -> str:
    """The whole page from every results file in ``results_dir``."""
    results = [load(p) for p in sorted(Path(results_dir).glob("*.json"))]
    rank = {name: i for i, name in enumerate(ORDER)}
    results.sort(key=lambda r: (rank.get(r["benchmark"], len(ORDER)), r["benchmark"]))
    lines = [HEADER]
    if not results:
        lines += ["No results yet: run a benchmark with `--json`.", ""]
    for result in results:
        lines += section(result)
    missing = [name for name in ORDER if name not in {r["benchmark"] for r in results}]
    if missing:
        lines += [
            "## Not recorded yet",
            "",
            "These benchmarks have no results file yet; each command records one:",
            "",
        ]
        lines += [f"- {name}: `{ORDER[name]}`" for name in missing]
        lines.append("")
    return "\n".join(lines) + "\n" + FOOTER


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--out", type=Path, default=PAGE)
    parser.add_argument(
        "--check",
        action="store_true",
        help="compare instead of writing; exit 1 when the page is out of date",
    )
    args = parser.parse_args(argv)
    text = render(args.results)
    if args.check:
        if not args.out.is_file() or args.out.read_text() != text:
            print(
                f"{args.out} is not what {Path(__file__).name} writes from {args.results}/: "
                f"run python tools/performance_page.py",
                file=sys.stderr,
            )
            return 1
        return 0
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
