import hashlib
import json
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


def test_cached_json_computes_once_and_recomputes_an_unreadable_entry():
    from hopslite.data.cache import cache_dir, cached_json

    calls = []

    def compute():
        calls.append(1)
        return {"pair": (1, 2.5)}

    assert cached_json("results", "k", compute) == {"pair": [1, 2.5]}  # as read back
    assert cached_json("results", "k", compute) == {"pair": [1, 2.5]} and len(calls) == 1
    (cache_dir("results") / "k.json").write_text("{truncated")
    assert cached_json("results", "k", compute) == {"pair": [1, 2.5]} and len(calls) == 2
    # an entry the decoder rejects (another layout) is a miss too, and is replaced
    (cache_dir("results") / "k.json").write_text('{"old": 1}')
    assert cached_json("results", "k", compute, decode=lambda f: f["pair"]) == [1, 2.5]
    assert len(calls) == 3
    assert cached_json("results", "k", compute, decode=lambda f: f["pair"]) == [1, 2.5]
    assert len(calls) == 3


def test_cached_frame_round_trips_values_and_dtypes_exactly():
    import pandas as pd

    from hopslite.data.cache import cached_frame

    frame = pd.DataFrame(
        {
            "dim": np.array([16, 32], dtype=np.int64),
            "recall": [0.1 + 0.2, np.nan],
            "method": ["HOPS", "best single"],
            "projected": [True, False],
        }
    )
    first = cached_frame("results", "f", lambda: frame)
    again = cached_frame("results", "f", lambda: 1 / 0)  # read back: not computed
    for out in (first, again):
        pd.testing.assert_frame_equal(out, frame, check_exact=True)
    with pytest.raises(ValueError, match="default index"):
        cached_frame("results", "g", lambda: frame.set_index("dim"))
    with pytest.raises(ValueError, match="dtypes"):
        cached_frame("results", "h", lambda: frame.assign(when=pd.Timestamp(0)))
    from hopslite.data.cache import cache_dir

    assert not [p for p in cache_dir("results").iterdir() if p.stem in ("g", "h")]  # unwritten


def test_source_key_changes_with_the_source(tmp_path, monkeypatch):
    import types

    from hopslite.data.cache import source_key

    path = tmp_path / "m.py"
    path.write_text("X = 1\n")
    module = types.SimpleNamespace(__name__="m", __file__=str(path))
    before = source_key(module)
    assert source_key(module) == before
    path.write_text("X = 2\n")
    assert source_key(module) != before


def test_content_key_covers_arrays_inside_lists_and_dicts():
    a = np.zeros((100, 100), dtype=np.float32)  # numpy's repr elides most of these values
    b = a.copy()
    b[50, 50] = 1.0
    assert content_key([["x", a]]) != content_key([["x", b]])
    assert content_key({"x": [a]}) != content_key({"x": [b]})
    assert content_key([["x", a]]) == content_key([["x", a.copy()]])
    assert content_key([a, b]) != content_key([b, a])  # order of a sequence matters
    # parts without arrays hash as their sorted JSON, as they always have
    plain = {"b": [1, 2.5], "a": "w"}
    expected = hashlib.sha256(json.dumps(plain, sort_keys=True).encode() + b"\x00").hexdigest()
    assert content_key(plain) == expected
