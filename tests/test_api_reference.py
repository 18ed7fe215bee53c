"""The API reference (book/api/): every public module documented once, the build configured."""

import importlib
import pkgutil
import re
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
API = REPO / "book" / "api"
CONFIG = yaml.safe_load((REPO / "_config.yml").read_text())
sys.path.insert(0, str(REPO / CONFIG["sphinx"]["local_extensions"]["numpy_returns"]))
sys.path.insert(0, str(REPO / "tools"))

from numpy_returns import sentence_sections  # noqa: E402
from stage_book import toc_files  # noqa: E402


def _documented() -> list[str]:
    return [
        m
        for page in sorted(API.glob("*.md"))
        for m in re.findall(r"^\.\. automodule:: (\S+)$", page.read_text(), re.M)
    ]


def _public_modules() -> set[str]:
    import hopslite

    found = {f"hopslite.{name}" for name in ("hdc", "similarity", "maps", "metrics")}
    for package in ("data", "experiments", "report"):
        module = importlib.import_module(f"hopslite.{package}")
        found |= {
            info.name
            for info in pkgutil.walk_packages(module.__path__, prefix=f"hopslite.{package}.")
            if not any(part.startswith("_") for part in info.name.split("."))
        }
    assert hopslite  # imported for its subpackages
    return found


def test_every_public_module_is_documented_exactly_once():
    documented = _documented()
    assert sorted(documented) == sorted(set(documented)), (
        "a module documented twice (duplicate objects)"
    )
    assert set(documented) == _public_modules()


def test_every_documented_module_imports_and_has_a_docstring():
    for name in _documented():
        assert importlib.import_module(name).__doc__, name


def test_the_appendix_is_in_the_table_of_contents_and_autodoc_is_configured():
    toc = toc_files(yaml.safe_load((REPO / "_toc.yml").read_text()))
    assert {f"book/api/{p.stem}" for p in API.glob("*.md")} <= set(toc)
    assert toc[-5:] == [
        "book/api/index",
        "book/api/core",
        "book/api/data",
        "book/api/experiments",
        "book/api/report",
    ]
    extensions = CONFIG["sphinx"]["extra_extensions"]
    assert {"sphinx.ext.autodoc", "sphinx.ext.napoleon"} <= set(extensions)
    sections = set(CONFIG["sphinx"]["config"]["napoleon_custom_sections"])
    from numpy_returns import SECTIONS

    assert set(SECTIONS.values()) <= sections


def test_a_sentence_returns_section_is_renamed_and_kept_whole():
    lines = [
        "Sum the sets.",
        "",
        "Parameters",
        "----------",
        "x : array",
        "    The sets.",
        "",
        "Returns",
        "-------",
        "(M, D) float32 array: the element-wise sum (not",
        "normalised).",
        "",
        "Examples",
        "--------",
        ">>> 1",
        "1",
    ]
    out = sentence_sections(lines)
    assert out[7:12] == [
        "Return value",
        "------------",
        "(M, D) float32 array: the element-wise sum (not",
        "normalised).",
        "",
    ]
    assert out[:7] == lines[:7] and out[12:] == lines[12:]


def test_named_or_indented_returns_are_left_to_napoleon():
    named = [
        "Returns",
        "-------",
        "mean : (D,) array",
        "components : (o, D) array of",
        "    rows.",
    ]
    typed = ["Returns", "-------", "pandas.DataFrame", "    One row per place,", "    best first."]
    one_line = ["Returns", "-------", "(Q, k) int64 array."]
    for lines in (named, typed, one_line):
        assert sentence_sections(lines) == lines
