import numpy as np
import pytest

from hopslite.data.cache import atomic_dir, atomic_path, cache_dir, content_key, save_npy_atomic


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
