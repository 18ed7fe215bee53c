"""Adversarial inputs: no silent wrong answer, a clear error otherwise.

Each test here failed before the fix it guards: extreme magnitudes, unchecked
``dtype=``, negative or wrapped indices, the maps' copy policy, error messages that did
not name the argument, the CLI's arguments, and the descriptor cache's bad entries and
killed writers.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import hopslite as hl
from hopslite.__main__ import main as cli_main
from hopslite.data.cache import (
    CacheWarning,
    atomic_dir,
    load_npy_entry,
    remove_stale_temporaries,
    save_npy_atomic,
)
from hopslite.data.features import describe

ROOT = Path(__file__).resolve().parents[1]


def _data(seed=0, q=6, m=9, d=12):
    rng = np.random.default_rng(seed)
    f = lambda n: rng.standard_normal((n, d)).astype(np.float32)  # noqa: E731
    return f(q), f(m), f(m)


def _cos64(q, r):
    q = np.asarray(q, np.float64)
    r = np.asarray(r, np.float64)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    r = r / np.linalg.norm(r, axis=1, keepdims=True)
    return q @ r.T


# -- magnitudes ---------------------------------------------------------------------


@pytest.mark.parametrize("scale", [1e20, 1e30, 2.0**126, 1e-20, 1e-30])
def test_cosine_of_extreme_magnitudes_is_exact(scale):
    q, a, _ = _data()
    qs, as_ = q * np.float32(scale), a * np.float32(scale)
    with np.errstate(all="raise"):  # no overflow warning either
        sims = hl.cosine_similarity(qs, as_)
        idx, vals = hl.top_k(qs, as_, k=3)
    np.testing.assert_allclose(sims, _cos64(q, a), atol=1e-6)
    np.testing.assert_array_equal(idx, hl.top_k(q, a, k=3)[0])
    np.testing.assert_allclose(vals, hl.top_k(q, a, k=3)[1], atol=1e-6)
    np.testing.assert_allclose(hl.paired_cosine(qs, as_[:6]), np.diag(_cos64(q, a[:6])), atol=1e-6)
    unit = hl.l2_normalize(qs)
    np.testing.assert_allclose(np.linalg.norm(unit, axis=1), 1, atol=1e-6)


def test_float64_inputs_beyond_float32_are_rescaled_before_conversion():
    q, a, _ = _data(1)
    big, tiny = q.astype(np.float64) * 1e300, a.astype(np.float64) * 1e-300
    np.testing.assert_allclose(hl.cosine_similarity(big, tiny), _cos64(q, a), atol=1e-6)
    assert np.array_equal(hl.SingleReference(tiny).rank(big, 3), hl.SingleReference(a).rank(q, 3))
    with pytest.raises(
        ValueError, match=r"reference_sets\[0\] has 9 rows that underflow to zero in float32"
    ):
        hl.HOPS([tiny])
    # without the cosine's scale invariance the overflow is an error naming the argument
    with pytest.raises(
        ValueError, match=r"descriptors holds values up to .*e\+300, beyond the range of float32"
    ):
        hl.project(big, hl.gaussian_projection(12, 4))


def test_maps_rank_extreme_magnitudes_like_ordinary_ones():
    q, a, b = _data(2)
    for s in (np.float32(1e20), np.float32(1e-25)):
        assert np.array_equal(hl.HOPS([a * s, b * s]).rank(q * s, 3), hl.HOPS([a, b]).rank(q, 3))
        assert np.array_equal(hl.Pooling([a * s, b * s]).rank(q, 3), hl.Pooling([a, b]).rank(q, 3))
        assert np.array_equal(
            hl.SingleReference(a * s).rank(q * s, 2), hl.SingleReference(a).rank(q, 2)
        )
        for reduce in ("mean", "median"):
            got = hl.DistanceMatrixAggregation([a * s, b * s], reduce).rank(q * s, 2)
            assert np.array_equal(got, hl.DistanceMatrixAggregation([a, b], reduce).rank(q, 2))


def test_signature_overflow_is_an_error_and_leaves_the_sums_untouched():
    _, a, _ = _data(3)
    big = a / np.abs(a).max() * np.float32(3e38)
    with pytest.raises(ValueError, match=r"reference_sets\[1\] overflows the float32 signatures"):
        hl.HOPS([big, big])
    sig = hl.PlaceSignatures(*a.shape).add(big)
    with pytest.raises(ValueError, match="descriptors overflows"):
        sig.add(big)
    assert sig.n_traverses == 1 and np.array_equal(sig.signatures, big)
    # opposite signs cannot overflow: accepted
    assert np.isfinite(hl.bundle([big, -big])).all()


def test_projection_of_huge_rows_is_exact_or_an_error():
    q, _, _ = _data(4)
    g = hl.gaussian_projection(12, 5, seed=1)
    s = np.float32(2.0**100)
    np.testing.assert_array_equal(hl.project(q * s, g), hl.project(q, g) * s)
    with pytest.raises(ValueError, match="beyond the float32 range"):
        hl.project(q / np.abs(q).max() * np.float32(3e38), g * 100)


# -- dtype, indices, messages --------------------------------------------------------


@pytest.mark.parametrize("dtype", [np.float16, np.complex64, np.int64, "abc", object])
def test_dtype_must_be_float32_or_float64(dtype):
    q, a, _ = _data()
    for fn in (hl.cosine_similarity, hl.top_k, hl.paired_cosine):
        with pytest.raises(TypeError, match="dtype must be np.float32 or np.float64"):
            fn(q, a[:6], dtype=dtype)
    with pytest.raises(TypeError, match="dtype"):
        hl.l2_normalize(q, dtype=dtype)


@pytest.mark.parametrize(
    "bad",
    [[[-1]], [[np.iinfo(np.int64).min]], np.array([[np.iinfo(np.uint64).max]], dtype=np.uint64)],
)
def test_negative_or_wrapping_indices_are_refused(bad):
    with pytest.raises(ValueError, match="ranked_places holds"):
        hl.recall_at_n(bad, [0], n=1, tolerance=1)
    with pytest.raises(ValueError, match="ranked_places holds"):
        hl.match_errors(bad, [0])
    with pytest.raises(ValueError, match="true_places holds"):
        hl.recall_at_n([[0]], np.asarray(bad).ravel(), n=1)


def test_recall_arguments_are_named():
    assert hl.recall_at_n([[0, 1]], [1], n=np.array(2)) == {2: 1.0}
    assert hl.recall_at_n([[0, 1]], [1], n=np.array([1, 2])) == {1: 0.0, 2: 1.0}
    for n in (None, "1", 1.5):
        with pytest.raises(TypeError, match="n must be an integer or a sequence"):
            hl.recall_at_n([[0]], [0], n=n)
    with pytest.raises(ValueError, match="ranked_places could not be read"):
        hl.recall_at_n([[0, 1], [1]], [0, 1], n=1)
    with pytest.raises(ValueError, match="true_places could not be read"):
        hl.recall_at_n([[0], [1]], [[0], [1, 2]], n=1)


@pytest.mark.parametrize(
    "fn",
    [
        lambda s: hl.gaussian_projection(4, 2, seed=s),
        lambda s: hl.random_hypervectors(2, 4, seed=s),
    ],
)
def test_bad_seeds_are_named(fn):
    with pytest.raises(ValueError, match="seed must be a non-negative integer; got -1"):
        fn(-1)
    with pytest.raises(TypeError, match="seed must be a non-negative integer; got 'abc'"):
        fn("abc")
    assert np.array_equal(fn(np.array(3)), fn(3))


def test_bad_block_bytes_are_named():
    q, a, b = _data()
    with pytest.raises(TypeError, match="block_bytes must be an integer"):
        hl.top_k(q, a, block_bytes="x")
    with pytest.raises(ValueError, match="block_bytes must be >= 1"):
        hl.top_k(q, a, block_bytes=0)
    with pytest.raises(TypeError, match="block_bytes"):
        hl.DistanceMatrixAggregation([a, b], block_bytes=1.5)


def test_every_map_copies_its_references():
    q, a, b = _data(5)
    before = {}
    maps = {
        "single": (lambda x, y: hl.SingleReference(x)),
        "hops": (lambda x, y: hl.HOPS([x, y])),
        "pooling": (lambda x, y: hl.Pooling([x, y])),
        "dmat": (lambda x, y: hl.DistanceMatrixAggregation([x, y])),
    }
    for name, make in maps.items():
        x, y = a.copy(), b.copy()
        m = make(x, y)
        before[name] = m.rank(q, 3)
        x[:] = -x  # the caller edits its arrays afterwards
        y[:] = 0
        assert np.array_equal(m.rank(q, 3), before[name]), name
    ref = hl.SingleReference(a).references
    with pytest.raises(ValueError, match="read-only"):
        ref[0, 0] = 1


# -- command line ---------------------------------------------------------------------


def test_cli_refuses_negative_decimals_and_npz(tmp_path, capsys):
    rng = np.random.default_rng(0)
    for c in "ab":
        np.save(tmp_path / f"{c}.npy", rng.standard_normal((10, 4)).astype(np.float32))
    np.savez(tmp_path / "z.npz", x=np.ones((10, 4)))
    files = [str(tmp_path / "a.npy"), str(tmp_path / "b.npy")]
    with pytest.raises(SystemExit) as exc:
        cli_main(["table", "--npy", *files, "--decimals", "-1"])
    assert exc.value.code == 2
    assert "argument --decimals: expected an integer >= 0; got -1" in capsys.readouterr().err
    assert cli_main(["table", "--npy", files[0], str(tmp_path / "z.npz")]) == 2
    err = capsys.readouterr().err
    assert "--npy:" in err and "z.npz is an .npz archive" in err and err.count("\n") == 1


def test_table_decimals_are_checked():
    rng = np.random.default_rng(0)
    sets = {c: rng.standard_normal((10, 4)).astype(np.float32) for c in "abc"}
    table = hl.multi_reference_table(sets, 0)
    with pytest.raises(ValueError, match="decimals must be an integer from 0 to 15; got -1"):
        hl.report.to_markdown(table, -1)
    with pytest.raises(
        ValueError, match="decimals must be an integer from 0 to 15; got 1000000000000"
    ):
        hl.report.to_markdown(table, 10**12)
    with pytest.raises(ValueError, match="decimals"):
        hl.report.to_latex(table, 1.5)


# -- caches ---------------------------------------------------------------------------


class _Counting:
    name = "counting"
    config = {"v": 1}

    def __init__(self):
        self.calls = 0

    def __call__(self, images):
        self.calls += 1
        return np.asarray(images, np.float32).reshape(len(images), -1)[:, :4] + 1.0


def _images():
    return np.random.default_rng(0).integers(0, 256, (3, 4, 4, 3), dtype=np.uint8)


@pytest.mark.parametrize(
    "corrupt", ["empty", "folder", "int8", "nan", "shape", "truncated", "pickle"]
)
def test_bad_cache_entries_are_misses_and_replaced(tmp_path, corrupt):
    ex = _Counting()
    good = describe(_images(), ex, cache=tmp_path)
    (path,) = tmp_path.glob("*.npy")
    path.unlink()
    if corrupt == "empty":
        path.write_bytes(b"")
    elif corrupt == "folder":
        path.mkdir()
        (path / "x").write_text("x")
    elif corrupt == "int8":
        np.save(path, good.astype(np.int8))
    elif corrupt == "nan":
        np.save(path, np.full_like(good, np.nan))
    elif corrupt == "shape":
        np.save(path, good[:2])
    elif corrupt == "truncated":
        np.save(path, good)
        path.write_bytes(path.read_bytes()[:-7])
    else:
        np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.warns(CacheWarning, match=str(path.name)):
        out = describe(_images(), ex, cache=tmp_path)
    assert ex.calls == 2
    np.testing.assert_array_equal(out, good)
    np.testing.assert_array_equal(np.load(path), good)  # atomically replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_load_npy_entry_miss_is_silent(tmp_path, recwarn):
    assert load_npy_entry(tmp_path / "nothing.npy") is None
    assert not recwarn.list


_WRITER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from hopslite.data.cache import atomic_path, atomic_dir
    target = Path(sys.argv[1])
    if sys.argv[2] == "file":
        with atomic_path(target) as tmp:
            with open(tmp, "wb") as f:
                f.write(b"x" * 1_000_000)
                f.flush()
                print("writing", flush=True)
                time.sleep(60)
    else:
        with atomic_dir(target) as tmp:
            (tmp / "half").write_text("x")
            print("writing", flush=True)
            time.sleep(60)
""")


@pytest.mark.parametrize("kind", ["file", "dir"])
def test_killed_writer_leaves_no_entry_and_its_temporary_is_removed(tmp_path, kind):
    target = tmp_path / ("entry.npy" if kind == "file" else "world")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(target), kind],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert proc.stdout.readline().strip() == "writing"
        temps = [p for p in tmp_path.iterdir()]
        assert len(temps) == 1 and temps[0].name.startswith(f".{target.name}.tmp-{proc.pid}-")
        # a live writer's temporary is never touched
        assert remove_stale_temporaries(tmp_path) == [] and temps[0].exists()
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        proc.stdout.close()
    assert not target.exists() and temps[0].exists()
    if kind == "file":
        save_npy_atomic(target, np.ones((2, 2), np.float32))
    else:
        with atomic_dir(target) as tmp:
            (tmp / "done").write_text("ok")
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]


def test_old_temporaries_of_other_writers_are_removed(tmp_path):
    old = tmp_path / ".x.npy.tmp-1-otherhost-abcdefgh.npy"
    legacy = tmp_path / ".y.npy.k2j4h6g8.npy"
    fresh = tmp_path / ".z.npy.tmp-1-otherhost-abcdefgh.npy"
    keep = tmp_path / ".hidden"
    for p in (old, legacy, fresh, keep):
        p.write_bytes(b"x")
    day_ago = os.stat(old).st_mtime - 2 * 24 * 3600
    for p in (old, legacy, keep):
        os.utime(p, (day_ago, day_ago))
    removed = remove_stale_temporaries(tmp_path)
    assert sorted(removed) == sorted([old, legacy])
    assert fresh.exists() and keep.exists()


# -- loaders --------------------------------------------------------------------------


def _png(path: Path, seed=0):
    import cv2

    img = np.random.default_rng(seed).integers(0, 256, (8, 16, 3), dtype=np.uint8)
    assert cv2.imwrite(str(path), img)


def _sequence(root: Path, conditions=("a", "b"), n=3, name="toy") -> Path:
    import json

    folder = root / name
    for c in conditions:
        (folder / c).mkdir(parents=True, exist_ok=True)
        for i in range(n):
            _png(folder / c / f"{i}.png", i)
    (folder / "dataset.json").write_text(
        json.dumps(
            {"name": name, "kind": "sequence", "conditions": list(conditions), "tolerance": 0}
        )
    )
    return folder


@pytest.fixture
def _no_user_roots(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path_factory.mktemp("cache")))
    monkeypatch.delenv("HOPSLITE_DATA", raising=False)


@pytest.mark.parametrize("bad", ["..", ".", "a/..", "..\\x", "x\x00"])
def test_condition_names_that_leave_the_dataset_are_refused(tmp_path, bad, _no_user_roots):
    import json

    folder = _sequence(tmp_path / "data", conditions=("a",))
    _sequence(tmp_path, conditions=("a",), name="data")  # the parent holds images too
    meta = json.loads((folder / "dataset.json").read_text())
    meta["conditions"] = ["a", bad]
    (folder / "dataset.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="plain folder names inside the dataset"):
        hl.load_dataset(folder)


def test_descriptor_names_that_leave_the_dataset_are_refused(tmp_path, _no_user_roots):
    folder = _sequence(tmp_path / "d")
    np.save(tmp_path / "a.npy", np.ones((3, 4), np.float32))  # outside the dataset
    ds = hl.load_dataset(folder)
    for method in ("../..", "..", "x/../../..", "."):
        with pytest.raises(ValueError, match="method must be a plain folder name"):
            ds.descriptors(method, "a")
        with pytest.raises(ValueError, match="method"):
            ds.descriptor_meta(method)
    with pytest.raises(ValueError, match="unknown condition"):
        ds.descriptors("m", "../a")


def test_links_out_of_the_dataset_are_refused_unless_allowed(tmp_path, _no_user_roots):
    folder = _sequence(tmp_path / "d", conditions=("a",))
    outside = _sequence(tmp_path / "elsewhere", conditions=("b",))
    # a condition folder that is a link to another dataset's folder
    os.symlink(outside / "b", folder / "b")
    import json

    (folder / "dataset.json").write_text(
        json.dumps({"name": "toy", "kind": "sequence", "conditions": ["a", "b"], "tolerance": 0})
    )
    with pytest.raises(ValueError, match=r"b resolves to .*outside the dataset folder"):
        hl.load_dataset(folder)
    ds = hl.load_dataset(folder, allow_external_links=True)  # the documented opt-in
    assert ds.images("b").shape == (3, 8, 16, 3)
    # an image that is a link to a file outside
    os.unlink(folder / "b")
    (folder / "b").mkdir()
    for i in range(3):
        _png(folder / "b" / f"{i}.png", i)
    os.unlink(folder / "a" / "2.png")
    os.symlink("/etc/passwd", folder / "a" / "2.png")
    with pytest.raises(ValueError, match=r"2.png resolves to /etc/passwd"):
        hl.load_dataset(folder)
    # links that stay inside the dataset are fine
    os.unlink(folder / "a" / "2.png")
    os.symlink(folder / "b" / "2.png", folder / "a" / "2.png")
    ds = hl.load_dataset(folder)
    np.testing.assert_array_equal(ds.images("a")[2], ds.images("b")[2])
    # a descriptor file that is a link out of the dataset
    (folder / "descriptors" / "m").mkdir(parents=True)
    np.save(tmp_path / "x.npy", np.ones((3, 4), np.float32))
    os.symlink(tmp_path / "x.npy", folder / "descriptors" / "m" / "a.npy")
    with pytest.raises(ValueError, match="outside the dataset folder"):
        ds.descriptors("m", "a")


def test_landmark_label_folder_link_out_of_the_dataset_is_refused(tmp_path, _no_user_roots):
    import json

    folder = tmp_path / "lm"
    (folder / "references" / "1").mkdir(parents=True)
    _png(folder / "references" / "1" / "x.png")
    (tmp_path / "out").mkdir()
    _png(tmp_path / "out" / "y.png")
    os.symlink(tmp_path / "out", folder / "references" / "2")
    (folder / "dataset.json").write_text(
        json.dumps(
            {"name": "lm", "kind": "landmarks", "conditions": ["references"], "tolerance": 0}
        )
    )
    with pytest.raises(ValueError, match="outside the dataset folder"):
        hl.load_dataset(folder)
    assert hl.load_dataset(folder, allow_external_links=True).labels("references").tolist() == [
        1,
        2,
    ]


def _huge_png_header(width: int, height: int) -> bytes:
    import struct
    import zlib

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)

    def chunk(tag, data):
        return (
            struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
        )

    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", ihdr)
        + chunk(b"IDAT", zlib.compress(b"\0" * 64))
        + chunk(b"IEND", b"")
    )


def _huge_jpeg_header(width: int, height: int) -> bytes:
    import struct

    sof = struct.pack(">BHHB", 8, height, width, 3) + b"\x01\x11\x00\x02\x11\x00\x03\x11\x00"
    return (
        b"\xff\xd8"
        + b"\xff\xe0"
        + struct.pack(">H", 16)
        + b"JFIF\0\1\1\0\0\1\0\1\0\0"
        + b"\xff\xc0"
        + struct.pack(">H", len(sof) + 2)
        + sof
        + b"\xff\xd9"
    )


@pytest.mark.parametrize("make", [_huge_png_header, _huge_jpeg_header])
def test_image_headers_are_checked_before_decoding(tmp_path, make, _no_user_roots):
    folder = _sequence(tmp_path / "d")
    (folder / "a" / "1.png").write_bytes(make(50000, 50000))
    ds = hl.load_dataset(folder)
    with pytest.raises(
        ValueError, match=r"1.png: its (PNG|JPEG) header claims 50000 x 50000 pixels"
    ):
        ds.images("a")
    (folder / "a" / "1.png").write_bytes(b"GIF89a" + b"\0" * 100)
    with pytest.raises(ValueError, match=r"1.png: not a PNG or JPEG"):
        ds.images("a")
    assert ds.images("b").shape == (3, 8, 16, 3)


def test_dataset_names_do_not_leave_the_data_roots(tmp_path, _no_user_roots, monkeypatch):
    outside = _sequence(tmp_path, name="outside")
    (outside / "root").mkdir()  # a data root whose parent is a dataset
    (tmp_path / "cwd").mkdir()
    monkeypatch.chdir(tmp_path / "cwd")
    with pytest.raises(ValueError, match="dataset name '..' is not a plain folder name"):
        hl.load_dataset("..", root=outside / "root")


def test_extractor_names_cannot_leave_the_cache_folder(tmp_path):
    ex = _Counting()
    ex.name = "../../escaped"
    describe(_images(), ex, cache=tmp_path / "c")
    assert [p.parent for p in tmp_path.rglob("*.npy")] == [tmp_path / "c"]


# -- arguments checked where they are given ---------------------------------------------


@pytest.mark.parametrize(
    "bad, exc", [(0, ValueError), (-1, ValueError), (1.5, TypeError), ("x", TypeError)]
)
def test_pooling_block_bytes_are_checked_at_construction(bad, exc):
    _, a, b = _data()
    with pytest.raises(exc, match="block_bytes"):
        hl.Pooling([a, b], block_bytes=bad)


def test_bind_and_permute_refuse_what_they_cannot_compute():
    big = np.full(4, 1e30, np.float32)
    with pytest.raises(ValueError, match="bind overflows float32"):
        hl.bind(big, big)
    with pytest.raises(ValueError, match="a holds NaN or inf"):
        hl.bind([np.nan, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="b holds values beyond the float32 range"):
        hl.bind([1.0, 1.0], [1e300, 1.0])
    with pytest.raises(TypeError, match="shifts must be an integer number of positions; got 1.7"):
        hl.permute([1.0, 2.0, 3.0], 1.7)
    with pytest.raises(TypeError, match="shifts"):
        hl.permute([1.0, 2.0, 3.0], True)
    assert np.array_equal(hl.permute([1, 2, 3], np.int64(1)), hl.permute([1, 2, 3], 1))
    assert np.array_equal(hl.bind([2.0, -1.0], [3.0, 4.0]), np.float32([6.0, -4.0]))


def test_identification_seeds_and_signature_overflow_are_checked():
    from hopslite.experiments.identification import dataset_signature, identification_accuracy

    rng = np.random.default_rng(0)
    datasets = {n: {c: rng.standard_normal((6, 4)).astype(np.float32) for c in "xy"} for n in "ab"}
    with pytest.raises(TypeError, match=r"seeds\[0\] must be a non-negative integer; got 1.7"):
        identification_accuracy(datasets, seeds=[1.7])
    with pytest.raises(ValueError, match=r"seeds\[1\]"):
        identification_accuracy(datasets, seeds=[0, -2])
    huge = np.full((3, 2), 3e38, np.float32)
    with pytest.raises(
        ValueError, match=r"descriptor_sets\[0\] overflows the float32 dataset signature"
    ):
        dataset_signature(huge)
    with pytest.raises(ValueError, match="overflows"):  # as bundle does
        hl.bundle([huge[:1], huge[:1]])


def test_cli_decimals_and_max_mb_are_bounded(tmp_path, capsys):
    rng = np.random.default_rng(0)
    for c in "ab":
        np.save(tmp_path / f"{c}.npy", rng.standard_normal((10, 4)).astype(np.float32))
    files = [str(tmp_path / "a.npy"), str(tmp_path / "b.npy")]
    for argv, why in [
        (["table", "--npy", *files, "--decimals", str(10**12)], "from 0 to 15; got 1000000000000"),
        (["publish-cache", str(tmp_path / "p"), "--max-mb", "nan"], "finite number of megabytes"),
        (["publish-cache", str(tmp_path / "p"), "--max-mb", "-1"], "finite number of megabytes"),
    ]:
        with pytest.raises(SystemExit) as exc:
            cli_main(argv)
        err = capsys.readouterr().err
        assert (
            exc.value.code == 2 and why in err and err.count("\n") == 1 and "usage" not in err
        ), err
    assert cli_main(["table", "--npy", *files, "--decimals", "15"]) == 0


def test_publish_cache_into_a_file_or_unwritable_folder_is_one_line(tmp_path, capsys, monkeypatch):
    cache = tmp_path / "cache"
    (cache / "descriptors").mkdir(parents=True)
    np.save(cache / "descriptors" / "x-0.npy", np.ones((2, 3), np.float32))
    (tmp_path / "file").write_text("x")
    for dest, why in [
        (tmp_path / "file", "is a file, not a folder"),
        (tmp_path / "file" / "below", "cannot publish into"),
    ]:
        assert cli_main(["publish-cache", str(dest), "--cache", str(cache)]) == 2
        err = capsys.readouterr().err
        assert err.startswith("python -m hopslite publish-cache: error: ") and why in err
        assert err.count("\n") == 1


def test_non_ascii_digits_in_image_names_are_an_error_naming_the_file(tmp_path, _no_user_roots):
    folder = _sequence(tmp_path / "data", conditions=("a",), n=1)
    _png(folder / "a" / "\u00b2.png", 1)  # superscript two: str.isdigit() but not int()
    with pytest.raises(ValueError, match="\u00b2.png: sequence images must be named <index>"):
        hl.load_dataset(folder)


def test_a_cache_folder_that_is_a_file_is_a_clear_error(tmp_path, monkeypatch):
    from hopslite.data.cache import cache_dir

    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "file"))
    with pytest.raises(OSError, match=r"cannot use the cache folder .*file.*\$HOPSLITE_CACHE"):
        cache_dir("descriptors")


def test_landmark_labels_in_other_digits_are_not_merged_with_ascii_ones(tmp_path, _no_user_roots):
    import json

    for name, names in (
        ("a", ("3", "\u0663")),
        ("b", ("3", "\u00b2")),
    ):  # Arabic-Indic three, superscript two
        folder = tmp_path / name
        for label in names:
            (folder / "references" / label).mkdir(parents=True)
            _png(folder / "references" / label / "x.png")
        (folder / "dataset.json").write_text(
            json.dumps(
                {"name": name, "kind": "landmarks", "conditions": ["references"], "tolerance": 0}
            )
        )
        ds = hl.load_dataset(
            folder
        )  # "\u00b2" once failed in int(); int("\u0663") == 3 merged two
        assert len(set(ds.labels("references").tolist())) == 2
        assert sorted(ds.label_names) == sorted(names)
