"""The README: short, every file it names exists, its figure is drawn by its script."""

import re
import runpy
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()


def test_the_readme_is_short_and_has_the_sections_a_newcomer_looks_for():
    assert len(README.splitlines()) <= 130
    headings = re.findall(r"^## (.+)$", README, re.M)
    for heading in (
        "Quick start",
        "The library in ten lines",
        "The chapters",
        "Read more",
        "How to cite",
        "Licence",
    ):
        assert heading in headings, heading


def test_every_repository_path_the_readme_and_docs_name_exists():
    texts = {p: p.read_text() for p in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]}
    for path, text in texts.items():
        for name in re.findall(
            r"`((?:docs|tools|benchmarks|book|tests|data_scripts)/[\w./-]+)`", text
        ):
            if "*" in name or "<" in name:
                continue
            assert (REPO / name.rstrip("/")).exists(), (
                f"{path.name} names {name}, which does not exist"
            )


def test_the_readme_figure_is_in_the_repository_and_named_by_its_script():
    figure = re.search(r"!\[[^\]]+\]\((docs/img/[\w.-]+\.svg)\)", README).group(1)
    assert (REPO / figure).is_file()
    script = (REPO / "tools" / "readme_figure.py").read_text()
    assert figure in script and "python tools/readme_figure.py" in README


def test_the_figure_script_draws_an_svg_from_a_comparison_table(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    figure = runpy.run_path(str(REPO / "tools" / "readme_figure.py"), run_name="readme_figure")
    methods = ["best single", "dMat mean", "Pooling", "HOPS"]
    columns = pd.MultiIndex.from_product([["book", "paper"], methods], names=["source", "method"])
    index = pd.MultiIndex.from_tuples(
        [("urban", "dusk"), ("urban", "night"), ("railway", "winter")], names=["world", "query"]
    )
    table = pd.DataFrame(
        [[10, 20, 30, 40, 15, 25, 35, 45]] * 3, index=index, columns=columns, dtype=float
    )
    out = tmp_path / "figure.svg"
    figure["draw"](table, out)
    text = out.read_text()
    assert text.startswith("<?xml") and "<svg" in text
    assert out.stat().st_size < 200_000


def test_no_development_history_in_what_users_read():
    texts = [REPO / "README.md", REPO / "CITATION.cff", *sorted((REPO / "docs").glob("*.md"))]
    for path in texts:
        text = path.read_text()
        assert not re.search(r"\bsession\b|\bissue #?\d+", text, re.I), path.name
