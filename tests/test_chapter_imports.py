"""The chapters reach hopslite one way (docs/writing_chapters.md, "Imports").

``import hopslite as hl`` is the chapters' only import of hopslite, and every name is
written from ``hl`` by the shortest path the root offers: ``hl.book_worlds``, not
``hl.data.corpus.book_worlds``; ``hl.theory.signature_snr``, not
``hl.experiments.theory.signature_snr``; ``hl.chapters.synthetic.fusion_subsets``.
Any other import of hopslite in a chapter's code cells fails.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

import hopslite as hl

ROOT = Path(__file__).resolve().parents[1]
CHAPTERS = sorted((ROOT / "book").glob("*.ipynb"))
IDIOM = "import hopslite as hl"


def _code_trees(path: Path):
    from IPython.core.inputtransformer2 import TransformerManager

    for cell in json.loads(path.read_text())["cells"]:
        if cell["cell_type"] == "code":
            yield ast.parse(
                TransformerManager().transform_cell("".join(cell["source"]))
            )  # %magics -> Python


def _hopslite_imports(tree) -> list[str]:
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(
            a.name.split(".")[0] == "hopslite" for a in node.names
        ):
            out.append(ast.unparse(node))
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "hopslite":
            out.append(ast.unparse(node))
    return out


def _is_module(dotted: str) -> bool:
    parts = dotted.split(".")
    base = ROOT.joinpath(*parts)
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def shortest(chain: list[str]) -> list[str]:
    """The shortest spelling from ``hl`` of the attribute chain ``hl.<chain>``."""
    first = chain[0]
    module = hl._LAZY_MODULES.get(
        first, f"hopslite.{first}" if _is_module(f"hopslite.{first}") else "hopslite"
    )
    rest = chain[1:] if module != "hopslite" else chain
    while rest and _is_module(f"{module}.{rest[0]}"):
        module, rest = f"{module}.{rest[0]}", rest[1:]
    aliases = {m: name for name, m in hl._LAZY_MODULES.items()}
    if rest and hl._LAZY.get(rest[0]) == module:
        return rest  # a chapter convenience: hl.book_worlds
    parts = module.split(".")
    for i in range(len(parts), 1, -1):  # the longest module path the root names
        if ".".join(parts[:i]) in aliases:
            return [aliases[".".join(parts[:i])]] + parts[i:] + rest
    return parts[1:] + rest


def _hl_chains(tree):
    """Every maximal attribute chain that starts at the name ``hl``, as a list of names."""
    inner = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute):
            inner.add(id(node.value))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and id(node) not in inner:
            names, value = [], node
            while isinstance(value, ast.Attribute):
                names.append(value.attr)
                value = value.value
            if isinstance(value, ast.Name) and value.id == "hl":
                yield names[::-1]


def test_shortest_spelling():
    assert shortest(["data", "corpus", "book_worlds"]) == ["book_worlds"]
    assert shortest(["experiments", "theory", "signature_snr"]) == ["theory", "signature_snr"]
    assert shortest(["experiments", "chapters", "synthetic", "fusion_subsets"]) == [
        "chapters",
        "synthetic",
        "fusion_subsets",
    ]
    assert shortest(["experiments", "paper", "LANDMARKS"]) == ["experiments", "paper", "LANDMARKS"]
    assert shortest(["report", "plotting", "HOPS_COLOR"]) == ["report", "plotting", "HOPS_COLOR"]
    assert shortest(["HOPS"]) == ["HOPS"] and shortest(["report", "table"]) == ["report", "table"]


@pytest.mark.parametrize("path", CHAPTERS, ids=lambda p: p.stem)
def test_chapter_follows_the_import_idiom(path):
    trees = list(_code_trees(path))
    imports = [s for tree in trees for s in _hopslite_imports(tree)]
    assert IDIOM in imports, f"{path.name} does not import hopslite as hl"
    others = [s for s in imports if s != IDIOM]
    assert not others, f"{path.name}: reach these through hl (docs/writing_chapters.md): {others}"
    longer = sorted(
        {".".join(["hl", *c]) for tree in trees for c in _hl_chains(tree) if shortest(c) != c}
    )
    assert not longer, f"{path.name}: write these by the root's shorter path: {longer}"


def test_the_checks_see_what_breaks_the_idiom():
    tree = ast.parse(
        "import hopslite as hl\nfrom hopslite.data.corpus import book_worlds\nimport hopslite.maps\n"
        "w = hl.data.corpus.book_worlds()\nt = hl.experiments.theory.signature_snr(1, 2)\n"
        "ok = hl.report.table(hl.chapters.synthetic.paper_gain(), 'c', name='tab-x')"
    )
    assert _hopslite_imports(tree) == [
        IDIOM,
        "from hopslite.data.corpus import book_worlds",
        "import hopslite.maps",
    ]
    chains = {".".join(c): shortest(c) for c in _hl_chains(tree)}
    assert chains == {
        "data.corpus.book_worlds": ["book_worlds"],
        "experiments.theory.signature_snr": ["theory", "signature_snr"],
        "report.table": ["report", "table"],
        "chapters.synthetic.paper_gain": ["chapters", "synthetic", "paper_gain"],
    }
