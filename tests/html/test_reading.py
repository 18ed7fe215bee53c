"""The prose of the built book: sentences that carry a conclusion, not a table of numbers.

A sentence of a chapter's paragraphs and list items (Markdown outputs of code cells
included) may quote at most :data:`MAX_NUMBERS` numbers; the rest belongs in a table or a
figure. Counted on the built HTML (``HOPSLITE_BUILT_HTML``, set by ``make test``), so glued
numbers count as the reader sees them. Not counted: tables, captions, code, equations, and
the text of links (figure, table and section references, citations, e.g. "Fig. 4.2").

:data:`DENSE_SENTENCES` gives, per page, how many sentences over the limit it has today;
the numbers may only go down (a page not listed may have none).
"""

from __future__ import annotations

import os
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

HTML = os.environ.get("HOPSLITE_BUILT_HTML")
MAX_NUMBERS = 5

#: page stem -> sentences with more than MAX_NUMBERS numbers today (to bring down to 0).
#: (projection: prediction 8, quoted verbatim from docs/preregistration/gardens_point.md)
DENSE_SENTENCES: dict[str, int] = {"projection": 1}

_SKIP = {"table", "figcaption", "pre", "code", "a", "script", "style", "nav", "math", "svg"}
_SKIP_CLASSES = {"math", "cell_input", "caption", "citation", "bibliography", "toctree-wrapper"}
_BLOCKS = {"p", "li", "dd"}
_NUMBER = re.compile(r"(?<![\w@.])[-+\u2212]?\d+(?:[.,]\d+)*")
_SENTENCE_END = re.compile(r"(?<=[.!?])\s+(?=[A-Z(\"\u201c])")
_VOID = {"br", "img", "hr", "input", "meta", "link", "source", "wbr", "col", "area"}


class _Prose(HTMLParser):
    """The text of the paragraphs and list items of the page's article, one per block."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack: list[tuple[str, bool, bool]] = []  # (tag, skip, block)
        self.blocks: list[str] = []
        self._text: list[list[str]] = []
        self._article = 0

    def _skipping(self) -> bool:
        return any(skip for _, skip, _ in self.stack)

    def handle_starttag(self, tag, attrs):
        if tag in _VOID:
            return
        attrs = dict(attrs)
        classes = set((attrs.get("class") or "").split())
        if tag == "article" or attrs.get("role") == "main":
            self._article += 1
        skip = tag in _SKIP or bool(classes & _SKIP_CLASSES)
        block = tag in _BLOCKS and not self._skipping() and not skip
        if block:
            self._text.append([])
        self.stack.append((tag, skip, block))

    def handle_endtag(self, tag):
        if tag in _VOID or not any(t == tag for t, _, _ in self.stack):
            return
        while self.stack:
            t, _, block = self.stack.pop()
            if block:
                self.blocks.append(" ".join("".join(self._text.pop()).split()))
            if tag == "article" and t == "article":
                self._article -= 1
            if t == tag:
                break

    def handle_data(self, data):
        if self._text and self._article and not self._skipping():
            self._text[-1].append(data)  # a nested block's words are its own, not its parent's


def numbers(sentence: str) -> list[str]:
    """The numbers a sentence quotes (``Recall@1``'s 1 is a name, not a number)."""
    return _NUMBER.findall(sentence)


def dense_sentences(html: str, max_numbers: int = MAX_NUMBERS) -> list[str]:
    """The sentences of a page's prose that quote more than ``max_numbers`` numbers."""
    parser = _Prose()
    parser.feed(html)
    return [
        s
        for block in parser.blocks
        for s in _SENTENCE_END.split(block)
        if len(numbers(s)) > max_numbers
    ]


def test_the_count_reads_prose_only():
    html = """<html><body><nav><p>1 2 3 4 5 6 7</p></nav><article role="main">
    <p>HOPS reaches 71.2 % at K = 3, against 60.1 %, 58.0 %, 40.2 % and 12.5 % for the
    others. Recall@1 rises from 10 to 20 (<a href="#f">Fig. 4.2</a>, <a href="#c">Malone
    et al., 2025</a>) <span class="math">\\(1 2 3 4 5 6\\)</span>.</p>
    <table><tr><td>1</td><td>2</td><td>3</td><td>4</td><td>5</td><td>6</td></tr></table>
    <ul><li>Seven: 1, 2, 3, 4, 5, 6, 7.</li></ul><pre>1 2 3 4 5 6 7</pre>
    <div class="cell_output"><p>Output: 1.5, 2.5, 3.5, 4.5, 5.5 and 6.5 points.</p></div>
    </article></body></html>"""
    assert dense_sentences(html) == [
        "HOPS reaches 71.2 % at K = 3, against 60.1 %, 58.0 %, 40.2 % and 12.5 % for the others.",
        "Seven: 1, 2, 3, 4, 5, 6, 7.",
        "Output: 1.5, 2.5, 3.5, 4.5, 5.5 and 6.5 points.",
    ]
    assert numbers("Recall@1 of 3,351 places is 62.5 %, or -0.5 points") == [
        "3,351",
        "62.5",
        "-0.5",
    ]


def _chapter_pages() -> list[Path]:
    book = Path(__file__).resolve().parents[2] / "book"
    return [Path(HTML) / f"book/{p.stem}.html" for p in sorted(book.glob("*.ipynb"))]


@pytest.mark.skipif(not HTML, reason="HOPSLITE_BUILT_HTML not set (make test sets it)")
@pytest.mark.parametrize("page", _chapter_pages() if HTML else [], ids=lambda p: p.stem)
def test_sentences_quote_few_numbers(page):
    dense = dense_sentences(page.read_text(encoding="utf-8"))
    allowed = DENSE_SENTENCES.get(page.stem, 0)
    assert len(dense) <= allowed, (
        f"{page.name}: {len(dense)} sentences with more than {MAX_NUMBERS} numbers "
        f"(allowed {allowed}); move numbers into a table or split: " + " | ".join(dense)
    )
