"""Print the mutation score of the last ``mutmut run`` and list its surviving mutants.

mutmut 3 records every mutant's test exit code in ``mutants/<module>.py.meta``:
1 (a test failed: killed), 0 (every test passed: survived), 33 (no test covers the
function: survived), -24/-9 or 36 (timeout or killed by a signal, counted as killed,
as mutmut does), None (not run). The score is killed / (killed + survived).

Usage: python tools/mutation_score.py [--mutants mutants] [--diffs]
    --diffs  also print each survivor's changed lines (from the mutated sources)
"""

from __future__ import annotations

import argparse
import ast
import difflib
import json
from collections import Counter
from pathlib import Path

SURVIVED = {0: "survived", 33: "no tests"}


def _functions(source: Path) -> dict[str, str]:
    """Source of every top-level function and method of a mutated module, by name."""
    text = source.read_text()
    lines = text.splitlines()
    out = {}
    for node in ast.parse(text).body:
        nodes = node.body if isinstance(node, ast.ClassDef) else [node]
        for sub in nodes:
            if isinstance(sub, (ast.FunctionDef, ast.AsyncFunctionDef)):
                out[sub.name] = "\n".join(lines[sub.lineno - 1 : sub.end_lineno])
    return out


def _diff(functions: dict[str, str], mutant: str) -> list[str]:
    """The lines a mutant changes, against the original function."""
    base, _, _ = mutant.rpartition("__mutmut_")
    original = functions.get(base + "__mutmut_orig")
    mutated = functions.get(mutant)
    if original is None or mutated is None:
        return ["(source not found)"]
    diff = difflib.unified_diff(
        original.splitlines()[1:], mutated.splitlines()[1:], lineterm="", n=0
    )
    return [line for line in diff if not line.startswith(("---", "+++", "@@"))]


def main(argv=None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mutants", default="mutants")
    parser.add_argument("--diffs", action="store_true")
    args = parser.parse_args(argv)
    metas = sorted(Path(args.mutants).rglob("*.py.meta"))
    if not metas:
        raise SystemExit(f"no mutmut results under {args.mutants}/: run `mutmut run` first")
    total: Counter = Counter()
    survivors = []
    for meta in metas:
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        module = meta.name[: -len(".py.meta")]
        counts: Counter = Counter()
        functions = _functions(meta.with_suffix("")) if args.diffs else {}
        for key, code in sorted(codes.items()):
            if code is None:
                counts["not run"] += 1
            elif code in SURVIVED:
                counts["survived"] += 1
                mutant = key.rpartition(".")[2]  # the mutated function's name in the source
                survivors.append(
                    (key, SURVIVED[code], _diff(functions, mutant) if args.diffs else [])
                )
            else:
                counts["killed"] += 1
        total.update(counts)
        scored = counts["killed"] + counts["survived"]
        print(
            f"{module:>12}: {counts['killed']:4d} killed / {scored:4d} ({100 * counts['killed'] / max(scored, 1):5.1f} %)"
            + (f", {counts['not run']} not run" if counts["not run"] else "")
        )
    print("survivors:")
    for key, why, diff in survivors:
        print(f"  {key} ({why})")
        for line in diff:
            print(f"      {line}")
    scored = total["killed"] + total["survived"]
    score = 100 * total["killed"] / max(scored, 1)
    print(
        f"mutation score: {score:.1f} % ({total['killed']} of {scored} mutants killed, "
        f"{total['survived']} survived"
        + (f", {total['not run']} not run" if total["not run"] else "")
        + ")"
    )
    return score


if __name__ == "__main__":
    main()
