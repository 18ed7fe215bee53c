"""tools/browser.py: one headless chromium over the DevTools pipe (tiny local pages)."""

import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
from browser import Browser, BrowserError  # noqa: E402

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="chromium not installed (apt-get install chromium)"
)
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

PAGE = """<!DOCTYPE html><html><head><style>
body { margin: 0; background: rgb(0, 0, 255); }
@media (max-width: 450px) { body { background: rgb(255, 0, 0); } }
</style><script>
// A stand-in for MathJax: its startup promise settles 400 ms after the page has loaded.
window.MathJax = {startup: {promise: new Promise(function (done) {
  window.addEventListener("load", function () {
    setTimeout(function () { document.body.dataset.typeset = "yes"; done(); }, 400);
  });
})}};
</script></head><body><h1>Title</h1></body></html>"""


@pytest.fixture(scope="module")
def browser():
    with Browser(CHROMIUM, FLAGS, timeout=30) as running:
        yield running


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    path = tmp_path_factory.mktemp("pages") / "page.html"
    path.write_text(PAGE, encoding="utf-8")
    return path.as_uri()


def test_open_waits_for_the_typesetting_and_the_viewport_is_the_asked_size(browser, page):
    assert browser.version.startswith(("Chrome/", "HeadlessChrome/"))
    for width, colour in (
        (1280, "rgb(0, 0, 255)"),
        (400, "rgb(255, 0, 0)"),
    ):  # 400 < headless's 500 px
        with browser.tab(width, 700) as tab:
            tab.open(page)
            assert tab.evaluate("document.body.dataset.typeset") == "yes"
            assert tab.evaluate("[window.innerWidth, window.innerHeight]") == [width, 700]
            assert tab.evaluate("getComputedStyle(document.body).backgroundColor") == colour
            png = tab.screenshot()
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        assert (int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")) == (
            width,
            700,
        )


def test_tabs_share_no_storage(browser, page):
    with browser.tab(800, 600) as tab:
        tab.open(page)
        tab.evaluate('localStorage.setItem("theme", "dark")')
        assert tab.evaluate('localStorage.getItem("theme")') == "dark"
    with browser.tab(800, 600) as tab:
        tab.open(page)
        assert tab.evaluate('localStorage.getItem("theme")') is None


def test_errors_are_reported(browser, page, tmp_path):
    with browser.tab(800, 600) as tab:
        with pytest.raises(BrowserError, match="JavaScript error: TypeError"):
            tab.evaluate("null.x")
        with pytest.raises(BrowserError, match="cannot open"):
            tab.open("http://127.0.0.1:9/nothing-listens-here")
        assert tab.evaluate("1 + 1") == 2  # the tab still works
    with pytest.raises(ValueError, match="width must be a positive number of pixels"):
        with browser.tab(0, 600):
            pass


def test_a_script_that_never_settles_times_out(browser):
    with browser.tab(800, 600) as tab:
        with pytest.raises(BrowserError, match="no answer from chromium within 2 s"):
            tab.evaluate("new Promise(function () {})", timeout=2)
    with browser.tab(800, 600) as tab:  # the browser still works
        assert tab.evaluate("Promise.resolve(3)") == 3
    with pytest.raises(ValueError, match="timeout must be positive"):
        Browser(CHROMIUM, FLAGS, timeout=0)


def test_a_missing_browser_is_an_error(tmp_path):
    with pytest.raises(OSError):
        Browser(str(tmp_path / "no-chromium"), FLAGS)
