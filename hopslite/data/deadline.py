"""A total deadline for an HTTP download, on top of urllib's per-read timeout.

A socket timeout bounds each wait for a byte, not a download: a server that sends one
byte every few seconds never trips it. :class:`Watchdog` shuts every socket of one
download when its deadline passes, which wakes the blocked read, and
:func:`watched_opener` builds the urllib opener whose connections register their
sockets with it (and which refuses redirects away from http and https, since urllib
would follow one to ftp://, where no watchdog looks). Used by
:func:`hopslite.data.download.download`.
"""

from __future__ import annotations

import http.client
import socket
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

__all__ = ["Watchdog", "watched_opener"]


class Watchdog:
    """Shuts the sockets of one download when its deadline passes (None: never).

    A per-read timeout does not bound a download: a server that sends one byte every
    few seconds never trips it. The watchdog's timer shuts every socket the download
    opened, which wakes the blocked read; the reader then sees :attr:`expired`.
    """

    def __init__(self, seconds: float | None):
        self.seconds = seconds
        self.end = None if seconds is None else time.monotonic() + seconds
        self.expired = False
        self._sockets: list = []
        self._lock = threading.Lock()
        self._timer = None
        if seconds is not None:
            self._timer = threading.Timer(max(seconds, 0.0), self._expire)
            self._timer.daemon = True
            self._timer.start()

    def remaining(self, timeout: float) -> float:
        """``timeout``, or less when the deadline is nearer (at least 1 ms)."""
        return (
            timeout if self.end is None else max(min(timeout, self.end - time.monotonic()), 1e-3)
        )

    def track(self, sock):
        with self._lock:
            self._sockets.append(sock)
            if self.expired:
                self._shut(sock)
        return sock

    @staticmethod
    def _shut(sock) -> None:
        try:
            sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass  # already closed, or detached into an SSL socket (tracked too)

    def _expire(self) -> None:
        with self._lock:
            self.expired = True
            for sock in self._sockets:
                self._shut(sock)

    def reason(self) -> Exception:
        return Exception(f"the download did not finish within its deadline of {self.seconds:g} s")

    def cancel(self) -> None:
        if self._timer is not None:
            self._timer.cancel()


def watched_opener(watchdog: Watchdog):
    """A urllib opener whose HTTP(S) connections register their sockets with ``watchdog``."""

    def watched(base):
        class Connection(base):
            def __init__(self, *args, **kwargs):
                super().__init__(*args, **kwargs)
                create = self._create_connection
                self._create_connection = lambda *a, **k: watchdog.track(create(*a, **k))

            def connect(self):
                super().connect()
                watchdog.track(self.sock)  # the SSL socket, for HTTPS

        return Connection

    http_connection = watched(http.client.HTTPConnection)

    class HTTPHandler(urllib.request.HTTPHandler):
        def http_open(self, req):
            return self.do_open(http_connection, req)

    handlers = [HTTPHandler]
    if hasattr(http.client, "HTTPSConnection"):  # Python built with ssl
        https_connection = watched(http.client.HTTPSConnection)

        class HTTPSHandler(urllib.request.HTTPSHandler):
            def https_open(self, req):
                return self.do_open(https_connection, req, context=self._context)

        handlers.append(HTTPSHandler)

    class RedirectHandler(urllib.request.HTTPRedirectHandler):
        def redirect_request(self, req, fp, code, msg, headers, newurl):
            # urllib would also follow a redirect to ftp://, which no deadline watches
            if urllib.parse.urlsplit(newurl).scheme not in ("http", "https"):
                why = f"redirect to {newurl!r} refused (not http or https)"
                raise urllib.error.HTTPError(newurl, code, why, headers, fp)
            return super().redirect_request(req, fp, code, msg, headers, newurl)

    return urllib.request.build_opener(*handlers, RedirectHandler)
