"""One headless chromium for many pages, driven over the DevTools protocol.

The browser checks of the built book (``tests/html``) load about 45 pages. Starting
chromium for each of them (``chromium --headless --dump-dom URL``) spends most of the
time starting the browser and waiting out its virtual-time budget. :class:`Browser`
starts chromium once, with ``--remote-debugging-pipe`` (the protocol's JSON messages,
each ended by a NUL byte, on the child's file descriptors 3 and 4: no network port and
no websocket library), and opens every page in a tab of its own browser context (no
cookies or local storage shared between two pages), at the viewport size asked for.

    with Browser("/usr/bin/chromium", ["--headless", "--no-sandbox"]) as browser:
        with browser.tab(400, 900) as tab:
            tab.open(Path("page.html").as_uri())   # returns once MathJax has typeset
            html = tab.evaluate("document.documentElement.outerHTML")
            png = tab.screenshot()

Errors (chromium gone, a protocol error, a JavaScript exception, a timeout) raise
:class:`BrowserError` with what chromium printed last.
"""

from __future__ import annotations

import base64
import contextlib
import fcntl
import json
import os
import select
import subprocess
import tempfile
import time
from collections.abc import Iterator

__all__ = ["Browser", "BrowserError", "Tab", "READY"]

#: JavaScript promise that settles once the page has loaded and MathJax (when the page
#: has it) has typeset, plus ``settle`` milliseconds for the layout that follows.
READY = """new Promise(function (done) {
  function ready() {
    var typeset = (window.MathJax && MathJax.startup && MathJax.startup.promise) || Promise.resolve();
    typeset.then(function () {}, function () {}).then(function () { setTimeout(done, %d); });
  }
  if (document.readyState === "complete") ready(); else window.addEventListener("load", ready);
})"""


class BrowserError(RuntimeError):
    """Chromium or the protocol failed; the message says what and ends with chromium's output."""


class Browser:
    """A chromium process and its DevTools pipe (use as a context manager, or call close()).

    Parameters
    ----------
    executable : str
        The chromium binary.
    flags : sequence of str
        Command-line flags (``--headless`` and the sandbox/network flags of the caller).
    timeout : float
        Seconds any one protocol command, page load or script may take.
    """

    def __init__(self, executable: str, flags=(), timeout: float = 60.0):
        if timeout <= 0:
            raise ValueError(f"timeout must be positive seconds; got {timeout!r}")
        self.timeout = float(timeout)
        self._profile = tempfile.TemporaryDirectory(prefix="hops-chromium-")
        self._log = tempfile.TemporaryFile()
        to_child, self._out = os.pipe()
        self._in, from_child = os.pipe()
        # Copies above 10, so that placing them on 3 and 4 in the child cannot clobber one another.
        high = [fcntl.fcntl(fd, fcntl.F_DUPFD, 10) for fd in (to_child, from_child)]
        for fd in (to_child, from_child):
            os.close(fd)

        def wire():  # in the child, before exec: the pipe ends on the descriptors chromium reads
            os.dup2(high[0], 3)
            os.dup2(high[1], 4)

        self._proc = None
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict] = []
        try:
            self._proc = subprocess.Popen(
                [
                    executable,
                    *flags,
                    "--remote-debugging-pipe",
                    f"--user-data-dir={self._profile.name}",
                    "about:blank",
                ],
                stdin=subprocess.DEVNULL,
                stdout=self._log,
                stderr=self._log,
                close_fds=False,
                preexec_fn=wire,
            )
            for fd in high:  # the child's copies only
                os.close(fd)
            high = []
            self.version = self.send("Browser.getVersion")["product"]
        except BaseException:
            for fd in high:
                os.close(fd)
            self.close()
            raise

    # -- the pipe -----------------------------------------------------------------------
    def _output(self) -> str:
        self._log.seek(0)
        return self._log.read()[-2000:].decode("utf-8", "replace")

    def _fail(self, what: str) -> BrowserError:
        return BrowserError(f"{what}; chromium printed: {self._output() or '(nothing)'}")

    def _read_message(self, deadline: float, waited: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise self._fail(f"no answer from chromium within {waited:g} s")
            ready, _, _ = select.select([self._in], [], [], left)
            if ready:
                chunk = os.read(self._in, 1 << 20)
                if not chunk:
                    raise self._fail(
                        f"chromium closed its DevTools pipe (exit code {self._proc.poll()})"
                    )
                self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def send(
        self,
        method: str,
        params: dict | None = None,
        session: str | None = None,
        timeout: float | None = None,
    ) -> dict:
        """Send one protocol command and return its result (events meanwhile are kept)."""
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        data = json.dumps(message).encode() + b"\0"
        try:
            while data:
                data = data[os.write(self._out, data) :]
        except OSError as exc:
            raise self._fail(f"cannot send {method} to chromium ({exc})") from None
        waited = timeout or self.timeout
        deadline = time.monotonic() + waited
        while True:
            reply = self._read_message(deadline, waited)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise BrowserError(
                        f"{method}: {reply['error'].get('message')} {reply['error'].get('data', '')}"
                    )
                return reply.get("result", {})
            if "method" in reply:
                self._events.append(reply)

    def wait_event(
        self, method: str, session: str | None = None, timeout: float | None = None
    ) -> dict:
        """Wait for (and consume) the first event ``method`` of ``session``; return its params."""
        waited = timeout or self.timeout
        deadline = time.monotonic() + waited
        while True:
            for i, event in enumerate(self._events):
                if event["method"] == method and event.get("sessionId") == session:
                    del self._events[i]
                    return event.get("params", {})
            message = self._read_message(deadline, waited)
            if "method" in message:
                self._events.append(message)

    # -- tabs ---------------------------------------------------------------------------
    @contextlib.contextmanager
    def tab(self, width: int, height: int) -> Iterator[Tab]:
        """A new tab in a browser context of its own, with a ``width`` x ``height`` viewport."""
        for name, value in (("width", width), ("height", height)):
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive number of pixels; got {value!r}")
        context = self.send("Target.createBrowserContext")["browserContextId"]
        try:
            target = self.send(
                "Target.createTarget", {"url": "about:blank", "browserContextId": context}
            )["targetId"]
            session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
                "sessionId"
            ]
            tab = Tab(self, session, width, height)
            yield tab
        finally:
            self.send("Target.disposeBrowserContext", {"browserContextId": context})
            self._events = [e for e in self._events if e.get("sessionId") is None]

    def close(self) -> None:
        """End chromium (politely, then killed after 10 s) and remove its profile."""
        if self._proc is not None and self._proc.poll() is None:
            with contextlib.suppress(BrowserError, OSError):
                self.send("Browser.close", timeout=10)
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        for fd in (self._in, self._out):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._log.close()
        self._profile.cleanup()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class Tab:
    """One page of a :class:`Browser` (made by :meth:`Browser.tab`)."""

    def __init__(self, browser: Browser, session: str, width: int, height: int):
        self.browser, self.session, self.width, self.height = browser, session, width, height
        self.send("Page.enable")
        self.send("Runtime.enable")
        # The viewport itself (window.innerWidth, media queries), also below the 500 px
        # under which headless chromium will not make its window.
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
        )
        self.send("Emulation.setScrollbarsHidden", {"hidden": True})

    def send(self, method: str, params: dict | None = None, timeout: float | None = None) -> dict:
        return self.browser.send(method, params, session=self.session, timeout=timeout)

    def open(self, url: str, settle_ms: int = 300) -> None:
        """Load ``url`` and return once it has loaded, MathJax has typeset, and ``settle_ms`` passed."""
        reply = self.send("Page.navigate", {"url": url})
        if reply.get("errorText"):
            raise BrowserError(f"cannot open {url}: {reply['errorText']}")
        self.browser.wait_event("Page.loadEventFired", self.session)
        self.evaluate(READY % int(settle_ms))

    def evaluate(self, expression: str, timeout: float | None = None):
        """The value of a JavaScript expression (a promise is awaited); errors raise BrowserError.

        ``timeout``: seconds to wait for it (default: the browser's timeout).
        """
        reply = self.send(
            "Runtime.evaluate",
            {"expression": expression, "awaitPromise": True, "returnByValue": True},
            timeout=timeout,
        )
        if "exceptionDetails" in reply:
            details = reply["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text")
            raise BrowserError(f"JavaScript error: {text}")
        return reply["result"].get("value")

    def screenshot(self) -> bytes:
        """PNG of the viewport (width x height pixels)."""
        return base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
