"""The published cache (hopslite.data.mirror): publish a filled cache, fetch it on a miss.

A loopback HTTP server (tests/_loopback.py; stopped by the fixture) serves
the published folder, honours Range and can cut an answer short; file:// addresses are
read by urllib directly. The cache holds a tiny fake world folder and small .npy
files: nothing is rendered and no CNN runs.
"""

from __future__ import annotations

import json
import socket
import tarfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from _loopback import LoopbackServer

from hopslite.__main__ import main as cli
from hopslite.data import descriptor_cache, download, mirror
from hopslite.data.mirror import MirrorWarning
from hopslite.data.world import render as world  # the module that renders and caches a world

WORLD = "worlds/tiny-2-s0-0123456789ab"
NPY = "descriptors/fake-00112233445566778899aabbccddeeff00112233.npy"
ARRAY = np.arange(24, dtype=np.float32).reshape(6, 4) / 7


def _jpeg(rng, shape=(12, 16, 3)) -> bytes:
    import cv2

    _, data = cv2.imencode(".jpg", rng.integers(0, 256, shape, dtype=np.uint8))
    return data.tobytes()


def _fill(cache: Path) -> None:
    """A cache with one descriptor entry, one world folder, and what publish must skip."""
    (cache / "descriptors").mkdir(parents=True)
    np.save(cache / NPY, ARRAY)
    rng = np.random.default_rng(0)
    folder = cache / WORLD
    for condition in ("sunny", "night"):
        (folder / condition).mkdir(parents=True)
        for i in range(2):
            (folder / condition / f"{i:05d}.jpg").write_bytes(_jpeg(rng))
    (folder / "dataset.json").write_text(
        json.dumps(
            {
                "name": folder.name,
                "kind": "sequence",
                "conditions": ["sunny", "night"],
                "tolerance": 0,
            }
        )
    )
    # skipped: temporaries of killed writers, a partial download, a lock-like file, an
    # unreadable .npy, a render still running (no dataset.json)
    (cache / "descriptors" / ".fake-1.npy.tmp-99999-host-abcdefgh.npy").write_bytes(b"half")
    (folder / "sunny" / ".00000.jpg.tmp-99999-host-abcdefgh.jpg").write_bytes(b"half")
    (cache / "descriptors" / "fake-2.npy.part").write_bytes(b"part")
    (cache / "descriptors" / "fake-3.lock").write_bytes(b"")
    (cache / "descriptors" / "broken.npy").write_bytes(b"not an array")
    (cache / "worlds" / "half-2-s0-aaaaaaaaaaaa" / "sunny").mkdir(parents=True)
    (cache / "worlds" / ".urban-2-s0-bbbbbbbbbbbb.tmp-99999-host-abcdefgh").mkdir()


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.fixture
def filled(tmp_path, monkeypatch):
    """(filled cache, its published folder); the process then uses an empty cache."""
    source, published, empty = tmp_path / "source", tmp_path / "published", tmp_path / "cold"
    _fill(source)
    mirror.publish(published, cache=source)
    monkeypatch.setenv("HOPSLITE_CACHE", str(empty))
    monkeypatch.setattr(mirror, "_manifests", {})  # every test fetches its own manifest
    return source, published


@pytest.fixture
def server(filled):
    srv = LoopbackServer(filled[1])
    yield srv
    srv.close()


def _use(monkeypatch, url: str) -> Path:
    monkeypatch.setenv("HOPSLITE_CACHE_URL", url)
    return mirror.cache_dir()


# ------------------------------------------------------------------------ publish


def test_publish_lists_complete_entries_only(filled):
    source, published = filled
    manifest = json.loads((published / "manifest.json").read_text())
    assert manifest["format"] == 1
    assert sorted(manifest["entries"]) == [NPY, WORLD]
    npy, folder = manifest["entries"][NPY], manifest["entries"][WORLD]
    assert npy == {
        "file": NPY,
        "kind": "npy",
        "size": (source / NPY).stat().st_size,
        "sha256": download.sha256_file(source / NPY),
    }
    assert folder["file"] == WORLD + ".tar" and folder["kind"] == "folder"
    assert folder["size"] == (published / folder["file"]).stat().st_size
    assert sorted(_files(published)) == sorted(
        ["manifest.json", NPY, WORLD + ".tar"]
    )  # no temporaries
    with tarfile.open(published / folder["file"]) as tar:
        members = tar.getmembers()
    assert [m.name for m in members] == [
        "dataset.json",
        "night",
        "night/00000.jpg",
        "night/00001.jpg",
        "sunny",
        "sunny/00000.jpg",
        "sunny/00001.jpg",
    ]
    assert {m.mtime for m in members} == {0} and not any(m.issym() or m.islnk() for m in members)


def test_publish_is_deterministic(filled, tmp_path):
    import os

    source, published = filled
    for path in source.rglob("*"):
        os.utime(path, (1_000_000, 1_000_000))  # other modification times, same bytes
    again = tmp_path / "again"
    mirror.publish(again, cache=source)
    assert _files(again) == _files(published)


def test_publish_refuses_a_destination_inside_the_cache_and_an_empty_cache(filled, tmp_path):
    source, _ = filled
    with pytest.raises(ValueError, match="outside the cache"):
        mirror.publish(source / "pub", cache=source)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no complete entry"):
        mirror.publish(tmp_path / "pub", cache=tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="no cache folder"):
        mirror.publish(tmp_path / "pub", cache=tmp_path / "missing")


# -------------------------------------------------------------------------- fetch


@pytest.mark.parametrize("scheme", ["http", "file"])
def test_publish_then_fetch_gives_byte_identical_entries(filled, server, monkeypatch, scheme):
    source, published = filled
    cold = _use(monkeypatch, server.url() if scheme == "http" else published.as_uri())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert mirror.fetch_entry(cold / NPY, "npy")
        assert mirror.fetch_entry(cold / WORLD, "folder")
        assert not mirror.fetch_entry(cold / "descriptors" / "absent.npy", "npy")  # not listed
    assert (cold / NPY).read_bytes() == (source / NPY).read_bytes()
    want = {k: v for k, v in _files(source / WORLD).items() if ".tmp-" not in k}
    assert _files(cold / WORLD) == want
    assert sorted(_files(cold)) == sorted(
        [NPY] + [f"{WORLD}/{k}" for k in want]
    )  # no download left over
    if scheme == "http":
        assert server.requests("manifest.json") == [None]  # once per process


def test_no_address_or_an_entry_outside_the_cache_fetches_nothing(
    filled, server, monkeypatch, tmp_path
):
    cold = mirror.cache_dir()
    assert not mirror.fetch_entry(cold / NPY, "npy")  # HOPSLITE_CACHE_URL unset
    _use(monkeypatch, server.url())
    assert not mirror.fetch_entry(tmp_path / "elsewhere" / NPY, "npy")
    assert server.log == []
    with pytest.raises(ValueError, match="kind"):
        mirror.fetch_entry(cold / NPY, "zip")


class _CountingExtractor:
    """A cacheable extractor (name and config) whose calls are counted."""

    name = "fake"
    config = {"fake": 1}

    def __init__(self):
        self.calls = 0

    def __call__(self, images):
        self.calls += 1
        return np.stack([im.reshape(-1)[:4] for im in images]).astype(np.float32)


def _images(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (3, 4, 5), dtype=np.uint8)


@pytest.fixture
def described(tmp_path, monkeypatch):
    """A published cache holding the descriptors of _images(0); then an empty cache."""
    source = tmp_path / "described"
    monkeypatch.setenv("HOPSLITE_CACHE", str(source))
    expected = descriptor_cache.describe(_images(0), _CountingExtractor(), cache=True)
    mirror.publish(tmp_path / "pub-described", cache=source)
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cold-described"))
    monkeypatch.setattr(mirror, "_manifests", {})
    srv = LoopbackServer(tmp_path / "pub-described")
    yield srv, expected, tmp_path / "pub-described"
    srv.close()


def test_describe_reads_the_mirror_instead_of_computing(described, monkeypatch):
    srv, expected, _ = described
    _use(monkeypatch, srv.url())
    extractor = _CountingExtractor()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = descriptor_cache.describe(_images(0), extractor, cache=True)
    assert extractor.calls == 0 and np.array_equal(got, expected)
    # not in the mirror: computed
    other = descriptor_cache.describe(_images(1), extractor, cache=True)
    assert extractor.calls == 1 and np.array_equal(other, _CountingExtractor()(_images(1)))


def test_a_checksum_mismatch_warns_and_computes_locally(described, monkeypatch):
    srv, expected, root = described
    entry = next(iter(json.loads((root / "manifest.json").read_text())["entries"].values()))
    data = bytearray((root / entry["file"]).read_bytes())
    data[-1] ^= 0xFF  # same size, another SHA-256
    (root / entry["file"]).write_bytes(bytes(data))
    _use(monkeypatch, srv.url())
    extractor = _CountingExtractor()
    with pytest.warns(
        MirrorWarning, match=r"cannot fetch the cache entry descriptors/fake-.*does not match"
    ):
        got = descriptor_cache.describe(_images(0), extractor, cache=True)
    assert extractor.calls == 1 and np.array_equal(got, expected)


def test_a_server_that_is_down_gives_one_warning_and_local_compute(described, monkeypatch):
    _, expected, _ = described
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    _use(monkeypatch, f"http://127.0.0.1:{port}/cache/")
    extractor = _CountingExtractor()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = descriptor_cache.describe(_images(0), extractor, cache=True)
        descriptor_cache.describe(_images(1), extractor, cache=True)
    mirror_warnings = [str(w.message) for w in caught if issubclass(w.category, MirrorWarning)]
    assert (
        len(mirror_warnings) == 1
        and "refused" in mirror_warnings[0]
        and str(port) in mirror_warnings[0]
    )
    assert "Check HOPSLITE_CACHE_URL" in mirror_warnings[0] and "--from" not in mirror_warnings[0]
    assert extractor.calls == 2 and np.array_equal(got, expected)


def test_render_world_reads_a_published_world_instead_of_rendering(tmp_path, monkeypatch):
    source = tmp_path / "worlds-source"
    monkeypatch.setenv("HOPSLITE_CACHE", str(source))

    def fake_render(target, preset, n_places, seed, key):  # a tiny stand-in for the renderer
        with world.atomic_dir(target) as tmp:
            (tmp / "spring").mkdir()
            (tmp / "spring" / "00000.jpg").write_bytes(_jpeg(np.random.default_rng(2)))
            (tmp / "dataset.json").write_text(
                json.dumps(
                    {
                        "name": target.name,
                        "kind": "sequence",
                        "conditions": ["spring"],
                        "tolerance": 0,
                    }
                )
            )

    monkeypatch.setattr(world, "_render_world_into", fake_render)
    rendered = world.render_world("railway", 1, seed=3)
    srv = LoopbackServer(tmp_path / "pub-worlds")
    try:
        mirror.publish(tmp_path / "pub-worlds", cache=source)
        monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "worlds-cold"))
        monkeypatch.setattr(mirror, "_manifests", {})
        _use(monkeypatch, srv.url())

        def no_render(*args):
            raise AssertionError("rendered although the mirror has the world")

        monkeypatch.setattr(world, "_render_world_into", no_render)
        fetched = world.render_world("railway", 1, seed=3)
        assert fetched.path.name == rendered.path.name and fetched.path != rendered.path
        assert _files(fetched.path) == _files(rendered.path)
        with pytest.raises(
            AssertionError, match="rendered although"
        ):  # another seed: not published
            world.render_world("railway", 1, seed=4)
    finally:
        srv.close()


def test_an_interrupted_download_resumes_with_a_range_request(filled, server, monkeypatch):
    source, _ = filled
    cold = _use(monkeypatch, server.url())
    server.cut.add("/" + WORLD + ".tar")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert mirror.fetch_entry(cold / WORLD, "folder")
    size = json.loads((filled[1] / "manifest.json").read_text())["entries"][WORLD]["size"]
    assert server.requests(WORLD + ".tar") == [None, f"bytes={size // 2}-"]
    assert _files(cold / WORLD) == {
        k: v for k, v in _files(source / WORLD).items() if ".tmp-" not in k
    }


def test_a_part_left_by_an_earlier_session_is_resumed(filled, server, monkeypatch):
    import hashlib

    source, published = filled
    cold = _use(monkeypatch, server.url())
    staged = cold / mirror.STAGING / (hashlib.sha256(NPY.encode()).hexdigest()[:32] + ".npy.part")
    staged.parent.mkdir(parents=True)
    staged.write_bytes((published / NPY).read_bytes()[:100])
    assert mirror.fetch_entry(cold / NPY, "npy")
    assert server.requests(NPY) == ["bytes=100-"]
    assert (cold / NPY).read_bytes() == (source / NPY).read_bytes()


def _rewrite_manifest(published: Path, change) -> None:
    doc = json.loads((published / "manifest.json").read_text())
    change(doc["entries"])
    (published / "manifest.json").write_text(json.dumps(doc))


@pytest.mark.parametrize(
    "change, why",
    [
        (lambda e: e.__setitem__("../evil.npy", e[NPY]), "not a relative path inside the cache"),
        (lambda e: e.__setitem__("/tmp/evil.npy", e[NPY]), "not a relative path inside the cache"),
        (
            lambda e: e[NPY].__setitem__("file", "../../etc/passwd"),
            "no 'file' that is a relative path",
        ),
        (lambda e: e[NPY].__setitem__("file", "/etc/passwd"), "no 'file' that is a relative path"),
        (lambda e: e[NPY].__setitem__("sha256", "00"), "not 64 hex digits"),
        (lambda e: e[NPY].__setitem__("size", -1), "not a byte count"),
        (lambda e: e[NPY].__setitem__("kind", "zip"), "kind 'zip'"),
    ],
)
def test_a_manifest_with_unsafe_or_malformed_entries_is_rejected(
    filled, server, monkeypatch, change, why
):
    _rewrite_manifest(filled[1], change)
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match="cannot be used.*" + why):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    assert not mirror.fetch_entry(cold / WORLD, "folder")  # the whole manifest: no second warning
    assert server.requests(NPY) == [] and not (cold / NPY).exists()


def test_a_missing_manifest_or_another_format_is_one_warning(filled, server, monkeypatch):
    (filled[1] / "manifest.json").write_text(json.dumps({"format": 2, "entries": {}}))
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match="not a format-1 manifest"):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    monkeypatch.setattr(mirror, "_manifests", {})
    (filled[1] / "manifest.json").unlink()
    with pytest.warns(MirrorWarning, match="HTTP 404"):
        assert not mirror.fetch_entry(cold / NPY, "npy")


def _publish_tar(published: Path, build) -> None:
    """Replace the world's tar by ``build(tarfile)``'s and update its size and SHA-256."""
    path = published / (WORLD + ".tar")
    with tarfile.open(path, "w") as tar:
        build(tar)
    _rewrite_manifest(
        published,
        lambda e: e[WORLD].update(size=path.stat().st_size, sha256=download.sha256_file(path)),
    )


def _add(tar, name, data=b"x", **kw):
    import io

    info = tarfile.TarInfo(name)
    for k, v in kw.items():
        setattr(info, k, v)
    info.size = 0 if kw else len(data)
    tar.addfile(info, None if kw else io.BytesIO(data))


@pytest.mark.parametrize(
    "build, why",
    [
        (
            lambda t: (
                _add(t, "dataset.json"),
                _add(t, "sunny", type=tarfile.SYMTYPE, linkname="/etc"),
            ),
            "a link",
        ),
        (lambda t: (_add(t, "dataset.json"), _add(t, "../outside.jpg")), "absolute or outside"),
        (lambda t: _add(t, "/abs.jpg"), "absolute or outside"),
        (lambda t: _add(t, "sunny/00000.jpg"), "no dataset.json"),
    ],
)
def test_a_hostile_or_incomplete_archive_is_refused(
    filled, server, monkeypatch, tmp_path, build, why
):
    _publish_tar(filled[1], build)
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match=f"cannot fetch the cache entry {WORLD}.*{why}"):
        assert not mirror.fetch_entry(cold / WORLD, "folder")
    assert not (cold / WORLD).exists() and not (cold / "outside.jpg").exists()
    assert not list((cold / mirror.STAGING).iterdir())  # the refused download is not kept


def test_a_corrupt_archive_is_refused(filled, server, monkeypatch):
    path = filled[1] / (WORLD + ".tar")
    path.write_bytes(b"\x00" * 10 + b"not a tar" * 100)
    _rewrite_manifest(
        filled[1],
        lambda e: e[WORLD].update(size=path.stat().st_size, sha256=download.sha256_file(path)),
    )
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match="cannot be read as an uncompressed tar"):
        assert not mirror.fetch_entry(cold / WORLD, "folder")
    assert not (cold / WORLD).exists()


# ------------------------------------------------------------------- command line


def test_publish_cache_command(filled, tmp_path, capsys):
    source, published = filled
    assert cli(["publish-cache", str(tmp_path / "cli"), "--cache", str(source)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("published 2 entries (0.0 MB) to ") and "HOPSLITE_CACHE_URL" in out
    assert _files(tmp_path / "cli") == _files(published)
    (tmp_path / "empty").mkdir()
    for argv, why in [
        (["--cache", str(tmp_path / "missing")], "no cache folder"),
        (["--cache", str(tmp_path / "empty")], "no complete entry"),
        (["--cache", str(source), "--max-mb", "0.001"], "over --max-mb 0.001"),
    ]:
        assert cli(["publish-cache", str(tmp_path / "cli2"), *argv]) == 2
        err = capsys.readouterr().err
        assert err.startswith("python -m hopslite publish-cache: error: ") and why in err
        assert err.count("\n") == 1


def test_a_fetched_world_and_its_descriptors_are_the_published_ones(tmp_path, monkeypatch):
    """The book's path: a procedural dataset (generator key in dataset.json) fetched by
    the render's lock helper, then hl.dataset_descriptors keyed by its key and files."""
    import cv2

    from hopslite.data.corpus import dataset_descriptors
    from hopslite.data.datasets import Dataset

    source = tmp_path / "book-source"
    monkeypatch.setenv("HOPSLITE_CACHE", str(source))
    folder = source / WORLD
    rng = np.random.default_rng(1)
    for condition in ("sunny", "night"):
        (folder / condition).mkdir(parents=True)
        for i in range(3):
            ok, jpg = cv2.imencode(".jpg", rng.integers(0, 256, (16, 24, 3), dtype=np.uint8))
            (folder / condition / f"{i:05d}.jpg").write_bytes(jpg.tobytes())
    (folder / "dataset.json").write_text(
        json.dumps(
            {
                "name": folder.name,
                "kind": "sequence",
                "conditions": ["sunny", "night"],
                "tolerance": 0,
                "generator": {"module": "test", "key": "0123456789ab" * 4},
            }
        )
    )
    expected = dataset_descriptors(Dataset(folder), "patchnorm")
    mirror.publish(tmp_path / "book-pub", cache=source)
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "book-cold"))
    monkeypatch.setattr(mirror, "_manifests", {})
    cold = _use(monkeypatch, (tmp_path / "book-pub").as_uri())

    def compute(*args, **kwargs):
        raise AssertionError("computed although the mirror has it")

    monkeypatch.setattr(descriptor_cache, "_call", compute)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fetched = world._render_once(cold / WORLD, compute)
        got = dataset_descriptors(fetched, "patchnorm")
    assert fetched.path == (cold / WORLD).resolve()
    assert sorted(got) == sorted(expected) and all(
        np.array_equal(got[c], expected[c]) for c in expected
    )


def test_a_fetched_entry_is_read_back_like_any_entry_and_recomputed_when_wrong(
    described, monkeypatch
):
    """A published .npy with a valid checksum but the wrong row count is a miss."""
    from hopslite.data.cache import CacheWarning

    srv, expected, root = described
    rel, entry = next(iter(json.loads((root / "manifest.json").read_text())["entries"].items()))
    np.save(root / entry["file"], np.ones((2, 4), np.float32))
    _rewrite_manifest(
        root,
        lambda e: e[rel].update(
            size=(root / entry["file"]).stat().st_size,
            sha256=download.sha256_file(root / entry["file"]),
        ),
    )
    _use(monkeypatch, srv.url())
    extractor = _CountingExtractor()
    with pytest.warns(CacheWarning, match="has 2 rows, not 3"):
        got = descriptor_cache.describe(_images(0), extractor, cache=True)
    assert extractor.calls == 1 and np.array_equal(got, expected)
    assert srv.requests(entry["file"]) == [None]  # fetched once, then computed


# ------------------------------------------------------------- hostile mirrors


def _mirror_warnings(caught) -> list[str]:
    return [str(w.message) for w in caught if issubclass(w.category, MirrorWarning)]


def test_an_endless_body_is_cut_off_at_the_manifest_size(filled, server, monkeypatch):
    """A 200 with no Content-Length that never ends: nothing past the listed size is kept."""
    from _loopback import endless

    cold = _use(monkeypatch, server.url())
    size = json.loads((filled[1] / "manifest.json").read_text())["entries"][NPY]["size"]
    server.answers["/" + NPY] = endless
    with pytest.warns(MirrorWarning, match=f"more than the {size} bytes expected"):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    assert not (cold / NPY).exists() and not list((cold / mirror.STAGING).iterdir())


def test_an_endless_manifest_is_cut_off_at_its_cap(filled, server, monkeypatch, tmp_path):
    from _loopback import endless

    monkeypatch.setattr(mirror, "MANIFEST_MAX_BYTES", 100_000)
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(mirror.tempfile, "tempdir", None)  # TMPDIR is read again
    server.answers["/manifest.json"] = endless
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match="cannot be used.*more than the 100000 bytes"):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    assert list((tmp_path / "tmp").iterdir()) == []


def test_a_trickling_mirror_is_released_at_its_deadline_with_the_lock(filled, server, monkeypatch):
    """One byte every 50 ms never trips the read timeout; the entry's deadline ends it:
    one MirrorWarning, the entry computed locally, its lock free, the mirror not asked
    again in the process."""
    import fcntl

    from _loopback import trickle

    from hopslite.data.cache import _lock_file, entry_lock

    monkeypatch.setattr(mirror, "ENTRY_DEADLINE_S", 0.5)
    monkeypatch.setattr(mirror, "MIN_BYTES_PER_S", 10**12)
    cold = _use(monkeypatch, server.url())
    size = json.loads((filled[1] / "manifest.json").read_text())["entries"][NPY]["size"]
    server.answers["/" + NPY] = lambda h: trickle(h, length=size)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with entry_lock(cold / NPY):
            assert not mirror.fetch_entry(cold / NPY, "npy")
        assert not mirror.fetch_entry(cold / WORLD, "folder")  # given up: no second wait
    (message,) = _mirror_warnings(caught)
    assert (
        "did not finish within its deadline" in message
        and "every entry in this session" in message
    )
    assert server.requests(WORLD + ".tar") == [] and not (cold / NPY).exists()
    with open(_lock_file(cold / NPY), "a") as handle:  # the lock is free again
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_a_malformed_address_is_one_warning_not_an_error_per_miss(filled, monkeypatch):
    cold = _use(monkeypatch, "http://[::1")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert not mirror.fetch_entry(cold / NPY, "npy")
        assert not mirror.fetch_entry(cold / WORLD, "folder")
    (message,) = _mirror_warnings(caught)
    assert "not a valid address" in message
    for bad, why in [
        ("ftp://example.org/c", "scheme is 'ftp'"),
        ("http:///c", "names no host"),
        ("http://h:99999/c", "not a valid address"),
    ]:
        monkeypatch.setattr(mirror, "_manifests", {})
        _use(monkeypatch, bad)
        with pytest.warns(MirrorWarning, match=why):
            assert not mirror.fetch_entry(cold / NPY, "npy")


def _republish(published: Path, rel: str, data: bytes) -> None:
    """Replace an entry's published file by ``data`` and update its size and SHA-256."""
    import hashlib

    entry = json.loads((published / "manifest.json").read_text())["entries"][rel]
    (published / entry["file"]).write_bytes(data)
    _rewrite_manifest(
        published, lambda e: e[rel].update(size=len(data), sha256=hashlib.sha256(data).hexdigest())
    )


def _tar_bytes(build, mode="w") -> bytes:
    import io

    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode=mode) as tar:
        build(tar)
    return buffer.getvalue()


def _world_members(tar, meta=None, image=None, extra=()):
    rng = np.random.default_rng(3)
    meta = meta or {
        "name": Path(WORLD).name,
        "kind": "sequence",
        "conditions": ["sunny"],
        "tolerance": 0,
    }
    _add(tar, "dataset.json", json.dumps(meta).encode())
    _add(tar, "sunny/00000.jpg", _jpeg(rng) if image is None else image)
    for member in extra:
        member(tar)


def _zip_bytes() -> bytes:
    import io
    import zipfile

    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as z:
        z.writestr("dataset.json", "{}")
        link = zipfile.ZipInfo("sunny")
        link.external_attr = 0o120777 << 16  # a symbolic link member
        z.writestr(link, "/etc")
    return buffer.getvalue()


@pytest.mark.parametrize(
    "data, why",
    [
        (lambda: _tar_bytes(_world_members, "w:gz"), "compressed or a zip"),
        (lambda: _tar_bytes(_world_members, "w:bz2"), "compressed or a zip"),
        (_zip_bytes, "compressed or a zip"),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(
                    t, extra=[lambda t: _add(t, "fifo", type=tarfile.FIFOTYPE)]
                )
            ),
            "not a regular file or folder",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(
                    t,
                    extra=[
                        lambda t: _add(
                            t, "sunny/00001.jpg", type=tarfile.LNKTYPE, linkname="sunny/00000.jpg"
                        )
                    ],
                )
            ),
            "a link",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(t, extra=[lambda t: _add(t, "sunny/00000.jpg")])
            ),
            "appears twice",
        ),
        (
            lambda: _tar_bytes(lambda t: _world_members(t, meta={"name": "x"})),
            "not a valid dataset",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(
                    t,
                    meta={
                        "name": "other",
                        "kind": "sequence",
                        "conditions": ["sunny"],
                        "tolerance": 0,
                    },
                )
            ),
            "names 'other'",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(
                    t,
                    meta={
                        "name": Path(WORLD).name,
                        "kind": "sequence",
                        "conditions": ["sunny"],
                        "tolerance": 0,
                        "generator": {"key": "ffffffffffff"},
                    },
                )
            ),
            "generator key",
        ),
        (
            lambda: _tar_bytes(lambda t: _world_members(t, image=b"\xff\xd8 not a jpeg \xff\xd9")),
            "does not decode.*00000.jpg",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(t, image=_jpeg(np.random.default_rng(0))[:-40])
            ),
            "not a complete JPEG",
        ),
        (
            lambda: _tar_bytes(
                lambda t: _world_members(
                    t,
                    meta={
                        "name": Path(WORLD).name,
                        "kind": "sequence",
                        "conditions": ["sunny"],
                        "tolerance": 0,
                        "image_size": [160, 120],
                    },
                )
            ),
            "says 160 x 120",
        ),
    ],
)
def test_only_a_valid_world_in_the_published_format_is_placed(
    filled, server, monkeypatch, data, why
):
    """Checksums match the manifest in every case: the format and the content refuse it."""
    _republish(filled[1], WORLD, data())
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match=f"cannot fetch the cache entry {WORLD}.*{why}"):
        assert not mirror.fetch_entry(cold / WORLD, "folder")
    assert not (cold / WORLD).exists() and not list((cold / mirror.STAGING).iterdir())
    assert not any(
        p.name.startswith(".") for p in (cold / "worlds").iterdir()
    )  # no temporary left


def test_a_valid_hand_built_world_is_placed(filled, server, monkeypatch):
    """The checks above refuse what is wrong, not everything: the same tar, valid."""
    _republish(filled[1], WORLD, _tar_bytes(_world_members))
    cold = _use(monkeypatch, server.url())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert mirror.fetch_entry(cold / WORLD, "folder")
    assert sorted(_files(cold / WORLD)) == ["dataset.json", "sunny/00000.jpg"]


def test_an_entry_that_is_not_a_npy_or_too_large_is_refused(filled, server, monkeypatch):
    _republish(filled[1], NPY, b"PK\x03\x04 a zip, not an array")
    cold = _use(monkeypatch, server.url())
    with pytest.warns(MirrorWarning, match="not a .npy array"):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    monkeypatch.setattr(mirror, "MAX_ENTRY_BYTES", 10)
    with pytest.warns(MirrorWarning, match="more than the 10 the mirror fetches"):
        assert not mirror.fetch_entry(cold / NPY, "npy")
    assert not (cold / NPY).exists() and server.requests(NPY) == [None]


def test_two_describers_missing_one_published_entry_download_it_once(described, monkeypatch):
    """The entry lock covers the download: the second waits, then reads the first's copy."""
    import threading
    import time

    srv, expected, root = described
    entry = next(iter(json.loads((root / "manifest.json").read_text())["entries"].values()))
    body = (root / entry["file"]).read_bytes()

    def slow(handler):
        time.sleep(0.3)
        handler.send_response(200)
        handler.send_header("Content-Length", str(len(body)))
        handler.end_headers()
        handler.wfile.write(body)

    srv.answers["/" + entry["file"]] = slow
    _use(monkeypatch, srv.url())
    extractor, results = _CountingExtractor(), []
    threads = [
        threading.Thread(
            target=lambda: results.append(
                descriptor_cache.describe(_images(0), extractor, cache=True)
            )
        )
        for _ in range(2)
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert (
        extractor.calls == 0
        and len(results) == 2
        and all(np.array_equal(r, expected) for r in results)
    )
    assert srv.requests(entry["file"]) == [None]


def test_a_download_killed_mid_entry_is_finished_by_the_next_process(filled, server, monkeypatch):
    """kill -9 while the mirror trickles: the lock dies with the process, and the next
    fetch places the whole, verified entry."""
    import os
    import signal
    import subprocess
    import sys
    import threading

    cold = _use(monkeypatch, server.url())
    body = (filled[1] / NPY).read_bytes()
    started = threading.Event()

    def stall(handler):
        handler.send_response(200)
        handler.send_header("Content-Length", str(len(body)))
        handler.end_headers()
        handler.wfile.write(body[:50])
        handler.wfile.flush()
        started.set()
        handler.server_stop.wait(30)

    server.answers["/" + NPY] = stall
    code = f"from hopslite.data import mirror; mirror.fetch_entry({str(cold / NPY)!r}, 'npy')"
    child = subprocess.Popen([sys.executable, "-c", code], env={**os.environ})
    try:
        assert started.wait(60), "the child never reached the mirror"
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(30)
    del server.answers["/" + NPY]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert mirror.fetch_entry(cold / NPY, "npy")
    assert (cold / NPY).read_bytes() == body
    assert [p.name for p in (cold / mirror.STAGING).iterdir()] == []


def test_any_manifest_bytes_give_a_miss_never_an_exception(tmp_path, monkeypatch):
    """hypothesis: whatever manifest.json holds (JSON of any shape, or any bytes), a miss
    returns False with at most one MirrorWarning and raises nothing."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    leaves = (
        st.none()
        | st.booleans()
        | st.integers()
        | st.floats(allow_nan=False)
        | st.text(max_size=8)
    )
    docs = st.recursive(
        leaves,
        lambda inner: (
            st.lists(inner, max_size=3)
            | st.dictionaries(
                st.sampled_from(["format", "entries", NPY, "file", "size", "sha256", "kind", "x"]),
                inner,
                max_size=4,
            )
        ),
        max_leaves=12,
    )
    shaped = st.builds(
        lambda e: {"format": 1, "entries": {NPY: e}},
        st.dictionaries(
            st.sampled_from(["file", "size", "sha256", "kind"]),
            leaves | st.just(NPY) | st.just("npy"),
            max_size=4,
        ),
    )
    base = tmp_path / "pub"
    base.mkdir()
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cold"))
    monkeypatch.setenv("HOPSLITE_CACHE_URL", base.as_uri())

    @settings(
        max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
    )
    @given(
        st.one_of(
            docs.map(lambda d: json.dumps(d).encode()),
            shaped.map(lambda d: json.dumps(d).encode()),
            st.binary(max_size=64),
        )
    )
    def check(data):
        (base / "manifest.json").write_bytes(data)
        monkeypatch.setattr(mirror, "_manifests", {})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            assert mirror.fetch_entry(mirror.cache_dir() / NPY, "npy") is False
        assert len(_mirror_warnings(caught)) <= 1

    check()
