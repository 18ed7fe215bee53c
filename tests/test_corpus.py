import numpy as np
import pytest

from hopslite.data.corpus import BOOK_WORLDS, dataset_descriptors, real_datasets
from hopslite.data.world import render_world

from conftest import SHARED_DATA


def test_dataset_descriptors_prefers_stored_then_caches(tmp_path, monkeypatch):
    ds = render_world("urban", 6, seed=1, root=tmp_path / "worlds")
    calls = []
    import hopslite.data.features as features

    original = features.describe

    def spy(images, extractor="default", **kw):
        calls.append(len(images))
        return original(images, extractor, **kw)

    monkeypatch.setattr(features, "describe", spy)
    computed = []  # images the extractor itself ran on (a cache miss)
    original_call = features._call

    def call_spy(extractor, images, *args, **kw):
        computed.append(len(images))
        return original_call(extractor, images, *args, **kw)

    monkeypatch.setattr(features, "_call", call_spy)
    first = dataset_descriptors(ds, "patchnorm", conditions=["sunny", "night"])
    assert list(first) == ["sunny", "night"] and first["sunny"].shape[0] == 6
    assert first["sunny"].dtype == np.float32
    assert computed == [6, 6]
    again = dataset_descriptors(ds, "patchnorm", conditions=["sunny"])
    np.testing.assert_array_equal(again["sunny"], first["sunny"])
    assert computed == [6, 6]  # the second call was answered by the disk cache
    stored = np.ones((6, 3), np.float32)
    ds.save_descriptors("mine", "sunny", stored)
    np.testing.assert_array_equal(dataset_descriptors(ds, "mine", ["sunny"])["sunny"], stored)
    assert calls == [6, 6, 6] and computed == [6, 6]  # stored descriptors: no extraction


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
