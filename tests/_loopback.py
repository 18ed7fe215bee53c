"""A loopback HTTP server for the download tests (127.0.0.1, port 0, stopped by close()).

It serves ``files`` (URL path -> bytes) and, when given, the files of ``folder`` (read
at each request, so a test may change them while it runs). It honours ``Range`` unless
``honour_range`` is False (then a full 200 answer), answers 416 for a start past the
end, records every request in ``log`` and breaks the first answer to each path in
``cut`` halfway through (the connection closes). ``answers`` maps a URL path to a
function of the request handler that writes the whole answer itself (a hostile server:
an endless body, a trickle); it returns when the client goes away or ``stop`` is set.
"""

from __future__ import annotations

import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path


class LoopbackServer:
    def __init__(self, folder: Path | None = None):
        self.files: dict[str, bytes] = {}
        self.log: list[tuple[str, str | None]] = []  # (path, Range header)
        self.honour_range = True
        self.cut: set[str] = set()
        self.answers: dict = {}
        self.stop = threading.Event()
        owner = self

        def body_of(path: str) -> bytes | None:
            if path in owner.files:
                return owner.files[path]
            file = None if folder is None else folder / path.lstrip("/")
            return file.read_bytes() if file is not None and file.is_file() else None

        class Handler(BaseHTTPRequestHandler):
            server_stop = owner.stop  # set by close(): hostile answers end

            def log_message(self, *args):  # keep pytest output clean
                pass

            def do_GET(self):
                rng = self.headers.get("Range")
                owner.log.append((self.path, rng))
                if self.path in owner.answers:
                    try:
                        owner.answers[self.path](self)
                    except OSError:  # the client hung up
                        pass
                    self.close_connection = True
                    return
                body = body_of(self.path)
                if body is None:
                    self.send_error(404, "Not Found")
                    return
                start = 0
                if rng and owner.honour_range and rng.startswith("bytes="):
                    start = int(rng[6:].split("-")[0])
                    if start >= len(body):
                        self.send_response(416)
                        self.send_header("Content-Range", f"bytes */{len(body)}")
                        self.send_header("Content-Length", "0")
                        self.end_headers()
                        return
                    self.send_response(206)
                    self.send_header("Content-Range", f"bytes {start}-{len(body) - 1}/{len(body)}")
                else:
                    self.send_response(200)
                self.send_header("Content-Length", str(len(body) - start))
                self.end_headers()
                if self.path in owner.cut:  # the connection breaks halfway through
                    owner.cut.discard(self.path)
                    self.wfile.write(body[start : start + (len(body) - start) // 2])
                    self.wfile.flush()
                    self.close_connection = True
                    return
                self.wfile.write(body[start:])

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(
            target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )
        self.thread.start()

    def url(self, path: str = "/") -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}{path}"

    def requests(self, path: str) -> list[str | None]:
        """The Range headers of the requests for ``path`` (without its leading /)."""
        return [rng for p, rng in self.log if p == "/" + path]

    def close(self):
        self.stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()


def endless(handler, chunk: bytes = b"\0" * 65536) -> None:
    """A 200 answer with no Content-Length whose body never ends."""
    handler.send_response(200)
    handler.end_headers()
    while not handler.server_stop.is_set():
        handler.wfile.write(chunk)


def trickle(handler, length: int = 10**6, every: float = 0.05) -> None:
    """A 200 answer announcing ``length`` bytes that sends one byte every ``every`` s."""
    handler.send_response(200)
    handler.send_header("Content-Length", str(length))
    handler.end_headers()
    while not handler.server_stop.wait(every):
        handler.wfile.write(b"x")
        handler.wfile.flush()
