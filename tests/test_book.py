"""The book's sources: every chapter listed, none committed with outputs."""

import ast
import json
import re
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO_ROOT / "tools"))

import yaml  # noqa: E402
from stage_book import chapter_notebooks, toc_files  # noqa: E402

NOTEBOOKS = sorted((REPO_ROOT / "book").rglob("*.ipynb"))


def test_toc_lists_every_notebook_and_only_existing_files():
    listed = {p.resolve() for p in chapter_notebooks(REPO_ROOT)}
    on_disk = {p.resolve() for p in NOTEBOOKS if ".ipynb_checkpoints" not in p.parts}
    assert on_disk, "no chapter notebooks in book/"
    assert listed == on_disk, f"in book/ but not in _toc.yml: {on_disk - listed}"


def test_toc_files_walks_nested_parts():
    toc = {"root": "a", "parts": [{"chapters": [{"file": "b", "sections": [{"file": "c"}]}]}]}
    assert toc_files(toc) == ["a", "b", "c"]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_committed_without_outputs(path):
    nb = json.loads(path.read_text())
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] == "code":
            assert not cell.get("outputs"), f"{path.name} cell {i} has outputs: strip them"
            assert cell.get("execution_count") is None, (
                f"{path.name} cell {i} has an execution count"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_chapter_starts_with_a_title_and_has_an_exercise_with_solution(path):
    nb = json.loads(path.read_text())
    first = "".join(nb["cells"][0]["source"])
    assert first.startswith("# "), f"{path.name} must open with a '# Title' markdown cell"
    text = "".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    assert "{exercise}" in text and ("{solution}" in text or "{solution-start}" in text)


def test_config_uses_jupyter_book_v1_layout():
    config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text())
    assert config["execute"]["execute_notebooks"] in {"cache", "force", "auto"}
    assert "sphinx_exercise" in config["sphinx"]["extra_extensions"]


# -- Numbered figures, tables and equations ------------------------------------------
# A code cell that draws carries `mystnb.figure` metadata (name, caption): the book
# wraps its plot in a numbered figure. Tables come from `hl.report.table(...,
# name=...)`; equations are labelled `$$ ... $$ (eq-...)`. Every label is cited with
# {numref} or {eq} in the book, except labels containing "-real-": those figures and
# tables need the optional real datasets and may be missing, so the prose must not
# {numref} them (a dangling reference fails the -W build).
DRAWS = re.compile(r"plt\.subplots\(|plt\.figure\(|show_matches\(|heatmap\(")
MD_DIRECTIVE_NAME = re.compile(r"\{(table|figure)\}[^\n]*\n(?::[a-z-]+:[^\n]*\n)*?:name:\s*(\S+)")
EQ_LABEL = re.compile(r"\$\$\s*\(([^)\s]+)\)")
CITED = re.compile(r"\{(?:numref|ref|eq)\}`(?:[^`<]*<)?([^`>]+)>?`")
LABEL = re.compile(r"^(fig|tab|eq)-[a-z0-9]+(?:-[a-z0-9]+)*$")


def _cells(path):
    return json.loads(path.read_text())["cells"]


def _table_names(src: str) -> list[str]:
    """The literal `name=` of every `report.table(...)` call in a code cell."""
    from IPython.core.inputtransformer2 import TransformerManager

    tree = ast.parse(TransformerManager().transform_cell(src))  # %magics -> Python
    names = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "table"
            and isinstance(node.func.value, ast.Attribute)
            and node.func.value.attr == "report"
        ):
            name = [k.value for k in node.keywords if k.arg == "name"]
            assert name and isinstance(name[0], ast.Constant), (
                f"report.table needs a literal name=: {ast.unparse(node)[:80]}"
            )
            names.append(name[0].value)
    return names


def _labels(path) -> dict[str, str]:
    """label -> kind ('figure', 'table', 'equation') defined in one notebook."""
    found = {}
    for cell in _cells(path):
        src = "".join(cell["source"])
        if cell["cell_type"] == "code":
            fig = cell.get("metadata", {}).get("mystnb", {}).get("figure")
            if fig:
                found[fig["name"]] = "figure"
            for name in _table_names(src):
                found[name] = "table"
        else:
            for name in EQ_LABEL.findall(src):
                found[name] = "equation"
            for kind, name in MD_DIRECTIVE_NAME.findall(src):
                found[name] = kind
    return found


def _book_text() -> str:
    sources = NOTEBOOKS + sorted((REPO_ROOT / "book").glob("*.md"))
    return "\n".join(
        "".join("".join(c["source"]) for c in _cells(p)) if p.suffix == ".ipynb" else p.read_text()
        for p in sources
    )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_plot_is_a_numbered_figure_with_a_caption(path):
    for i, cell in enumerate(_cells(path)):
        if cell["cell_type"] != "code" or not DRAWS.search("".join(cell["source"])):
            continue
        fig = cell.get("metadata", {}).get("mystnb", {}).get("figure", {})
        assert fig.get("name") and fig.get("caption", "").strip(), (
            f"{path.name} cell {i} draws a figure: give it mystnb.figure name and caption"
        )
        assert fig["name"].startswith("fig-") and LABEL.match(fig["name"]), fig["name"]
        src = "".join(cell["source"])
        assert len(re.findall(r"plt\.subplots\(|plt\.figure\(", src)) <= 1, (
            f"{path.name} cell {i}: one figure per cell (its figure metadata wraps every output)"
        )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_label_is_well_formed_and_cited(path):
    cited = set(CITED.findall(_book_text()))
    for label, kind in _labels(path).items():
        assert LABEL.match(label), f"{path.name}: {kind} label {label!r} is not fig-/tab-/eq-..."
        if "-real-" in label:
            assert label not in cited, (
                f"{path.name}: {label} needs optional data; refer to it in words, not by number"
            )
        else:
            assert label in cited, (
                f"{path.name}: {kind} {label} is never cited ({{numref}} / {{eq}})"
            )


def test_labels_are_unique_across_the_book():
    seen = {}
    for path in NOTEBOOKS:
        for label in _labels(path):
            assert label not in seen, f"{label} is defined in {seen[label]} and {path.name}"
            seen[label] = path.name


def test_book_has_numbered_figures_tables_and_equations():
    kinds = [kind for path in NOTEBOOKS for kind in _labels(path).values()]
    for kind in ("figure", "table", "equation"):
        assert kind in kinds, f"no numbered {kind} in the book"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_chapters_that_draw_use_the_book_style(path):
    code = ["".join(c["source"]) for c in _cells(path) if c["cell_type"] == "code"]
    first_plot = next((i for i, src in enumerate(code) if DRAWS.search(src)), None)
    if first_plot is not None:
        styled = [i for i, src in enumerate(code) if "use_book_style()" in src]
        assert styled and styled[0] < first_plot, (
            f"{path.name}: call use_book_style() before the first plot"
        )


# -- MyST comments ---------------------------------------------------------------------
# In MyST Markdown a line that starts with `%` is a comment: it vanishes from the HTML
# while Jupyter shows it (a sentence wrapped as "... 70.6\n% on dusk" loses a line).
FENCE = re.compile(r"^\s*(`{3,}|~{3,})")


def _comment_lines(markdown: str) -> list[str]:
    """Lines of a Markdown text that MyST reads as comments (outside code fences)."""
    found, fence = [], None
    for line in markdown.split("\n"):
        opened = FENCE.match(line)
        if opened:
            mark = opened.group(1)[0]
            fence = None if fence == mark else (fence or mark)
            continue
        if fence is None and line.lstrip().startswith("%"):
            found.append(line)
    return found


def test_comment_lines_found_outside_fences_only():
    text = "a sentence ending at 70.6\n% on dusk\n```python\n%timeit f()\n```\n  %x"
    assert _comment_lines(text) == ["% on dusk", "  %x"]


@pytest.mark.parametrize(
    "path", NOTEBOOKS + sorted((REPO_ROOT / "book").glob("*.md")), ids=lambda p: p.name
)
def test_no_markdown_line_starts_with_percent(path):
    if path.suffix == ".md":
        cells = [(0, path.read_text())]
    else:
        cells = [
            (i, "".join(c["source"]))
            for i, c in enumerate(_cells(path))
            if c["cell_type"] == "markdown"
        ]
    bad = [(i, line) for i, text in cells for line in _comment_lines(text)]
    assert not bad, (
        f"{path.name}: Markdown lines starting with % are MyST comments and "
        f"vanish from the book (rewrap them): {bad}"
    )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_plotting_cells_are_collapsed(path):
    """A figure's code folds away in the book (`hide-input`); the method code stays shown."""
    for i, cell in enumerate(_cells(path)):
        if cell["cell_type"] == "code" and cell.get("metadata", {}).get("mystnb", {}).get(
            "figure"
        ):
            assert "hide-input" in cell["metadata"].get("tags", []), (
                f"{path.name} cell {i} draws a figure: tag it hide-input"
            )


def test_exercises_have_a_heading_that_jupyter_shows():
    """Jupyter cannot render the exercise directive: a line only Jupyter shows (the book's
    CSS hides .jupyter-only) numbers it as the book does, Exercise <chapter>.<k>."""
    for chapter, path in enumerate(chapter_notebooks(REPO_ROOT), start=1):
        text = "\n".join(
            "".join(c["source"]) for c in _cells(path) if c["cell_type"] == "markdown"
        )
        blocks = re.findall(r"(?:^|\n)(.*)\n\n(?:`{3,}|:{3,})\{exercise\}", text)
        assert blocks, f"{path.name} has no exercise"
        want = [
            f'<span class="jupyter-only">**Exercise {chapter}.{k}**</span>'
            for k in range(1, len(blocks) + 1)
        ]
        assert blocks == want, f"{path.name}: exercise headings {blocks}, expected {want}"


def test_landing_page_reading_times_are_the_estimates_of_the_chapters():
    from reading_time import rows

    intro = (REPO_ROOT / "book" / "intro.md").read_text()
    shown = dict(re.findall(r"\{doc\}`[^`<]*<(\w+)>` \| (\d+) min \|", intro))
    assert shown == {stem: str(minutes) for stem, _, minutes in rows(REPO_ROOT)}, (
        "book/intro.md's reading times differ from tools/reading_time.py: update the table"
    )


def test_the_staged_book_holds_the_chapters_and_the_results_they_read(tmp_path):
    """make test executes a staged copy: it must see what `make book` sees beside book/."""
    import stage_book

    stage_book.main(str(tmp_path / "staged"))
    staged = tmp_path / "staged"
    assert sorted(p.name for p in (staged / "benchmarks" / "results").glob("*.json")) == sorted(
        p.name for p in (REPO_ROOT / "benchmarks" / "results").glob("*.json")
    )
    listed = (staged / "chapters.txt").read_text().split()
    assert [Path(p).name for p in listed] == [p.name for p in chapter_notebooks(REPO_ROOT)]
    assert (
        yaml.safe_load((staged / "_config.yml").read_text())["execute"]["execute_notebooks"]
        == "off"
    )
