"""Fault injection for data_scripts downloads and extraction.

A loopback HTTP server (127.0.0.1, port 0, stopped by the fixture; a stalled answer
waits at most a few seconds) misbehaves on purpose: a body cut short of its
Content-Length, a 206 from the wrong offset, 416 for a ``.part`` longer than the file,
a stall, a reset connection, wrong bytes. Hostile archives try to write outside the
target. In every case no final file is promoted and the error is one line.
"""

from __future__ import annotations

import hashlib
import io
import socket
import struct
import sys
import tarfile
import threading
import zipfile
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np
import pytest

_REPO = str(Path(__file__).resolve().parents[1])
if _REPO not in sys.path:
    sys.path.insert(0, _REPO)

from data_scripts import _download as dl  # noqa: E402

DATA = np.random.default_rng(7).integers(0, 256, 1_000_000, dtype=np.uint8).tobytes()
SHA = hashlib.sha256(DATA).hexdigest()


class _FaultyServer:
    """``/<behaviour>`` answers with ``DATA`` misbehaving as named."""

    def __init__(self):
        self.log: list[tuple[str, str | None]] = []
        self.release = threading.Event()
        owner = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args):
                pass

            def _head(self, status, length, content_range=None):
                self.send_response(status)
                self.send_header("Content-Length", str(length))
                if content_range:
                    self.send_header("Content-Range", content_range)
                self.end_headers()

            def do_GET(self):  # noqa: C901 - one branch per fault
                rng = self.headers.get("Range")
                owner.log.append((self.path, rng))
                start = int(rng[6:].split("-")[0]) if rng else 0
                kind = self.path.strip("/")
                n = len(DATA)
                if kind == "truncated":  # announces 1,000,000 bytes, sends half, closes cleanly
                    self._head(200, n)
                    self.wfile.write(DATA[: n // 2])
                    self.close_connection = True
                elif kind == "resume-truncated":  # a correct 206 cut short
                    self._head(206, n - start, f"bytes {start}-{n - 1}/{n}")
                    self.wfile.write(DATA[start : start + 1000])
                    self.close_connection = True
                elif kind == "wrong-offset":  # 206 from byte 0 whatever was asked
                    if rng:
                        self._head(206, n - 10, f"bytes 10-{n - 1}/{n}")
                        self.wfile.write(DATA[10:])
                    else:
                        self._head(200, n)
                        self.wfile.write(DATA)
                elif kind == "range-416":  # honours Range, 416 beyond the end
                    if start >= n:
                        self._head(416, 0, f"bytes */{n}")
                    elif rng:
                        self._head(206, n - start, f"bytes {start}-{n - 1}/{n}")
                        self.wfile.write(DATA[start:])
                    else:
                        self._head(200, n)
                        self.wfile.write(DATA)
                elif kind == "stall":  # sends a little, then nothing (bounded wait)
                    self._head(200, n)
                    self.wfile.write(DATA[:1000])
                    self.wfile.flush()
                    owner.release.wait(5)
                elif kind == "reset":  # sends a little, then a TCP reset
                    self._head(200, n)
                    self.wfile.write(DATA[:1000])
                    self.wfile.flush()
                    self.connection.setsockopt(
                        socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0)
                    )
                    self.connection.close()
                elif kind == "endless":  # 200, no Content-Length, a body that never ends
                    self.send_response(200)
                    self.end_headers()
                    while not owner.release.is_set():
                        try:
                            self.wfile.write(DATA[:65536])
                        except OSError:
                            break
                    self.close_connection = True
                elif kind == "trickle":  # announces the file, sends a byte every 50 ms
                    self._head(200, n)
                    while not owner.release.wait(0.05):
                        try:
                            self.wfile.write(DATA[:1])
                            self.wfile.flush()
                        except OSError:
                            break
                elif kind == "to-ftp":  # a redirect away from HTTP
                    self.send_response(302)
                    self.send_header("Location", "ftp://127.0.0.1:9/file")
                    self.send_header("Content-Length", "0")
                    self.end_headers()
                elif kind == "garbage":  # not HTTP at all
                    self.wfile.write(b"SSH-2.0-OpenSSH\r\n\r\n")
                    self.close_connection = True
                elif kind == "wrong-bytes":
                    self._head(200, n)
                    self.wfile.write(DATA[:-1] + bytes([DATA[-1] ^ 1]))
                elif kind == "too-long":  # more bytes than announced (HTTP/1.0 close)
                    self._head(206, n - start, f"bytes {start}-{n - 1}/{n - 5}")
                    self.wfile.write(DATA[start:])
                else:
                    self.send_error(404)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def url(self, kind: str) -> str:
        return f"http://127.0.0.1:{self.httpd.server_address[1]}/{kind}"

    def close(self):
        self.release.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(10)


@pytest.fixture
def server():
    s = _FaultyServer()
    yield s
    s.close()


def _listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_body_shorter_than_content_length_is_never_promoted(server, tmp_path):
    dest = tmp_path / "f.bin"
    with pytest.raises(dl.NetworkError, match=r"closed after 500000 of 1000000 bytes"):
        dl.download(server.url("truncated"), dest, progress=False)
    # nothing final, no checksum recorded: the next run resumes from the .part
    assert _listing(tmp_path) == ["f.bin.part"]
    assert (tmp_path / "f.bin.part").read_bytes() == DATA[:500_000]


def test_truncated_resume_keeps_the_part_for_the_next_run(server, tmp_path):
    part = tmp_path / "f.bin.part"
    part.write_bytes(DATA[:300_000])
    with pytest.raises(dl.NetworkError, match="closed after 301000 of 1000000"):
        dl.download(server.url("resume-truncated"), tmp_path / "f.bin", progress=False)
    assert _listing(tmp_path) == ["f.bin.part"] and part.read_bytes() == DATA[:301_000]


def test_206_from_the_wrong_offset_restarts_from_zero(server, tmp_path):
    (tmp_path / "f.bin.part").write_bytes(DATA[:400_000])
    dest = dl.download(server.url("wrong-offset"), tmp_path / "f.bin", progress=False)
    assert dest.read_bytes() == DATA
    assert server.log == [("/wrong-offset", "bytes=400000-"), ("/wrong-offset", None)]
    assert (tmp_path / "f.bin.sha256").read_text().split()[0] == SHA


def test_416_with_a_part_longer_than_the_file_restarts_from_zero(server, tmp_path):
    (tmp_path / "f.bin.part").write_bytes(DATA + b"junk after the end")
    dest = dl.download(server.url("range-416"), tmp_path / "f.bin", progress=False)
    assert dest.read_bytes() == DATA
    assert server.log == [("/range-416", f"bytes={len(DATA) + 18}-"), ("/range-416", None)]


def test_416_with_a_complete_part_is_verified_not_refetched(server, tmp_path):
    (tmp_path / "f.bin.part").write_bytes(DATA)
    dest = dl.download(server.url("range-416"), tmp_path / "f.bin", sha256=SHA, progress=False)
    assert dest.read_bytes() == DATA and len(server.log) == 1


def test_stall_times_out_and_keeps_the_part(server, tmp_path):
    with pytest.raises(dl.NetworkError, match="timed out.*1000 bytes kept in f.bin.part"):
        dl.download(server.url("stall"), tmp_path / "f.bin", progress=False, timeout=2)
    assert _listing(tmp_path) == ["f.bin.part"]


def test_reset_connection_is_a_network_error(server, tmp_path):
    with pytest.raises(dl.NetworkError) as exc:
        dl.download(server.url("reset"), tmp_path / "f.bin", progress=False)
    assert "\n" not in str(exc.value)
    assert "f.bin" not in _listing(tmp_path)


def test_wrong_bytes_are_removed(server, tmp_path):
    with pytest.raises(dl.ChecksumError, match="does not match"):
        dl.download(server.url("wrong-bytes"), tmp_path / "f.bin", sha256=SHA, progress=False)
    assert _listing(tmp_path) == []


def test_more_bytes_than_announced_are_removed(server, tmp_path):
    with pytest.raises(dl.ChecksumError, match="announced 999995"):
        dl.download(server.url("too-long"), tmp_path / "f.bin", progress=False)
    assert _listing(tmp_path) == []


def test_an_endless_body_is_cut_off_at_the_expected_size(server, tmp_path):
    with pytest.raises(dl.ChecksumError, match="more than the 200000 bytes expected"):
        dl.download(server.url("endless"), tmp_path / "f.bin", size=200_000, progress=False)
    with pytest.raises(dl.ChecksumError, match="more than the 100000 bytes expected"):
        dl.download(server.url("endless"), tmp_path / "g.bin", max_bytes=100_000, progress=False)
    assert _listing(tmp_path) == []


def test_an_answer_announcing_more_than_the_size_is_refused_unread(server, tmp_path):
    with pytest.raises(dl.ChecksumError, match="more than the 1000 bytes expected"):
        dl.download(server.url("range-416"), tmp_path / "f.bin", size=1000, progress=False)
    assert _listing(tmp_path) == []


def test_a_trickle_ends_at_the_deadline_and_keeps_the_part(server, tmp_path):
    """A byte every 50 ms never trips a 10 s read timeout; the 0.4 s deadline ends it."""
    with pytest.raises(
        dl.NetworkError, match=r"did not finish within its deadline of 0.4 s.*kept in f.bin.part"
    ):
        dl.download(
            server.url("trickle"), tmp_path / "f.bin", progress=False, timeout=10, deadline=0.4
        )
    assert _listing(tmp_path) == ["f.bin.part"]
    assert 0 < (tmp_path / "f.bin.part").stat().st_size < 1000


def test_a_redirect_away_from_http_is_refused(server, tmp_path):
    with pytest.raises(dl.DownloadError, match="redirect to 'ftp://127.0.0.1:9/file' refused"):
        dl.download(server.url("to-ftp"), tmp_path / "f.bin", progress=False)
    assert _listing(tmp_path) == []


def test_an_answer_that_is_not_http_is_a_network_error(server, tmp_path):
    with pytest.raises(dl.NetworkError, match="cannot download") as exc:
        dl.download(server.url("garbage"), tmp_path / "f.bin", progress=False)
    assert "\n" not in str(exc.value)
    with pytest.raises(dl.NetworkError, match="not a valid address"):
        dl.download("http://[::1/x", tmp_path / "f.bin", progress=False)


# ------------------------------------------------------------------ hostile archives


def _tar(members: list[tarfile.TarInfo], path: Path) -> Path:
    with tarfile.open(path, "w") as tf:
        for info in members:
            data = b"x" * info.size if info.isfile() else None
            tf.addfile(info, io.BytesIO(data) if data is not None else None)
    return path


def _file(name: str) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.size = 1
    return info


def _link(name: str, target: str, kind=tarfile.SYMTYPE) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type = kind
    info.linkname = target
    return info


def _device(name: str) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type = tarfile.CHRTYPE
    info.devmajor, info.devminor = 1, 3
    return info


@pytest.mark.parametrize(
    "members, why",
    [
        ([_file("ok.txt"), _file("/etc/abs.txt")], "absolute or outside"),
        ([_file("a/../../up.txt")], "absolute or outside"),
        ([_link("ln", "/etc/passwd")], "refusing member 'ln'"),
        ([_link("ln", "../../outside")], "refusing member 'ln'"),
        ([_link("hard", "/etc/passwd", tarfile.LNKTYPE)], "refusing member 'hard'"),
        ([_device("null")], "a device file"),
    ],
)
def test_hostile_tar_members_are_refused_with_one_line(tmp_path, members, why, capsys):
    archive = _tar(members, tmp_path / "evil.tar")
    dest = tmp_path / "work" / "out"
    with pytest.raises(dl.DataScriptError, match=why):
        dl.extract(archive, dest)
    assert not dest.exists() and _listing(dest.parent) == []  # nothing extracted, no temporary
    assert dl.run_cli(lambda argv: dl.extract(archive, dest) and 0) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("name", ["/abs.txt", "../up.txt", "a/../../up.txt"])
def test_hostile_zip_members_are_refused(tmp_path, name):
    archive = tmp_path / "evil.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("ok.txt", b"ok")
        zf.writestr(zipfile.ZipInfo(name), b"x")
    with pytest.raises(dl.DataScriptError, match="absolute or outside"):
        dl.extract(archive, tmp_path / "out")
    assert _listing(tmp_path) == ["evil.zip"]


def test_a_zip_symlink_member_is_refused_not_written_as_a_file(tmp_path):
    archive = tmp_path / "link.zip"
    with zipfile.ZipFile(archive, "w") as zf:
        zf.writestr("ok.txt", b"ok")
        link = zipfile.ZipInfo("inside")
        link.external_attr = 0o120777 << 16
        zf.writestr(link, "ok.txt")
    with pytest.raises(dl.DataScriptError, match="'inside': a symbolic link"):
        dl.extract(archive, tmp_path / "out")
    assert _listing(tmp_path) == ["link.zip"]


def test_corrupt_archive_is_one_line_error(tmp_path):
    archive = tmp_path / "bad.tar"
    good = io.BytesIO()
    with tarfile.open(fileobj=good, mode="w") as tf:
        info = _file("a.txt")
        info.size = 5000
        tf.addfile(info, io.BytesIO(b"y" * 5000))
    archive.write_bytes(good.getvalue()[:3000])  # header intact, data cut
    with pytest.raises(dl.DataScriptError, match="cannot extract"):
        dl.extract(archive, tmp_path / "out")
    assert _listing(tmp_path) == ["bad.tar"]
