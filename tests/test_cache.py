import subprocess
import sys
import time

import numpy as np
import pytest

from hopslite.data.cache import (
    atomic_dir,
    atomic_path,
    cache_dir,
    content_key,
    entry_lock,
    save_npy_atomic,
)


def test_cache_dir_follows_env(tmp_path, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "c"))
    assert cache_dir("descriptors") == tmp_path / "c" / "descriptors"
    assert (tmp_path / "c" / "descriptors").is_dir()


def test_content_key_is_stable_and_sensitive():
    a = np.arange(6, dtype=np.float32).reshape(2, 3)
    assert content_key({"x": 1, "y": 2}, a) == content_key({"y": 2, "x": 1}, a.copy())
    assert content_key(a) != content_key(a.reshape(3, 2))  # shape matters
    assert content_key(a) != content_key(a.astype(np.float64))  # dtype matters
    assert content_key(b"ab", "c") != content_key(b"a", "bc")
    assert len(content_key("x")) == 64


def test_atomic_path_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.npy"
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"partial")
            raise RuntimeError("interrupted")
    assert not target.exists() and list(tmp_path.iterdir()) == []


def test_save_npy_atomic_round_trip(tmp_path):
    a = np.arange(5.0)
    path = save_npy_atomic(tmp_path / "sub" / "a.npy", a)
    np.testing.assert_array_equal(np.load(path), a)
    assert [p.name for p in path.parent.iterdir()] == ["a.npy"]


def test_atomic_dir_renames_on_success_and_cleans_on_failure(tmp_path):
    with atomic_dir(tmp_path / "d") as tmp:
        (tmp / "f").write_text("ok")
    assert (tmp_path / "d" / "f").read_text() == "ok"
    with pytest.raises(ValueError):
        with atomic_dir(tmp_path / "e") as tmp:
            (tmp / "f").write_text("half")
            raise ValueError
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]


# A process that takes the lock of `entry`, says so, waits to be told to release it
# (at most 30 s), then writes the entry half a second later, still holding the lock.
_HOLDER = """
import sys, time
from pathlib import Path
from hopslite.data.cache import entry_lock
entry, ready, release = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
with entry_lock(entry):
    ready.write_text("locked")
    deadline = time.monotonic() + 30
    while not release.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)
    entry.write_text("written by the holder")
"""


def test_entry_lock_makes_another_process_wait_for_the_entry(tmp_path):
    entry, other, ready, release = (tmp_path / n for n in ("entry", "other", "ready", "release"))
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(entry), str(ready), str(release)]
    )
    try:
        deadline = time.monotonic() + 60
        while not ready.exists():
            assert time.monotonic() < deadline and holder.poll() is None, (
                "the holder never took the lock"
            )
            time.sleep(0.02)
        start = time.monotonic()
        with entry_lock(
            other
        ):  # another entry is not blocked (else it would wait the holder's 30 s)
            assert time.monotonic() - start < 20
        release.write_text("go")
        with entry_lock(entry):  # the same entry: waits until the holder has written it
            assert entry.read_text() == "written by the holder"
    finally:
        assert holder.wait(timeout=60) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "entry",
        "ready",
        "release",
    ]  # no lock file here


def test_entry_lock_is_released_after_an_exception(tmp_path):
    import threading

    with pytest.raises(KeyError):
        with entry_lock(tmp_path / "e"):
            raise KeyError("failed")
    relocked = []

    def again():
        with entry_lock(tmp_path / "e"):
            relocked.append(True)

    thread = threading.Thread(target=again, daemon=True)
    thread.start()
    thread.join(timeout=20)
    assert relocked == [True], "the lock was still held after the exception"
