"""Checks of the built HTML book (run by `make test` after the build).

Set HOPSLITE_BUILT_HTML to the build's html folder (make test does); without it these
tests are skipped. The static checks need nothing else; the browser checks need
Debian's chromium (`.ci/run` installs it) and are skipped, saying so, without it. One
chromium serves every browser check (tools/browser.py: each page in a fresh tab and
browser context, at the viewport width of the check).
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO_ROOT / "tools"))
import yaml  # noqa: E402
from stage_book import toc_files  # noqa: E402

HTML = os.environ.get("HOPSLITE_BUILT_HTML")
pytestmark = pytest.mark.skipif(not HTML, reason="HOPSLITE_BUILT_HTML not set (make test sets it)")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
BROWSER_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--allow-file-access-from-files",
]


def _pages() -> list[Path]:
    toc = yaml.safe_load((REPO_ROOT / "_toc.yml").read_text())
    stems = [
        entry.rsplit(".", 1)[0] if entry.endswith((".md", ".ipynb")) else entry
        for entry in toc_files(toc)
    ]
    return [Path(HTML) / f"{stem}.html" for stem in stems]


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images, self.links, self.ids = [], [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "img" and attrs.get("src"):
            self.images.append(attrs["src"])
        if tag == "a" and attrs.get("href"):
            self.links.append(attrs["href"])


def _parse(path: Path) -> _Refs:
    refs = _Refs()
    refs.feed(path.read_text(encoding="utf-8"))
    return refs


@functools.cache
def _ids(path: Path) -> frozenset:
    """The ids of a built page, parsed once (a page links to a few others hundreds of times)."""
    return frozenset(_parse(path).ids)


def _local(base: Path, ref: str) -> tuple[Path, str] | None:
    parsed = urlparse(ref)
    if parsed.scheme or ref.startswith(("//", "mailto:", "javascript:")):
        return None
    target = (base.parent / unquote(parsed.path)).resolve() if parsed.path else base
    return target, parsed.fragment


def test_every_toc_page_was_built():
    missing = [str(p) for p in _pages() if not p.is_file()]
    assert not missing, f"pages of _toc.yml missing from the build: {missing}"


@pytest.mark.parametrize("page", _pages() if HTML else [], ids=lambda p: p.name)
def test_no_broken_image_or_internal_link(page):
    refs = _parse(page)
    broken = []
    for src in refs.images:
        if src.startswith("data:"):
            continue
        local = _local(page, src)
        if local and not local[0].is_file():
            broken.append(f"image {src}")
    for href in refs.links:
        local = _local(page, href)
        if local is None:
            continue
        target, fragment = local
        if not target.exists():
            broken.append(f"link {href}")
        elif fragment and target.suffix == ".html" and fragment not in _ids(target):
            broken.append(f"anchor {href}")
    assert not broken, f"{page.name}: {broken}"


class _Figures(HTMLParser):
    """Plot images outside a <figure>, and figures/tables with and without a number."""

    def __init__(self):
        super().__init__()
        self.depth, self.loose_images, self.numbers = 0, [], []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "figure":
            self.depth += 1
        if tag == "img" and "_images/" in (attrs.get("src") or "") and not self.depth:
            self.loose_images.append(attrs["src"])
        if tag == "span" and "caption-number" in (attrs.get("class") or ""):
            self.numbers.append(None)  # filled by handle_data

    def handle_endtag(self, tag):
        if tag == "figure":
            self.depth -= 1

    def handle_data(self, data):
        if self.numbers and self.numbers[-1] is None:
            self.numbers[-1] = data.strip()


@pytest.mark.parametrize("page", _pages() if HTML else [], ids=lambda p: p.name)
def test_plots_are_numbered_figures(page):
    found = _Figures()
    found.feed(page.read_text(encoding="utf-8"))
    assert not found.loose_images, (
        f"{page.name}: plots outside a numbered figure: {found.loose_images}"
    )
    unnumbered = [
        n
        for n in found.numbers
        if n and n.startswith(("Fig", "Table")) and not re.match(r"^(Fig\.|Table) \d+\.\d+ ?$", n)
    ]
    assert not unnumbered, f"{page.name}: figure/table numbers without the chapter: {unnumbered}"


@pytest.fixture(scope="session")
def browser():
    """One chromium for every browser check (tools/browser.py): each page in a fresh tab."""
    from browser import Browser

    with Browser(CHROMIUM, BROWSER_FLAGS, timeout=120) as running:
        yield running


def _dump_dom(browser, page: Path) -> str:
    """The page's DOM once it has loaded and MathJax has typeset (as ``--dump-dom`` prints it)."""
    with browser.tab(1280, 900) as tab:
        tab.open(page.as_uri())
        return tab.evaluate("document.documentElement.outerHTML")


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
@pytest.mark.parametrize("page", _pages() if HTML else [], ids=lambda p: p.name)
def test_page_loads_in_a_browser_and_equations_render(browser, page):
    dom = _dump_dom(browser, page)
    assert "<h1" in dom, f"{page.name} has no title after loading"
    source = page.read_text(encoding="utf-8")
    if re.search(r'class="math', source):
        assert "mjx-container" in dom, f"{page.name}: equations were not rendered by MathJax"
        assert 'math notranslate nohighlight">\\[' not in dom.replace("\n", "")
    # Exercises show; their solutions are collapsed until the reader opens them.
    solutions = re.findall(r'<div class="([^"]*\bsolution\b[^"]*)"', dom)
    if page in _notebook_pages():
        assert re.search(r'<div class="[^"]*\bexercise\b', dom), f"{page.name} has no exercise"
        assert solutions, f"{page.name} has no solution"
    hidden = [c for c in solutions if "toggle-hidden" in c.split()]
    assert len(hidden) == len(solutions), (
        f"{page.name}: {len(solutions) - len(hidden)} of {len(solutions)} solutions are shown on load"
    )


def _notebook_pages() -> list[Path]:
    return [
        p for p in _pages() if (REPO_ROOT / p.relative_to(HTML)).with_suffix(".ipynb").is_file()
    ]


@pytest.mark.parametrize("page", _notebook_pages() if HTML else [], ids=lambda p: p.name)
def test_chapters_have_launch_and_download_buttons(page):
    config = yaml.safe_load((REPO_ROOT / "_config.yml").read_text())
    repo = config["repository"]["url"].rstrip("/").removeprefix("https://github.com/")
    branch = config["repository"]["branch"]
    source = page.relative_to(HTML).with_suffix(".ipynb").as_posix()
    links = _parse(page).links
    want = {
        "Colab": f"https://colab.research.google.com/github/{repo}/blob/{branch}/{source}",
        "Binder": f"https://mybinder.org/v2/gh/{repo}/{branch}?urlpath=lab/tree/{source}",
    }
    for button, url in want.items():
        assert url in links, f"{page.name}: no {button} button to {url}"
    assert any(link.endswith(f"{Path(source).name}") and "_sources" in link for link in links), (
        f"{page.name}: no .ipynb download button"
    )


# -- Layout at a desktop and a phone width ---------------------------------------------
# Evaluated in the page once MathJax has typeset (Tab.open): measures every display
# equation and every table: content wider than its box is "overflowing"; overflowing
# content that no scrolling box (overflow-x auto/scroll) holds, or a box that reaches
# past the text column, is "clipped" (the reader cannot see all of it).
LAYOUT_SCRIPT = """
(function () {
  function scroller(el) {
    for (var a = el; a && a !== document.body; a = a.parentElement) {
      var s = getComputedStyle(a).overflowX;
      if (s === "auto" || s === "scroll") return a;
    }
    return null;
  }
  function measure(el, content, box, label) {
    if (!el.offsetParent) return null;  /* hidden, e.g. inside a collapsed solution */
    var column = document.querySelector("article.bd-article") || document.querySelector("main") || document.body;
    var right = Math.min(column.getBoundingClientRect().right, document.documentElement.clientWidth) + 1;
    var wide = content.getBoundingClientRect().width > box.clientWidth + 1 || box.scrollWidth > box.clientWidth + 1;
    var holder = scroller(box);
    var clipped = (wide && !holder) || box.getBoundingClientRect().right > right ||
                  (holder && holder.getBoundingClientRect().right > right);
    return {label: label, wide: wide, clipped: clipped,
            cue: !!holder && (holder.offsetHeight - holder.clientHeight >= 4 ||
                              getComputedStyle(holder).backgroundAttachment.indexOf("local") >= 0),
            content: Math.round(content.getBoundingClientRect().width), box: box.clientWidth};
  }
  function captionOf(table, label) {
    var id = table.getAttribute("aria-labelledby");
    var cap = id ? document.getElementById(id) : table.querySelector("caption");
    if (!cap) return null;
    var column = document.querySelector("article.bd-article") || document.querySelector("main") || document.body;
    var right = Math.min(column.getBoundingClientRect().right, document.documentElement.clientWidth) + 1;
    var holder = scroller(cap), r = cap.getBoundingClientRect();
    return {label: label, outside: !table.contains(cap),
            clipped: r.right > right || cap.scrollWidth > cap.clientWidth + 1 ||
                     (holder !== null && r.right > holder.getBoundingClientRect().right + 1)};
  }
  var out = {width: window.innerWidth, equations: [], tables: [], captions: []};
  document.querySelectorAll('mjx-container[display="true"]').forEach(function (el) {
    var m = measure(el, el.firstElementChild || el, el, (el.closest("div.math") || el).id ||
                    el.textContent.slice(0, 40));
    if (m) out.equations.push(m);
  });
  document.querySelectorAll("table").forEach(function (el) {
    var cap = el.querySelector("caption");
    var label = el.id || (cap ? cap.textContent.slice(0, 50) : "table");
    var m = measure(el, el, el.parentElement, label);
    if (m) out.tables.push(m);
    var c = m && captionOf(el, label);
    if (c) out.captions.push(c);
  });
  return out;
})()
"""


_LAYOUTS: dict = {}


def _layout(browser, page: Path, width: int) -> dict:
    """The page's layout report at ``width`` px, measured once per page and width."""
    if (page, width) not in _LAYOUTS:
        _LAYOUTS[page, width] = _measure_layout(browser, page, width)
    return _LAYOUTS[page, width]


def _measure_layout(browser, page: Path, width: int) -> dict:
    # The tab's viewport is `width` px wide (below the 500 px under which headless
    # chromium will not make its window): media queries and layout follow it.
    with browser.tab(width, 900) as tab:
        tab.open(page.as_uri())
        report = tab.evaluate(LAYOUT_SCRIPT)
    assert report["width"] == width, (
        f"the page was laid out {report['width']} px wide, not {width}"
    )
    return report


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
@pytest.mark.parametrize("width", [1280, 400])
@pytest.mark.parametrize("page", _pages() if HTML else [], ids=lambda p: p.name)
def test_no_equation_or_table_is_clipped(browser, page, width):
    layout = _layout(browser, page, width)
    clipped = [("equation", e) for e in layout["equations"] if e["clipped"]]
    clipped += [("table", t) for t in layout["tables"] if t["clipped"]]
    assert not clipped, f"{page.name} at {width} px: clipped {clipped}"
    if width >= 1280:  # on a desktop every equation fits the column without scrolling
        wide = [e for e in layout["equations"] if e["wide"]]
        assert not wide, f"{page.name} at {width} px: equations wider than the column: {wide}"
    # A table that scrolls must show it: a scroll bar, or the book's edge shadows
    # (book/_static/hops.css; headless chromium draws no scroll bars).
    hidden = [t for t in layout["tables"] if t["wide"] and not t["cue"]]
    assert not hidden, f"{page.name} at {width} px: tables scroll with no visible cue: {hidden}"


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
@pytest.mark.parametrize("width", [1280, 400])
@pytest.mark.parametrize("page", _pages() if HTML else [], ids=lambda p: p.name)
def test_table_captions_sit_outside_the_scrolling_box_and_are_whole(browser, page, width):
    """A wide table scrolls; its caption does not (book/_static/hops.js moves it above)."""
    captions = _layout(browser, page, width)["captions"]
    inside = [c["label"] for c in captions if not c["outside"]]
    assert not inside, f"{page.name} at {width} px: captions inside their table: {inside}"
    clipped = [c["label"] for c in captions if c["clipped"]]
    assert not clipped, f"{page.name} at {width} px: captions cut: {clipped}"


SCREENSHOTS = {
    "landing": "book/intro.html",
    "hops": "book/hops.html",
    "retrieval-figures": "book/vpr_retrieval.html#the-similarity-matrix",
    "scaling-equations": "book/scaling.html#equation-eq-scaling-model",
}

# Scrolls to the anchor once MathJax has typeset (a plain #fragment is followed before
# the equations above it have their height), then waits for two frames to be painted.
SCROLL_SCRIPT = """new Promise(function (done) {
  var target = document.getElementById(%s);
  if (target) target.scrollIntoView();
  requestAnimationFrame(function () { requestAnimationFrame(function () { done(!!target); }); });
})"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
@pytest.mark.parametrize("width", [1280, 400])
@pytest.mark.parametrize("name", list(SCREENSHOTS))
def test_screenshots_for_review(browser, name, width):
    """Screenshots to look at after a change of style, in the build's screenshots/ folder."""
    import json

    page, _, fragment = SCREENSHOTS[name].partition("#")
    page = Path(HTML) / page
    if fragment:
        assert f'id="{fragment}"' in page.read_text(encoding="utf-8"), (
            f"{page.name} has no anchor {fragment}"
        )
    folder = Path(HTML).parent / "screenshots"
    folder.mkdir(exist_ok=True)
    target = folder / f"{name}-{width}.png"
    target.unlink(missing_ok=True)
    height = 1000
    with browser.tab(width, height) as tab:
        tab.open(page.as_uri())
        if fragment:
            assert tab.evaluate(SCROLL_SCRIPT % json.dumps(fragment)), (
                f"{page.name}: no element {fragment} to scroll to"
            )
            assert tab.evaluate("window.scrollY") > 0, f"{page.name}: did not scroll to {fragment}"
        target.write_bytes(tab.screenshot())
    header = target.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n", f"no screenshot of {page}"
    assert (int.from_bytes(header[16:20], "big"), int.from_bytes(header[20:24], "big")) == (
        width,
        height,
    )
