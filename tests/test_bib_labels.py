"""The bibliography's labels are author-year, like the citations in the text."""

import sys
from pathlib import Path

import yaml
from pybtex.database import parse_file, parse_string
from pybtex.plugin import find_plugin

REPO_ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((REPO_ROOT / "_config.yml").read_text())
sys.path.insert(0, str(REPO_ROOT / CONFIG["sphinx"]["local_extensions"]["bib_labels"]))

import bib_labels  # noqa: E402


class _App:
    def __init__(self):
        self.extensions = []


def _labels(bib):
    bib_labels.setup(_App())
    style = find_plugin("pybtex.style.formatting", "author_year")()
    return {e.key: e.label for e in style.format_entries(bib.entries.values())}


def test_config_uses_the_author_year_labels_with_author_year_citations():
    sphinx = CONFIG["sphinx"]
    assert sphinx["config"]["bibtex_reference_style"] == "author_year"
    assert sphinx["config"]["bibtex_default_style"] == "author_year"
    assert (REPO_ROOT / sphinx["local_extensions"]["bib_labels"] / "bib_labels.py").is_file()


def test_labels_of_the_books_references():
    labels = _labels(parse_file(str(REPO_ROOT / "book" / "references.bib")))
    assert labels["malone2025hops"] == "Malone et al., 2025"
    assert labels["neubert2021hyperdimensional"] == "Neubert and Schubert, 2021"
    assert all("\\" not in label and "{" not in label for label in labels.values()), labels
    assert len(set(labels.values())) == len(labels)


def test_one_author_and_clashing_labels_get_letters():
    bib = parse_string(
        """
        @article{a1, author = {Vershynin, Roman}, title = {One}, journal = {J}, year = {2018}}
        @article{a2, author = {Vershynin, Roman}, title = {Two}, journal = {J}, year = {2018}}
        @article{b, author = {van der Maaten, Laurens and Hinton, Geoffrey}, title = {T}, journal = {J}, year = {2008}}
    """,
        "bibtex",
    )
    labels = _labels(bib)
    assert sorted([labels["a1"], labels["a2"]]) == ["Vershynin, 2018a", "Vershynin, 2018b"]
    assert labels["b"] == "van der Maaten and Hinton, 2008"
    accented = parse_string(
        "@article{c, author = {Arandjelovi{\\'c}, Relja and Gronat, Petr and Sivic, Josef},"
        " title = {N}, journal = {J}, year = {2016}}",
        "bibtex",
    )
    assert _labels(accented)["c"] == "Arandjelović et al., 2016"
