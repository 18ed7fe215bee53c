"""Write `hopslite/experiments/paper.json`: the paper's published numbers, read from its LaTeX.

The file it writes is plain data, shipped in the package and read by
`hopslite.experiments.paper`, so that the package carries the paper's numbers without the
paper. This tool is how that file was made, and `tests/test_paper.py` runs it again
against the .tex (when the paper source is beside the repository) so that the two cannot
drift apart.

Usage::

    python tools/paper_tables.py PAPER.tex [--check]

for example ``python tools/paper_tables.py ../shared/paper/hops-iccv2025.tex``. With
--check nothing is written; the exit status is 1 when the committed file differs from
what the .tex gives.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "hopslite" / "experiments" / "paper.json"

# The LaTeX label of each table, and how its rows and columns are named in the package
# (the condition names of `hopslite.PRESETS`, the method names of `hopslite.maps`).
MULTI_TABLES = {
    "table:HDC_refs_RobotCar": (
        "robotcar",
        "Table 1",
        2,
        ["dusk", "night", "overcast", "overcast2", "rain"],
    ),
    "table:HDC_refs_Nord": ("nordland", "Table 2", 0, ["fall", "spring", "summer", "winter"]),
    "table:HDC_refs_SFU": ("sfu", "Table 3", 1, ["dry", "dusk", "jan", "nov", "sept", "wet"]),
}
ROW_NAMES = {
    "sunny": "sunny",
    "dusk": "dusk",
    "night": "night",
    "overcast": "overcast",
    "overcast2": "overcast2",
    "rain": "rain",
    "fall": "fall",
    "spring": "spring",
    "summer": "summer",
    "winter": "winter",
    "dry": "dry",
    "jan": "jan",
    "nov": "nov",
    "sept": "sept",
    "wet": "wet",
    "dmat avg": "dmat mean",
    "pooling": "pooling",
    "hops (ours)": "hops",
    "synthetic dark": "synthetic dark",
    "poisson noise": "poisson noise",
    "downsample-upsample": "downsample-upsample",
}
MULTI_ROWS = ("dmat mean", "pooling", "hops")


def _table_body(tex: str, label: str) -> str:
    """The LaTeX between the \\begin{table...} that holds `label` and that label."""
    end = tex.index(f"\\label{{{label}}}")
    start = tex.rfind("\\begin{table", 0, end)
    return tex[start:end]


def _plain(cell: str) -> str:
    """A cell without formatting commands, citations, colours and braces."""
    cell = re.sub(r"~?\\cite\{[^}]*\}", "", cell)
    cell = re.sub(r"\\textcolor\{[^}]*\}", "", cell)
    cell = re.sub(r"\\(underline|textbf|multicolumn\{\d+\}\{[^}]*\})", "", cell)
    return cell.replace("{", "").replace("}", "").strip()


def _number(cell: str) -> float | None:
    text = _plain(cell).replace(",", "")  # thousands separators: 23,294
    return None if text == "-" else float(text)


def _rows(body: str) -> list[list[str]]:
    """Data rows (split on `\\\\`, cells on `&`), after the last \\hline of the header."""
    body = re.sub(r"(?m)%.*$", "", body)
    rows = []
    for raw in body.split("\\\\"):
        raw = raw.replace("\\hline", "").replace("\\bottomrule", "").replace("\\toprule", "")
        cells = [c.strip() for c in raw.split("&")]
        if len(cells) < 2:
            continue
        try:
            [_number(c) for c in cells[1:]]
        except ValueError:
            continue
        name = _plain(cells[0].splitlines()[-1]).lower()
        rows.append([name] + cells[1:])
    return rows


def multi_reference_tables(tex: str) -> dict:
    """Tables 1-3: {dataset: {"table", "tolerance", "queries", "descriptors", "recall"}}."""
    out = {}
    for label, (dataset, table, tolerance, queries) in MULTI_TABLES.items():
        body = _table_body(tex, label)
        descriptors = re.findall(r"\\textbf\{([A-Za-z0-9]+) \((\d+)D\)\}", body)
        recall = {name: {} for name, _ in descriptors}
        for name, *cells in _rows(body):
            values = [_number(c) for c in cells]
            if len(values) != len(descriptors) * len(queries):
                raise ValueError(f"{label}: row {name!r} has {len(values)} values")
            for d, (descriptor, _) in enumerate(descriptors):
                chunk = values[d * len(queries) : (d + 1) * len(queries)]
                recall[descriptor][ROW_NAMES[name]] = dict(zip(queries, chunk))
        out[dataset] = {
            "table": table,
            "tolerance": tolerance,
            "queries": queries,
            "descriptors": {n: int(dim) for n, dim in descriptors},
            "recall": recall,
        }
    return out


def synthetic_table(tex: str) -> dict:
    """Table 4 (SALAD, RobotCar, sunny plus three augmentations of it): {row: {query: R@1}}."""
    queries = ["dusk", "night", "overcast", "overcast2", "rain"]
    return {
        ROW_NAMES[name]: dict(zip(queries, map(_number, cells)))
        for name, *cells in _rows(_table_body(tex, "table:RobotCar_Synth"))
    }


def aggregation_table(tex: str) -> dict:
    """Supplementary Table 10 (MixVPR, RobotCar): {query: {column: R@1}}."""
    columns = [
        "sunny",
        "dusk",
        "night",
        "overcast",
        "overcast2",
        "rain",
        "dmat mean",
        "pooling",
        "hops",
        "dmat min",
        "dmat max",
        "dmat median",
    ]
    return {
        name: dict(zip(columns, map(_number, cells)))
        for name, *cells in _rows(_table_body(tex, "table:supp_feat_agg"))
    }


def identification_table(tex: str) -> dict:
    """Supplementary Table 9 (SALAD): {method: {(dataset, query): accuracy %}}."""
    queries = (
        [("robotcar", q) for q in ["dusk", "night", "overcast", "overcast2", "rain"]]
        + [("nordland", q) for q in ["fall", "spring", "summer", "winter"]]
        + [("sfu", q) for q in ["dry", "dusk", "jan", "nov", "sept", "wet"]]
    )
    names = {
        "single image": "single image",
        "pooled 10 images": "pooled 10 images",
        "hops (ours)": "hops",
    }
    return {
        names[name.replace("(10", "10").replace("images)", "images")]: dict(
            zip(queries, map(_number, cells))
        )
        for name, *cells in _rows(_table_body(tex, "table:dset_id"))
    }


# Misprints of the paper that the package corrects: (table label, row, column) -> (as
# printed, corrected, why). The tool checks that the .tex still prints the first value, so
# a corrected source makes it fail instead of silently keeping the correction.
ERRATA = {
    ("table:supp_google_lnd", "feat. dim.", 0): (
        8488,
        8448,
        "the original GLDv2 references are SALAD descriptors, 8448-dimensional like the "
        "HOPS column beside them and SALAD in Tables 1-3; 8488 swaps two digits",
    )
}


def _corrected(label: str, row: str, column: int, value):
    if (label, row, column) not in ERRATA:
        return value
    printed, corrected, _why = ERRATA[(label, row, column)]
    if value != printed:
        raise ValueError(
            f"{label}, row {row!r}, column {column}: the .tex prints {value}, not the "
            f"misprint {printed} that ERRATA corrects; update ERRATA"
        )
    return corrected


def landmarks_table(tex: str) -> dict:
    """Supplementary Table 8 (SALAD, GLDv2 micro): {strategy: {refs, dim, recall_at_1}}.

    The original references' dimension is printed 8488; :data:`ERRATA` corrects it to 8448.
    """
    label = "table:supp_google_lnd"
    rows = {
        name: [_corrected(label, name, i, _number(c)) for i, c in enumerate(cells)]
        for name, *cells in _rows(_table_body(tex, label))
    }
    strategies = ["all references", "hops", "projection"]
    return {
        s: {
            "references": int(rows["num. of refs."][i]),
            "dimensions": int(rows["feat. dim."][i]),
            "recall_at_1": rows["recall@1"][i],
        }
        for i, s in enumerate(strategies)
    }


def win_counts(tex: str) -> dict:
    """The win counts the captions of Tables 1-3 state: {dataset: (vs best single, vs multi)}."""
    out = {}
    for label, (dataset, *_rest) in MULTI_TABLES.items():
        caption = _table_body(tex, label).split("\\caption{", 1)[1]
        counts = re.findall(r"\\textbf\{(\d+/\d+|100\\%)\}", caption)
        out[dataset] = tuple("36/36" if c == "100\\%" else c for c in counts[:2])
    return out


def tables(tex: str) -> dict:
    """Every table the package carries, as the JSON document :data:`DATA` holds.

    JSON has no tuples: a win count is a two-item list, and Table 9's (dataset, query)
    columns are nested as ``{method: {dataset: {query: accuracy}}}``.
    """
    identification = {}
    for method, cells in identification_table(tex).items():
        nested = identification[method] = {}
        for (dataset, query), value in cells.items():
            nested.setdefault(dataset, {})[query] = value
    return {
        "about": (
            "The published numbers of Malone et al., ICCV 2025, and its supplementary, "
            "written from the paper's LaTeX by tools/paper_tables.py; do not edit by hand. "
            "Read by hopslite.experiments.paper."
        ),
        "multi_rows": list(MULTI_ROWS),
        "multi_reference": multi_reference_tables(tex),
        "win_counts": {d: list(counts) for d, counts in win_counts(tex).items()},
        "synthetic": synthetic_table(tex),
        "landmarks": landmarks_table(tex),
        "identification": identification,
        "aggregation": aggregation_table(tex),
    }


def _json(value, indent: int = 0) -> str:
    """Indented JSON with each innermost object or list (scalars only) on one line."""
    if not isinstance(value, (dict, list)) or all(
        not isinstance(v, (dict, list))
        for v in (value.values() if isinstance(value, dict) else value)
    ):
        return json.dumps(value, ensure_ascii=False)
    pad = " " * (indent + 1)
    if isinstance(value, list):
        items = [pad + _json(v, indent + 1) for v in value]
        return "[\n" + ",\n".join(items) + "\n" + " " * indent + "]"
    items = [
        f"{pad}{json.dumps(k, ensure_ascii=False)}: {_json(v, indent + 1)}"
        for k, v in value.items()
    ]
    return "{\n" + ",\n".join(items) + "\n" + " " * indent + "}"


def render(tex: str) -> str:
    """The text of :data:`DATA`: JSON, keys in the paper's order, a table row per line."""
    return _json(tables(tex)) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tex", help="the paper's LaTeX source, e.g. ../shared/paper/hops-iccv2025.tex")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    text = render(Path(args.tex).read_text(encoding="utf-8"))
    if args.check:
        same = DATA.exists() and DATA.read_text(encoding="utf-8") == text
        print("up to date" if same else f"{DATA.relative_to(ROOT)} differs from {args.tex}")
        return 0 if same else 1
    DATA.write_text(text, encoding="utf-8")
    print(f"wrote {DATA.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
