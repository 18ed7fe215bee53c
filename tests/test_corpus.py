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
    first = dataset_descriptors(ds, "patchnorm", conditions=["sunny", "night"])
    assert list(first) == ["sunny", "night"] and first["sunny"].shape[0] == 6
    assert first["sunny"].dtype == np.float32
    again = dataset_descriptors(ds, "patchnorm", conditions=["sunny"])
    np.testing.assert_array_equal(again["sunny"], first["sunny"])
    stored = np.ones((6, 3), np.float32)
    ds.save_descriptors("mine", "sunny", stored)
    np.testing.assert_array_equal(dataset_descriptors(ds, "mine", ["sunny"])["sunny"], stored)
    assert calls == [6, 6, 6]  # describe is called, but the second call hits its cache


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
