"""The paper's numbers as the package carries them (hopslite.experiments.paper)."""

import doctest
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from hopslite.experiments import paper

ROOT = Path(__file__).resolve().parents[1]
TEX = ROOT.parent / "shared" / "paper" / "hops-iccv2025.tex"


def _tool():
    spec = importlib.util.spec_from_file_location(
        "paper_tables", ROOT / "tools" / "paper_tables.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(not TEX.exists(), reason=f"the paper's source is not at {TEX}")
def test_data_file_is_what_the_tex_gives():
    assert _tool().main([str(TEX), "--check"]) == 0


def test_the_data_file_ships_with_the_package():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11+
    package_data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-data"
    ]
    assert paper.DATA_FILE.name in package_data["hopslite.experiments"]
    assert paper.DATA_FILE.parent == ROOT / "hopslite" / "experiments"


def test_doctests():
    assert doctest.testmod(paper).failed == 0


def _wins(strict: bool) -> dict[str, int]:
    """Count HOPS wins from the numbers, as the captions do (or strictly)."""
    better = (lambda a, b: a > b) if strict else (lambda a, b: a >= b)
    out = {}
    for dataset, table in paper.MULTI_REFERENCE.items():
        single = multi = 0
        for rows in table["recall"].values():
            refs = [r for r in rows if r not in paper.MULTI_ROWS]
            for q in table["queries"]:
                best = max(rows[r][q] for r in refs if rows[r][q] is not None)
                single += better(rows["hops"][q], best)
                multi += better(rows["hops"][q], max(rows["dmat mean"][q], rows["pooling"][q]))
        out[dataset] = (single, multi)
    return out


def test_captions_count_ties_as_wins():
    # The captions' counts are what the numbers give when a tie counts as a win ...
    n = {d: len(t["recall"]) * len(t["queries"]) for d, t in paper.MULTI_REFERENCE.items()}
    assert {
        d: (f"{s}/{n[d]}", f"{m}/{n[d]}") for d, (s, m) in _wins(strict=False).items()
    } == paper.WIN_COUNTS
    # ... and strictly better, HOPS beats the other multi-reference methods in 61 of 90.
    assert sum(m for _, m in _wins(strict=True).values()) == 61
    assert sum(m for _, m in _wins(strict=False).values()) == 69


def test_single_reference_matrix():
    refs, queries, r = paper.single_reference_matrix("robotcar", "NetVLAD")
    assert refs == ["sunny", "dusk", "night", "overcast", "overcast2", "rain"]
    assert queries == ["dusk", "night", "overcast", "overcast2", "rain"]
    assert r.shape == (6, 5) and r.dtype == np.float64
    assert r[0].tolist() == [25.5, 9.8, 68.0, 79.1, 73.5]  # Table 1, NetVLAD, Sunny row
    # A set is never its own query: exactly those cells are empty.
    empty = [(refs[i], queries[j]) for i, j in zip(*np.nonzero(np.isnan(r)))]
    assert empty == [(q, q) for q in queries]
    with pytest.raises(ValueError, match="dataset must be one of"):
        paper.single_reference_matrix("oxford", "NetVLAD")
    with pytest.raises(ValueError, match="descriptor must be one of"):
        paper.single_reference_matrix("sfu", "netvlad")


def test_single_reference_rmse():
    refs, queries, r = paper.single_reference_matrix("sfu", "NetVLAD")
    exact = {(a, b): r[i, j] for i, a in enumerate(refs) for j, b in enumerate(queries) if a != b}
    assert paper.single_reference_rmse(exact, "sfu") == (0.0, 30)
    # Off by +3 everywhere, plus cells the paper does not have (night): those are left out.
    shifted = {k: v + 3 for k, v in exact.items()} | {("night", "dry"): 0.0, ("dry", "night"): 0.0}
    rmse, cells = paper.single_reference_rmse(shifted, "sfu")
    assert cells == 30 and rmse == pytest.approx(3.0)
    with pytest.raises(ValueError, match="no \\(reference, query\\) cell"):
        paper.single_reference_rmse({("night", "dry"): 1.0}, "sfu")


def test_other_tables():
    assert paper.SYNTHETIC["hops"]["dusk"] == 76.1
    assert paper.LANDMARKS["hops"] == {"references": 3103, "dimensions": 8448, "recall_at_1": 65.8}
    # the paper prints 8488 for the original SALAD references: corrected to SALAD's 8448
    assert (
        paper.LANDMARKS["all references"]["dimensions"]
        == paper.MULTI_REFERENCE["robotcar"]["descriptors"]["SALAD"]
    )
    assert paper.IDENTIFICATION["hops"][("sfu", "jan")] == 99.74
    assert len(paper.IDENTIFICATION["hops"]) == 15
    # Supplementary Table 10: the min rule ranks as pooling does (max similarity), and the
    # paper's two columns agree, which is a check of the typed numbers.
    for row in paper.AGGREGATION.values():
        assert row["dmat min"] == row["pooling"]


def test_errata_are_checked_against_the_printed_value():
    tool = _tool()
    body = (
        "\\begin{table}\\begin{tabular}{l}\\toprule\n"
        " & a & b & c\\\\\n\\hline\n"
        "Num. of Refs. & 10 & 2 & 10 \\\\\nFeat. Dim. & {} & 8448 & 1024 \\\\\n"
        "Recall@1 & 69.7 & 65.8 & 59.7 \\\\\n\\bottomrule\\end{tabular}\\label{table:supp_google_lnd}\\end{table}"
    )
    assert tool.landmarks_table(body.replace("{}", "8488"))["all references"]["dimensions"] == 8448
    with pytest.raises(ValueError, match="update ERRATA"):
        tool.landmarks_table(body.replace("{}", "8448"))
