"""The benchmarks' machine-readable results, which ``tools/performance_page.py`` renders.

A benchmark given ``--json`` writes one file, ``benchmarks/results/<name>.json`` (or the
path given after ``--json``), replacing the previous result of the same name. Any
script can join the page by writing a file of this form (schema 1)::

    {
      "schema": 1,
      "benchmark": "extractor_speed",          # the file's name, without .json
      "title": "Images per second of ...",     # one line: the section's heading
      "description": "...",                    # optional: a paragraph under the heading
      "date": "2026-12-22T08:40Z",             # UTC, when the run ended
      "machine": {"cpu": "...", "cores": 2, "platform": "...", "python": "3.11.2",
                  "load_average": 1.4},        # the 1-minute load average at the end
      "command": "python benchmarks/extractor_speed.py --images 64 --json",
      "settings": {"images": 64, ...},         # sizes and inputs: what the figures are of
      "tables": [{"caption": "...", "columns": ["configuration", "images/s"],
                  "rows": [["describe", 143.2], ...]}],
      "notes": ["..."]                         # optional: sentences under the tables
    }

Table cells are strings or numbers (the page prints numbers to three significant
digits); settings values are strings, numbers or booleans.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shlex
import sys
from pathlib import Path

SCHEMA = 1
RESULTS = Path(__file__).resolve().parent / "results"


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    """``--json [PATH]``: also write the results (default ``benchmarks/results/<name>.json``)."""
    parser.add_argument(
        "--json",
        nargs="?",
        const="",
        default=None,
        metavar="PATH",
        help="also write the results as JSON (default: benchmarks/results/<name>.json)",
    )


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def machine() -> dict:
    """The machine a run measured: CPU model, core count, platform, Python, load."""
    return {
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "platform": platform.platform(terse=True),
        "python": platform.python_version(),
        "load_average": round(os.getloadavg()[0], 1),
    }


def command(script: str, argv) -> str:
    """The command line that reproduces a run (``argv`` None: the process's own)."""
    words = sys.argv[1:] if argv is None else list(argv)
    return shlex.join(["python", f"benchmarks/{script}", *words])


def write(
    json_arg: str | None,
    *,
    benchmark: str,
    title: str,
    script: str,
    argv,
    settings: dict,
    tables: list[dict],
    description: str = "",
    notes: list[str] = (),
    extra: dict | None = None,
) -> Path | None:
    """Write one result file when ``--json`` was given (``json_arg`` not None); its path.

    ``extra``: more keys after the page's, for a reader besides the page (the vector-index
    chapter reads the per-map records of ``bench_index.py``)."""
    if json_arg is None:
        return None
    path = Path(json_arg) if json_arg else RESULTS / f"{benchmark}.json"
    result = {
        "schema": SCHEMA,
        "benchmark": benchmark,
        "title": title,
        "description": description,
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%MZ"),
        "machine": machine(),
        "command": command(script, argv),
        "settings": settings,
        "tables": tables,
        "notes": list(notes),
        **(extra or {}),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(result, indent=2, ensure_ascii=False) + "\n")
    partial.replace(path)
    print(f"results written to {path}")
    return path
