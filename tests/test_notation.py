"""One notation across the chapters: ``tools/notation.py`` on the sources."""

import json
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

import notation  # noqa: E402

BOOK = REPO_ROOT / "book"

CHAPTERS = sorted(p.stem for p in BOOK.glob("*.ipynb"))


def _notebook(tmp_path, cells, name="wrong"):
    nb = {"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    path = tmp_path / f"{name}.ipynb"
    path.write_text(json.dumps(nb), encoding="utf-8")
    return path


def _md(cid, text):
    return {"cell_type": "markdown", "id": cid, "metadata": {}, "source": text}


def _code(cid, text):
    return {
        "cell_type": "code",
        "id": cid,
        "metadata": {},
        "source": text,
        "outputs": [],
        "execution_count": None,
    }


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_chapter_uses_the_notation(chapter):
    found = notation.chapter_violations(BOOK / f"{chapter}.ipynb")
    assert not found, "\n".join(
        f"cell {cid}: {bad} in ${' '.join(math.split())[:80]}$ (use {use})"
        for cid, math, bad, use in found
    )


def test_notation_page_names_every_enforced_symbol():
    shown = notation.notation_page_symbols(BOOK / "notation.md")
    for sym in notation.NOTATION:
        for atom in notation.atoms(sym.symbol):
            assert atom in shown, f"book/notation.md's table does not show {sym.symbol}"


@pytest.mark.parametrize("page", ["notation.md", "intro.md"])
def test_notation_and_landing_pages_use_no_forbidden_alternative(page):
    text = (BOOK / page).read_text(encoding="utf-8")
    maths = notation.markdown_math(text)
    if page == "notation.md":
        assert len(maths) > len(notation.NOTATION)
    for math in maths:
        assert not notation.violations_in_math(math), math


def test_the_table_does_not_forbid_its_own_symbols():
    for sym in notation.NOTATION:
        assert not notation.violations_in_math(sym.symbol), sym.symbol


# --- the checker itself --------------------------------------------------------------


def test_checker_fails_on_a_wrong_chapter(tmp_path):
    path = _notebook(
        tmp_path,
        [
            _md(
                "m1",
                "The signature $b_j = \\sum_k x_{jk}$ in $D$ dimensions, and\n"
                "$$\n\\mathbf r_i^k = \\mathbf p_i + \\mathbf z_i^k\n$$",
            ),
            _code(
                "c1",
                "from IPython.display import Markdown\n"
                'Markdown(f"noise $1/\\\\sqrt{{D}}$ = {0.02:.2f}")',
            ),
            _code("c2", 'ax.set_xlabel(r"dimension $D$")'),
        ],
    )
    found = {(cid, bad) for cid, _, bad, _ in notation.chapter_violations(path)}
    assert found == {
        ("m1", "b_*"),
        ("m1", "x_{jk}"),
        ("m1", "D"),
        ("m1", r"\mathbf{z}_*^*"),
        ("c1", "D"),
        ("c2", "D"),
    }
    assert notation.main([str(path)]) == 1


def test_checker_passes_a_right_chapter(tmp_path):
    path = _notebook(
        tmp_path,
        [
            _md(
                "m1",
                "Shapes `(M, D)` and ```\nD = 3\n```\nin $n$ dimensions: "
                "$\\mathbf r_{\\text{fused}, i} = \\sum_{k=1}^K \\mathbf r_i^k$, "
                "$\\sigma_e$, $e^{-n\\varepsilon^2/2}$, $\\Delta = 0$, $d_\\text{eff}$.\n"
                "$$\n\\begin{aligned} \\mathbf r_i^k &= \\mathbf p_i + \\mathbf s^k "
                "+ \\mathbf e_i^k \\end{aligned}\n$$",
            ),
            _code("c1", 'D = 2560\nMarkdown(f"in ${D}$ dimensions, $1/\\\\sqrt{{n}}$")'),
        ],
    )
    assert notation.chapter_violations(path) == []
    assert notation.main([str(path)]) == 0


@pytest.mark.parametrize(
    "math, bad",
    [
        (r"O(MD)", ["D"]),  # a product of letters is read letter by letter
        (r"\{\pm1\}^D", ["D"]),  # the script of a brace is searched
        (r"\underbrace{x}_{\bar e_j \sim 0}", [r"\bar{e}_*"]),  # so is an operator's
        (r"\mathbf{z}", [r"\mathbf{z}"]),
        (r"\mathbf z_i^k", [r"\mathbf{z}_*^*"]),
        (r"\boldsymbol{\xi}_j", [r"\boldsymbol{\xi}_*"]),
        (r"d_{eff}", ["d_{eff}"]),
        (r"|e| > 5", ["e"]),
    ],
)
def test_atoms_that_are_forbidden(math, bad):
    assert [b for b, _ in notation.violations_in_math(math)] == bad


@pytest.mark.parametrize(
    "math",
    [
        r"\Delta",
        r"\mathrm{D}",
        r"\text{Dimension}",
        r"\sigma_e",
        r"\sigma_{e,k}",
        r"e^{-n}",
        r"\mathbf e_i^k",
        r"\bar{\mathbf{e}}_j",
        r"\mathbf{S}_{ij}",
        r"s_d",
        r"\begin{aligned} a \end{aligned}",
        r"\mathbf r_{\text{fused},i}",
        r"\mathbf{r}_j",
        r"\mathcal{D}",
        r"\mathbf{D}",
        r"z",
    ],
)
def test_atoms_that_are_allowed(math):
    assert notation.violations_in_math(math) == []


def test_bold_spellings_parse_alike():
    a = notation.atoms(r"\mathbf r_{\text{fused}, i}")
    b = notation.atoms(r"\mathbf{r}_{\text{fused},i}")
    assert a == b and len(a) == 1


def test_pattern_must_be_one_symbol():
    with pytest.raises(ValueError, match="one LaTeX symbol"):
        notation.pattern("a + b")


def test_page_without_notation_section(tmp_path):
    page = tmp_path / "notation.md"
    page.write_text("# Title\n\n## Other\n", encoding="utf-8")
    with pytest.raises(ValueError, match="Notation"):
        notation.notation_page_symbols(page)
    page.write_text(
        "# Notation\n\n| symbol | meaning |\n|---|---|\n| $M$ | places |\n\n# Next\n",
        encoding="utf-8",
    )
    assert notation.notation_page_symbols(page) == notation.atoms("M")
