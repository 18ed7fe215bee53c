"""Tests of hopslite.data.datasets: the on-disk layout, its loader and its error messages."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from hopslite.data.datasets import Dataset, data_roots, list_datasets, load_dataset

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("HOPSLITE_SHARED_DATA") or REPO_ROOT.parent / "shared" / "data")


@pytest.fixture(autouse=True)
def _isolated(tmp_path_factory, monkeypatch):
    """Keep the user's cache and data roots out of every test."""
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path_factory.mktemp("cache")))
    monkeypatch.delenv("HOPSLITE_DATA", raising=False)


def _image(i: int, size=(16, 8), grey=False) -> np.ndarray:
    rng = np.random.default_rng(i)
    shape = (size[1], size[0]) if grey else (size[1], size[0], 3)
    return rng.integers(0, 256, shape, dtype=np.uint8)


def make_sequence(
    root: Path,
    name="toy",
    conditions=("a", "b"),
    n=5,
    ext=".png",
    pad=5,
    meta_extra=None,
    size=(16, 8),
) -> Path:
    folder = root / name
    for c in conditions:
        (folder / c).mkdir(parents=True)
        for i in range(n):
            ok = cv2.imwrite(str(folder / c / f"{i:0{pad}d}{ext}"), _image(i * 31 + len(c), size))
            assert ok
    meta = {
        "name": name,
        "kind": "sequence",
        "conditions": list(conditions),
        "tolerance": 1,
        "image_size": list(size),
        "places": n,
        "source": "test",
        "license": "CC0",
    }
    meta.update(meta_extra or {})
    (folder / "dataset.json").write_text(json.dumps(meta))
    return folder


def make_landmarks(root: Path, name="lm", groups=None) -> Path:
    groups = groups or {"references": {"3": 3, "10": 2, "7": 1}, "queries": {"3": 1, "10": 2}}
    folder = root / name
    k = 0
    for cond, labels in groups.items():
        for label, count in labels.items():
            (folder / cond / label).mkdir(parents=True)
            for j in range(count):
                k += 1
                size = (20 + 4 * j, 10 + k % 3)  # sizes vary
                cv2.imwrite(str(folder / cond / label / f"img{j}.jpg"), _image(k, size))
    meta = {"name": name, "kind": "landmarks", "conditions": list(groups), "tolerance": 0}
    (folder / "dataset.json").write_text(json.dumps(meta))
    return folder


# -- a good sequence --------------------------------------------------------------------
def test_good_sequence_loads(tmp_path):
    folder = make_sequence(tmp_path)
    ds = load_dataset(folder)
    assert isinstance(ds, Dataset)
    assert ds.name == "toy" and ds.kind == "sequence" and ds.tolerance == 1
    assert ds.conditions == ("a", "b") and ds.n_places == 5 and len(ds) == 5
    assert ds.path == folder.resolve()
    imgs = ds.images("a")
    assert imgs.shape == (5, 8, 16, 3) and imgs.dtype == np.uint8
    np.testing.assert_array_equal(imgs[2], cv2.imread(str(folder / "a" / "00002.png"))[..., ::-1])
    np.testing.assert_array_equal(ds.labels("b"), np.arange(5))
    assert ds.labels("b").dtype == np.int64
    assert [p.name for p in ds.image_paths("a")][:2] == ["00000.png", "00001.png"]
    assert "toy" in repr(ds) and "places=5" in repr(ds)
    assert (
        ds.summary().startswith("toy (")
        and "5 places" in ds.summary()
        and "a=5, b=5" in ds.summary()
    )
    assert str(folder.resolve()) not in ds.summary() and str(folder.resolve()) in repr(ds)


def test_images_are_copies_and_resizable(tmp_path):
    ds = load_dataset(make_sequence(tmp_path))
    a = ds.images("a")
    a[:] = 0
    assert ds.images("a").any()  # the in-memory cache was not modified
    assert ds.images("a", size=(8, 4)).shape == (5, 4, 8, 3)
    with pytest.raises(ValueError, match="size"):
        ds.images("a", size=(8,))


def test_numeric_sort_without_padding(tmp_path):
    folder = make_sequence(tmp_path, n=12, pad=0, ext=".jpg")
    ds = load_dataset(folder)
    assert [p.stem for p in ds.image_paths("a")] == [str(i) for i in range(12)]


def test_greyscale_becomes_three_channels(tmp_path):
    folder = make_sequence(tmp_path, n=2)
    cv2.imwrite(str(folder / "a" / "00001.png"), _image(5, grey=True))
    img = load_dataset(folder).images("a")[1]
    assert img.shape == (8, 16, 3)
    np.testing.assert_array_equal(img[..., 0], img[..., 2])


def test_load_by_name_from_root_and_env(tmp_path, monkeypatch):
    make_sequence(tmp_path / "r1", name="one")
    make_sequence(tmp_path / "r2", name="two")
    assert load_dataset("one", root=tmp_path / "r1").name == "one"
    monkeypatch.setenv(
        "HOPSLITE_DATA", os.pathsep.join([str(tmp_path / "r1"), str(tmp_path / "r2")])
    )
    assert load_dataset("two").name == "two"
    assert {"one", "two"} <= set(list_datasets())
    assert data_roots()[:2] == [tmp_path / "r1", tmp_path / "r2"]


def test_default_root(monkeypatch):
    roots = data_roots()
    assert roots[0] == Path("~/.local/share/hopslite").expanduser()
    assert roots[-1].name == "worlds"


def test_name_not_found_lists_roots_and_datasets(tmp_path):
    make_sequence(tmp_path, name="here")
    with pytest.raises(FileNotFoundError) as err:
        load_dataset("nowhere", root=tmp_path)
    assert str(tmp_path) in str(err.value) and "here" in str(err.value)


def test_name_matches_declared_name(tmp_path):
    make_sequence(tmp_path, name="folder-name", meta_extra={"name": "declared"})
    assert load_dataset("declared", root=tmp_path).path.name == "folder-name"


# -- broken layouts ---------------------------------------------------------------------
def test_missing_json(tmp_path):
    folder = make_sequence(tmp_path)
    (folder / "dataset.json").unlink()
    with pytest.raises(FileNotFoundError, match="dataset.json"):
        load_dataset(folder)


@pytest.mark.parametrize(
    "text, match",
    [
        ("{not json", "not valid JSON"),
        ("[1, 2]", "JSON object"),
        (json.dumps({"name": "x", "kind": "sequence", "conditions": ["a"]}), "tolerance"),
        (json.dumps({"name": "x", "kind": "video", "conditions": ["a"], "tolerance": 0}), "kind"),
        (
            json.dumps({"name": "x", "kind": "sequence", "conditions": [], "tolerance": 0}),
            "conditions",
        ),
        (
            json.dumps({"name": "x", "kind": "sequence", "conditions": ["a"], "tolerance": -1}),
            "tolerance",
        ),
        (
            json.dumps({"name": "x", "kind": "sequence", "conditions": ["a"], "tolerance": "2"}),
            "tolerance",
        ),
        (
            json.dumps(
                {
                    "name": "x",
                    "kind": "sequence",
                    "conditions": ["a"],
                    "tolerance": 0,
                    "image_size": [3],
                }
            ),
            "image_size",
        ),
    ],
)
def test_malformed_json(tmp_path, text, match):
    folder = make_sequence(tmp_path, conditions=("a",))
    (folder / "dataset.json").write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        load_dataset(folder)
    assert "dataset.json" in str(err.value)


def test_missing_condition_folder(tmp_path):
    folder = make_sequence(tmp_path, meta_extra={"conditions": ["a", "b", "c"]})
    with pytest.raises(FileNotFoundError, match=r"[/\\]c\b"):
        load_dataset(folder)


def test_mismatched_lengths(tmp_path):
    folder = make_sequence(tmp_path)
    (folder / "b" / "00004.png").unlink()
    with pytest.raises(ValueError, match="'b' has 4 images; expected 5"):
        load_dataset(folder)


def test_non_contiguous_indices(tmp_path):
    folder = make_sequence(tmp_path, meta_extra={"places": None})
    os.rename(folder / "a" / "00002.png", folder / "a" / "00009.png")
    with pytest.raises(ValueError, match="contiguous") as err:
        load_dataset(folder)
    assert "missing [2]" in str(err.value)


def test_duplicate_index_and_bad_names(tmp_path):
    folder = make_sequence(tmp_path)
    cv2.imwrite(str(folder / "a" / "2.jpg"), _image(0))
    with pytest.raises(ValueError, match="twice"):
        load_dataset(folder)
    (folder / "a" / "2.jpg").unlink()
    cv2.imwrite(str(folder / "a" / "frame.png"), _image(0))
    with pytest.raises(ValueError, match="frame.png"):
        load_dataset(folder)


def test_places_mismatch(tmp_path):
    folder = make_sequence(tmp_path, meta_extra={"places": 7})
    with pytest.raises(ValueError, match="places=7"):
        load_dataset(folder)


def test_corrupt_and_empty_images(tmp_path):
    folder = make_sequence(tmp_path)
    bad = folder / "b" / "00003.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n not really a png")
    ds = load_dataset(folder)  # indexing does not decode
    with pytest.raises(ValueError, match="00003.png"):
        ds.images("b")
    bad.write_bytes(b"")
    with pytest.raises(ValueError, match="00003.png"):
        ds.images("b")
    assert ds.images("a").shape[0] == 5


def test_unknown_condition(tmp_path):
    ds = load_dataset(make_sequence(tmp_path))
    for call in (ds.images, ds.labels, ds.image_paths, lambda c: ds.descriptors("m", c)):
        with pytest.raises(ValueError, match="unknown condition 'z'"):
            call("z")


# -- stored descriptors -----------------------------------------------------------------
def test_descriptors(tmp_path):
    folder = make_sequence(tmp_path)
    ds = load_dataset(folder)
    assert ds.descriptor_methods() == [] and ds.descriptors("net", "a") is None
    (folder / "descriptors" / "net").mkdir(parents=True)
    np.save(folder / "descriptors" / "net" / "a.npy", np.ones((5, 3), np.float64))
    d = ds.descriptors("net", "a")
    assert d.shape == (5, 3) and d.dtype == np.float32
    assert ds.descriptor_methods() == ["net"]
    assert ds.descriptors("net", "b") is None
    np.save(folder / "descriptors" / "net" / "b.npy", np.ones((4, 3)))
    with pytest.raises(ValueError, match=r"b\.npy has 4 rows; expected 5"):
        ds.descriptors("net", "b")
    bad = np.ones((5, 3))
    bad[2, 1] = np.nan
    np.save(folder / "descriptors" / "net" / "b.npy", bad)
    with pytest.raises(ValueError, match=r"b\.npy contains NaN"):
        ds.descriptors("net", "b")
    np.save(folder / "descriptors" / "net" / "b.npy", np.ones(5))
    with pytest.raises(ValueError, match=r"b\.npy must be a 2-D"):
        ds.descriptors("net", "b")
    (folder / "descriptors" / "net" / "b.npy").write_bytes(b"garbage")
    with pytest.raises(ValueError, match=r"b\.npy"):
        ds.descriptors("net", "b")


def test_save_descriptors_roundtrip(tmp_path):
    ds = load_dataset(make_sequence(tmp_path))
    x = np.random.default_rng(0).standard_normal((5, 4)).astype(np.float32)
    ds.save_descriptors("rand", "a", x, meta={"dim": 4})
    np.testing.assert_array_equal(ds.descriptors("rand", "a"), x)
    assert ds.descriptor_meta("rand") == {"dim": 4}
    with pytest.raises(ValueError, match="rows"):
        ds.save_descriptors("rand", "b", x[:3])


# -- landmarks --------------------------------------------------------------------------
def test_landmarks_layout(tmp_path):
    ds = load_dataset(make_landmarks(tmp_path))
    assert ds.kind == "landmarks" and ds.conditions == ("references", "queries")
    assert ds.n_places == 3  # labels 3, 7, 10
    np.testing.assert_array_equal(ds.labels("references"), [3, 3, 3, 7, 10, 10])
    np.testing.assert_array_equal(ds.labels("queries"), [3, 10, 10])
    assert [p.parent.name for p in ds.image_paths("references")] == [
        "3",
        "3",
        "3",
        "7",
        "10",
        "10",
    ]
    with pytest.raises(ValueError, match="size"):
        ds.images("references")  # sizes differ
    imgs = ds.images("references", size=(24, 12))
    assert imgs.shape == (6, 12, 24, 3)


def test_landmarks_text_labels(tmp_path):
    ds = load_dataset(
        make_landmarks(tmp_path, groups={"references": {"bb": 2, "aa": 1}, "queries": {"bb": 1}})
    )
    assert ds.label_names == ("aa", "bb")
    np.testing.assert_array_equal(ds.labels("references"), [0, 1, 1])
    np.testing.assert_array_equal(ds.labels("queries"), [1])


def test_landmarks_stray_image(tmp_path):
    folder = make_landmarks(tmp_path)
    cv2.imwrite(str(folder / "queries" / "loose.jpg"), _image(1))
    with pytest.raises(ValueError, match="label folder"):
        load_dataset(folder)


# -- the real data sets (skipped when ../shared/data is absent) ---------------------------
needs_shared = pytest.mark.skipif(
    not (SHARED_DATA / "nordland-mini").is_dir(), reason=f"real data not found at {SHARED_DATA}"
)


@needs_shared
def test_real_nordland_mini():
    ds = load_dataset("nordland-mini", root=SHARED_DATA)
    assert ds.conditions == ("summer", "winter") and ds.tolerance == 0 and ds.n_places == 3351
    summer, winter = (
        ds.images("summer"),
        ds.images("winter"),
    )  # timed in benchmarks/bench_timings.py
    assert summer.shape == winter.shape == (3351, 32, 64, 3)
    assert ds.image_paths("winter")[-1].name == "03350.png"


@needs_shared
def test_real_corridor():
    ds = load_dataset(SHARED_DATA / "corridor")
    assert ds.tolerance == 2 and ds.n_places == 111
    assert ds.images("traverse-b").shape == (111, 120, 160, 3)
    assert "corridor" in list_datasets(SHARED_DATA)
