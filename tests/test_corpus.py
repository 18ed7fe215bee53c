import numpy as np
import pytest
from conftest import SHARED_DATA

from hopslite.data.corpus import BOOK_WORLDS, dataset_descriptors, real_datasets
from hopslite.data.world import render_world


def _spy_extraction(monkeypatch):
    """Record the number of images the extractor itself runs on (cache misses)."""
    import hopslite.data.descriptor_cache as descriptor_cache

    computed = []
    original_call = descriptor_cache._call

    def call_spy(extractor, images, *args, **kw):
        computed.append(len(images))
        return original_call(extractor, images, *args, **kw)

    monkeypatch.setattr(descriptor_cache, "_call", call_spy)
    return computed


def test_dataset_descriptors_prefers_stored_then_caches(tmp_path, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cache"))
    ds = render_world("urban", 6, seed=1, root=tmp_path / "worlds")
    expected = features_of(ds, "sunny")
    computed = _spy_extraction(monkeypatch)
    first = dataset_descriptors(ds, "patchnorm", conditions=["sunny", "night"])
    assert list(first) == ["sunny", "night"] and first["sunny"].shape[0] == 6
    assert first["sunny"].dtype == np.float32
    assert computed == [6, 6]
    np.testing.assert_array_equal(first["sunny"], expected)

    def no_images(*args, **kwargs):
        raise AssertionError("a cache hit of a generated dataset read its images")

    with monkeypatch.context() as m:
        m.setattr(type(ds), "images", no_images)
        again = dataset_descriptors(ds, "patchnorm", conditions=["sunny"])
    np.testing.assert_array_equal(again["sunny"], first["sunny"])
    assert computed == [6, 6]  # the second call was answered by the disk cache
    stored = np.ones((6, 3), np.float32)
    ds.save_descriptors("mine", "sunny", stored)
    np.testing.assert_array_equal(dataset_descriptors(ds, "mine", ["sunny"])["sunny"], stored)
    assert computed == [6, 6]  # stored descriptors: no extraction


def features_of(ds, condition):
    from hopslite.data.features import describe

    return describe(ds.images(condition), "patchnorm")


def test_a_changed_image_of_a_generated_dataset_is_described_again(tmp_path, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cache"))
    ds = render_world("railway", 4, seed=2, root=tmp_path / "worlds")
    computed = _spy_extraction(monkeypatch)
    before = dataset_descriptors(ds, "patchnorm", ["summer"])["summer"]
    path = ds.image_paths("winter")[0]
    path.write_bytes(ds.image_paths("summer")[0].read_bytes())  # replace a winter frame
    dataset_descriptors(ds, "patchnorm", ["summer"])
    assert computed == [4]  # summer untouched: a hit
    after = dataset_descriptors(ds, "patchnorm", ["winter"])["winter"]
    assert computed == [4, 4]
    np.testing.assert_allclose(after[0], before[0], atol=1e-6)  # the copied frame's descriptor


def test_a_dataset_without_a_generator_key_is_keyed_by_its_pixels(tmp_path, monkeypatch):
    import json
    import shutil

    from hopslite.data.datasets import Dataset

    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cache"))
    ds = render_world("forest", 3, seed=4, root=tmp_path / "worlds")
    copy = tmp_path / "plain"
    shutil.copytree(ds.path, copy)
    meta = json.loads((copy / "dataset.json").read_text())
    del meta["generator"]
    (copy / "dataset.json").write_text(json.dumps(meta))
    plain = Dataset(copy)
    computed = _spy_extraction(monkeypatch)
    a = dataset_descriptors(plain, "patchnorm", ["dry"])["dry"]
    b = dataset_descriptors(plain, "patchnorm", ["dry"])["dry"]
    assert computed == [3]
    np.testing.assert_array_equal(a, b)
    from unittest import mock

    from hopslite.data.descriptor_cache import describe

    # keyed by the pixels: the entry is describe's own (no second one appears)
    entries = sorted((tmp_path / "cache" / "descriptors").iterdir())
    np.testing.assert_array_equal(describe(plain.images("dry"), "patchnorm", cache=True), a)
    assert sorted((tmp_path / "cache" / "descriptors").iterdir()) == entries and computed == [3]
    with mock.patch.object(Dataset, "images", side_effect=AssertionError("read")):
        c = dataset_descriptors(Dataset(copy), "patchnorm", ["dry"])["dry"]  # files unchanged
    np.testing.assert_array_equal(c, a)
    path = plain.image_paths("dry")[0]
    path.write_bytes(plain.image_paths("dry")[1].read_bytes())  # another first frame
    with pytest.raises(AssertionError, match="read"):
        with mock.patch.object(Dataset, "images", side_effect=AssertionError("read")):
            dataset_descriptors(Dataset(copy), "patchnorm", ["dry"])  # a file changed: read
    d = dataset_descriptors(Dataset(copy), "patchnorm", ["dry"])["dry"]
    assert computed == [3, 3]
    np.testing.assert_allclose(d[0], a[1], atol=1e-6)


def test_real_datasets_lists_only_real_sequence_sets(monkeypatch):
    if not SHARED_DATA.is_dir():
        pytest.skip("shared data not present")
    monkeypatch.setenv("HOPSLITE_DATA", str(SHARED_DATA))
    render_world("forest", 3, seed=2)  # a cached world must not be listed
    found = real_datasets()
    assert {"nordland-mini", "corridor"} <= set(found)
    assert all(ds.kind == "sequence" for ds in found.values())
    assert not any(name.startswith("forest") for name in found)


def test_book_worlds_cover_the_presets():
    from hopslite.data.world import PRESETS

    assert set(BOOK_WORLDS) == set(PRESETS)


def test_book_worlds_renders_each_preset_at_its_size_and_seed(tmp_path, monkeypatch):
    import hopslite as hl
    import hopslite.data.corpus as corpus

    # the book's sizes (1000 places) take minutes: the same code on 4 and 3 places
    monkeypatch.setattr(corpus, "BOOK_WORLDS", {"forest": 4, "urban": 3})
    worlds = hl.book_worlds(seed=5)
    assert list(worlds) == ["forest", "urban"]  # the order of BOOK_WORLDS
    for preset, n in (("forest", 4), ("urban", 3)):
        ds = worlds[preset]
        assert ds.n_places == n and ds.kind == "sequence"
        same = render_world(preset, n, seed=5)  # from the cache: the same world
        assert ds.path == same.path
        condition = ds.conditions[0]
        np.testing.assert_array_equal(ds.images(condition), same.images(condition))
    other, urban = hl.book_worlds(seed=6)["urban"], worlds["urban"]
    assert not np.array_equal(other.images(other.conditions[0]), urban.images(urban.conditions[0]))
