import json
import os
from pathlib import Path

import numpy as np
import pytest

from hopslite.data import efficientnet, extractors, features
from hopslite.data.descriptor_cache import describe_files
from hopslite.data.features import (
    DEFAULT_CONFIG,
    EfficientNetLite0Extractor,
    PatchNormExtractor,
    describe,
    describe_cached,
    get_extractor,
)

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def _images(n=6, h=32, w=64, seed=0, grey=False):
    shape = (n, h, w) if grey else (n, h, w, 3)
    return np.random.default_rng(seed).integers(0, 256, size=shape, dtype=np.uint8)


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path / "cache"))


@pytest.fixture(scope="module")
def default():
    return get_extractor("default")


class Counting:
    """A cheap extractor that counts its calls (for cache tests)."""

    name = "counting"

    def __init__(self, scale=1.0):
        self.scale = scale
        self.calls = 0
        self.dim = 4

    @property
    def config(self):
        return {"scale": self.scale}

    def __call__(self, images):
        self.calls += 1
        ims = features.as_image_list(images)
        return np.array(
            [[im.mean() * self.scale, im.std(), im.shape[0], im.shape[1]] for im in ims],
            dtype=np.float32,
        )


# ---------------------------------------------------------------- EfficientNet


def test_default_shape_dtype_norm(default):
    out = describe(_images(5), "default", progress=False)
    assert out.shape == (5, default.dim) and out.dtype == np.float32
    assert default.dim == 80 * 4 * 8 and default.config["block"] == DEFAULT_CONFIG["block"]
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1, rtol=1e-5)


def test_deterministic_and_batch_invariant(default):
    ims = _images(7)
    a = default(ims)
    np.testing.assert_array_equal(a, default(ims))
    b = describe(ims, default, batch_size=3)
    np.testing.assert_allclose(a, b, atol=1e-5)
    np.testing.assert_allclose(a[4], default(ims[4:5])[0], atol=1e-5)  # one image alone


def test_any_size_and_greyscale(default):
    grey = _images(2, 17, 23, grey=True)
    colour = np.repeat(grey[..., None], 3, axis=-1)
    np.testing.assert_allclose(default(grey), default(colour), atol=1e-6)
    mixed = [grey[0], colour[1], _images(1, 240, 320)[0], grey[1][..., None]]
    out = default(mixed)
    assert out.shape == (4, default.dim) and np.isfinite(out).all()


@pytest.mark.parametrize(
    "kwargs, dim",
    [
        ({"block": 10, "grid": (4, 8), "input_size": (224, 112)}, 112 * 32),
        ({"block": 3, "grid": (2, 3)}, 40 * 6),
        ({"block": "head", "pooling": "gem"}, 1280),
        ({"block": 15, "pooling": "avg"}, 320),
    ],
)
def test_configurations(kwargs, dim):
    ex = get_extractor("efficientnet-lite0", **kwargs)
    out = ex(_images(2, 20, 30))
    assert ex.dim == dim and out.shape == (2, dim)
    json.dumps(ex.config)  # serialisable: it keys the cache


@pytest.mark.parametrize("block, channels", [("head", 1280), (15, 320)])
def test_global_pooling_against_numpy_on_the_feature_map(block, channels):
    """GeM and average pooling recomputed in NumPy from the unpooled feature map.

    With ``grid`` equal to the feature map's size (2 x 4 at stride 32 for the
    default 128 x 64 input) and no standardisation, grid pooling is the identity:
    its descriptor is the feature map itself, flattened and L2-normalised. GeM and
    the average are positively homogeneous, so that scale drops out after the final
    L2 normalisation.
    """
    images = _images(3, 40, 70, seed=3)
    fmap = get_extractor("efficientnet-lite0", block=block, grid=(2, 4), standardize=False)(images)
    fmap = fmap.astype(np.float64).reshape(3, channels, 8)  # (N, C, cells)

    def unit(x):
        return x / np.linalg.norm(x, axis=1, keepdims=True)

    p = 3.0
    gem = unit(np.mean(np.maximum(fmap, 1e-6) ** p, axis=2) ** (1 / p))
    avg = unit(fmap.mean(axis=2))
    got_gem = get_extractor("efficientnet-lite0", block=block, pooling="gem", gem_p=p)(images)
    got_avg = get_extractor("efficientnet-lite0", block=block, pooling="avg")(images)
    np.testing.assert_allclose(got_gem, gem, atol=2e-5)
    np.testing.assert_allclose(got_avg, avg, atol=2e-5)
    assert np.abs(gem - avg).max() > 1e-2  # the two poolings differ on these images


@pytest.mark.parametrize(
    "kwargs", [{}, {"block": "head", "pooling": "gem"}, {"block": 10, "input_size": (97, 61)}]
)
def test_fused_network_matches_the_published_one(kwargs):
    """Batch norm folded into the convolutions: the descriptors agree to ~1e-5 relative.

    The reference is the network as published (batch norms separate, padded copies);
    odd input sizes exercise the asymmetric SAME padding of the stride-2 convolutions.
    """
    ex = get_extractor("default", **kwargs)
    ims = features.as_image_list(_images(5, 40, 70, seed=3))
    x = ex._prepare(ims)
    reference = ex._forward(x, efficientnet.reference_network())
    fused = ex._forward(x, efficientnet.fused_network())
    assert fused.shape == reference.shape == (5, ex.dim)
    scale = np.abs(reference).max()
    assert np.abs(fused - reference).max() <= 1e-5 * scale
    assert not np.array_equal(fused, reference)  # they do differ in the last bits: VERSION 2
    # what the extractor returns (it also flushes denormals and sets its thread count)
    assert np.abs(ex(ims) - reference).max() <= 1e-5 * scale


def test_thread_count_restored(default):
    import torch

    before = torch.get_num_threads()
    EfficientNetLite0Extractor(num_threads=1)(_images(1))
    assert torch.get_num_threads() == before


def test_default_threads_share_the_cpus_among_workers(monkeypatch):
    monkeypatch.setattr(extractors.os, "cpu_count", lambda: 8)
    monkeypatch.delenv("HOPSLITE_THREADS", raising=False)
    monkeypatch.delenv("PYTEST_XDIST_WORKER_COUNT", raising=False)
    assert extractors.default_threads() == 8  # alone: every CPU
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "2")
    assert extractors.default_threads() == 4
    monkeypatch.setenv("PYTEST_XDIST_WORKER_COUNT", "16")
    assert extractors.default_threads() == 1  # never 0
    monkeypatch.setenv("HOPSLITE_THREADS", "3")
    assert extractors.default_threads() == 3  # the explicit setting wins
    monkeypatch.setattr(extractors.os, "cpu_count", lambda: None)
    monkeypatch.delenv("HOPSLITE_THREADS")
    assert extractors.default_threads() == 1
    for bad in ("0", "-2", "two", "1.5"):
        monkeypatch.setenv("HOPSLITE_THREADS", bad)
        with pytest.raises(ValueError, match="HOPSLITE_THREADS"):
            extractors.default_threads()


#: How far descriptors computed with different torch thread counts may differ: the
#: convolutions sum in another order (oneDNN/MKL split the reductions per thread), so
#: each element may move by a few float32 roundings of the values it is built from.
#: 128 float32 epsilons (1.5e-5) of the largest element; measured on AMD EPYC: 2e-7
#: absolute on elements up to about 0.1, i.e. about 17 epsilons.
THREAD_RTOL = 128 * float(np.finfo(np.float32).eps)


def _scenes(n, seed):
    """n smooth RGB scenes (random low-frequency patterns, 48 x 96) and, per scene, a
    brighter noisy view of it: references and queries whose matches are clear."""
    import cv2

    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 256, size=(n, 6, 12, 3)).astype(np.float32)
    scenes = np.stack([cv2.resize(c, (96, 48), interpolation=cv2.INTER_CUBIC) for c in coarse])
    views = 0.8 * scenes + 30 + rng.normal(0, 12, size=scenes.shape)
    return tuple(np.clip(x, 0, 255).astype(np.uint8) for x in (scenes, views))


def test_descriptors_agree_across_thread_counts_to_float32_rounding(default):
    """1 and 2 torch threads: equal within THREAD_RTOL of the descriptor scale (not bit
    for bit: the order of the sums may differ), and the same matches."""
    refs, queries = _scenes(12, seed=4)
    ims = np.concatenate([refs, queries])
    one = EfficientNetLite0Extractor(num_threads=1)(ims)
    two = EfficientNetLite0Extractor(num_threads=2)(ims)
    assert one.dtype == two.dtype == np.float32 and one.shape == two.shape
    scale = np.abs(one).max()
    assert np.abs(one - two).max() <= THREAD_RTOL * scale
    from hopslite import SingleReference, recall_at_n

    truth = np.arange(len(refs))
    ranked = [SingleReference(d[: len(refs)]).rank(d[len(refs) :], k=3) for d in (one, two)]
    np.testing.assert_array_equal(ranked[0], ranked[1])
    assert recall_at_n(ranked[0], truth, n=1) == recall_at_n(ranked[1], truth, n=1)
    assert recall_at_n(ranked[0], truth, n=1)[1] >= 0.5  # a sample with real matches


def test_cache_keys_do_not_depend_on_the_thread_count(monkeypatch, tmp_path):
    """Describing with HOPSLITE_THREADS=1 then 2 (or num_threads=1 then 2) reads one
    entry: the thread count is not part of the key."""
    ims = _images(2)
    monkeypatch.setenv("HOPSLITE_THREADS", "1")
    one = EfficientNetLite0Extractor(num_threads=1)
    first = describe(ims, one, cache=True)
    assert one.cache_parts() == EfficientNetLite0Extractor(num_threads=2).cache_parts()
    monkeypatch.setenv("HOPSLITE_THREADS", "2")
    for ex in (EfficientNetLite0Extractor(), EfficientNetLite0Extractor(num_threads=2)):
        monkeypatch.setattr(ex, "_forward", lambda x: pytest.fail("the entry was not read"))
        np.testing.assert_array_equal(describe(ims, ex, cache=True), first)
    assert len(_cache_files(tmp_path / "cache" / "descriptors")) == 1


def test_progress_bar_can_be_disabled(default, capsys, monkeypatch):
    monkeypatch.delenv("HOPSLITE_PROGRESS", raising=False)  # make test sets it to 0
    describe(_images(3), default, progress=False)
    assert "img" not in capsys.readouterr().err
    describe(_images(3), default, progress=True)
    assert "efficientnet-lite0" in capsys.readouterr().err


def test_progress_environment_variable_turns_every_bar_off(default, capsys, monkeypatch):
    monkeypatch.setenv("HOPSLITE_PROGRESS", "0")  # make book / make test: no bars in the HTML
    describe(_images(3), default, progress=True)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize(
    "bad, exc, match",
    [
        (np.zeros((2, 8, 8, 3), np.float32), TypeError, "uint8"),
        (np.zeros((32, 64, 3), np.uint8), ValueError, "one colour image"),
        (np.zeros((2, 8, 8, 4), np.uint8), ValueError, "images"),
        ([], ValueError, "empty"),
        ([np.zeros((0, 5, 3), np.uint8)], ValueError, r"images\[0\]"),
        ("img.png", TypeError, "images"),
    ],
)
def test_image_validation(default, bad, exc, match):
    with pytest.raises(exc, match=match):
        describe(bad, default)


def test_parameter_validation():
    with pytest.raises(ValueError, match="block"):
        EfficientNetLite0Extractor(block=16)
    with pytest.raises(ValueError, match="pooling"):
        EfficientNetLite0Extractor(pooling="max")
    with pytest.raises(ValueError, match="grid"):
        EfficientNetLite0Extractor(grid=(0, 4))
    with pytest.raises(TypeError, match="input_size"):
        EfficientNetLite0Extractor(input_size="224x112")
    with pytest.raises(ValueError, match="unknown extractor"):
        get_extractor("vgg16")
    with pytest.raises(TypeError, match="extractor"):
        describe(_images(1), extractor=3)


# ------------------------------------------------------------------ patch norm


def test_patchnorm_hand_checked():
    # A 2x4 greyscale image, size (4, 2), patch 2: two 2x2 tiles, each standardised.
    im = np.array([[0, 10, 5, 5], [20, 30, 5, 5]], np.uint8)
    out = PatchNormExtractor(size=(4, 2), patch=2)(im[None])
    left = np.array([0, 10, 20, 30], float)
    left = (left - 15) / left.std()  # std = sqrt(125)
    expected = np.array([left[0], left[1], 0, 0, left[2], left[3], 0, 0])  # row-major
    expected /= np.linalg.norm(expected)
    np.testing.assert_allclose(out[0], expected, atol=1e-6)


def test_patchnorm_shapes_and_flat_image():
    ex = get_extractor("patchnorm", size=(10, 6), patch=4)  # ragged last tiles
    out = ex(_images(3, 31, 45))
    assert out.shape == (3, 60) and ex.dim == 60 and out.dtype == np.float32
    flat = ex(np.full((1, 8, 8), 7, np.uint8))
    assert np.isfinite(flat).all() and np.linalg.norm(flat) == pytest.approx(1)


# ----------------------------------------------------------------------- cache


def _cache_files(folder):
    return sorted(p.name for p in Path(folder).rglob("*") if p.is_file())


def test_two_describers_of_the_same_images_compute_once(tmp_path):
    """Two threads (or processes) missing the same entry at once: one computes, one reads."""
    import threading
    import time

    class Slow(Counting):
        def __call__(self, images):
            time.sleep(0.3)
            return super().__call__(images)

    ims, ex, results = _images(4), Slow(), []
    threads = [
        threading.Thread(target=lambda: results.append(describe(ims, ex, cache=True)))
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert ex.calls == 1 and len(results) == 2
    np.testing.assert_array_equal(results[0], results[1])
    keyed = Slow()
    threads = [
        threading.Thread(
            target=lambda: results.append(
                features.describe_cached(lambda: ims, keyed, key_parts=("same", 4))
            )
        )
        for _ in range(2)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert keyed.calls == 1 and len(results) == 4


def test_cache_hit_and_invalidation(tmp_path):
    ims = _images(4)
    ex = Counting()
    a = describe(ims, ex, cache=True)
    b = describe(ims, ex, cache=True)
    assert ex.calls == 1
    np.testing.assert_array_equal(a, b)
    files = _cache_files(tmp_path / "cache" / "descriptors")
    assert len(files) == 1 and files[0].endswith(".npy") and not files[0].startswith(".")

    changed = ims.copy()
    changed[2, 0, 0, 0] ^= 1  # one pixel
    describe(changed, ex, cache=True)
    assert ex.calls == 2
    describe(ims, Counting(scale=2.0), cache=True)  # another configuration
    assert len(_cache_files(tmp_path / "cache" / "descriptors")) == 3
    describe(list(ims), ex, cache=True)  # a list hashes like the images it holds
    assert ex.calls == 2


def test_cache_key_covers_version_and_weights(monkeypatch):
    ex = get_extractor("default")
    parts = ex.cache_parts()
    assert features.weights_sha256() in parts and ex.config in parts
    ims = _images(2)
    calls = []
    monkeypatch.setattr(
        ex, "_forward", lambda x: calls.append(1) or np.ones((len(x), ex.dim), np.float32)
    )
    describe(ims, ex, cache=True)
    monkeypatch.setattr(extractors, "VERSION", extractors.VERSION + 1)
    describe(ims, ex, cache=True)
    assert len(calls) == 2


def test_failed_extraction_leaves_no_file(tmp_path):
    class Broken(Counting):
        def __call__(self, images):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        describe(_images(2), Broken(), cache=True)
    assert _cache_files(tmp_path / "cache") == []


def test_corrupt_entry_is_recomputed(tmp_path):
    ex = Counting()
    describe(_images(2), ex, cache=True)
    (path,) = (tmp_path / "cache" / "descriptors").glob("*.npy")
    path.write_bytes(b"not a npy file")
    from hopslite.data.cache import CacheWarning

    with pytest.warns(CacheWarning, match="cannot be read"):
        out = describe(_images(2), ex, cache=True)
    assert ex.calls == 2 and out.shape == (2, 4)


def test_describe_cached_does_not_load_on_hit():
    ex = Counting()
    loads = []

    def load():
        loads.append(1)
        return _images(3)

    a = describe_cached(load, ex, key_parts=("toy", 3))
    b = describe_cached(load, ex, key_parts=("toy", 3))
    assert loads == [1] and ex.calls == 1
    np.testing.assert_array_equal(a, b)
    describe_cached(load, ex, key_parts=("toy", 4))
    assert loads == [1, 1]


def test_cache_hit_for_6700_images_does_not_run_the_extractor(monkeypatch):
    # a behaviour check, not a wall-clock one: the second call reads the cache
    ims = _images(6700, 32, 64, seed=5)
    ex = PatchNormExtractor()
    first = describe(ims, ex, cache=True)
    calls = []
    original = PatchNormExtractor.__call__
    monkeypatch.setattr(
        PatchNormExtractor,
        "__call__",
        lambda self, *a, **k: calls.append(1) or original(self, *a, **k),
    )
    again = describe(ims, ex, cache=True)
    assert calls == [] and np.array_equal(first, again)
    describe(ims[:10], ex, cache=True)  # new content: the extractor runs
    assert calls


def test_custom_extractor_without_config_cannot_cache():
    with pytest.raises(TypeError, match="config"):
        describe(_images(1), lambda ims: np.ones((len(ims), 2), np.float32), cache=True)


# ------------------------------------------------------------------- real data


@pytest.mark.skipif(not (DATA / "nordland-mini").is_dir(), reason="shared data not present")
def test_default_recall_on_nordland_mini():
    """The default beats the data README's reference figure on the real data.

    nordland-mini, summer references, winter queries, all 3351 places, tolerance 0,
    through the library's loader, matcher and metric. The README's recipe (224x112,
    block 10, 4x8 average grid, 3584 D) gives 25.9 %; the default measured 44.9 % when
    it was chosen (benchmarks/extractor_recall.py). The second bound guards against a
    regression of the default, with a margin for platform-level float differences.
    """
    from hopslite import SingleReference, load_dataset, recall_at_n

    ds = load_dataset(DATA / "nordland-mini")
    ref = describe(ds.images("summer"), "default", progress=False)
    qry = describe(ds.images("winter"), "default", progress=False)
    ranked = SingleReference(ref).rank(qry, k=1)
    recall = recall_at_n(ranked, ds.labels("winter"), n=1, tolerance=ds.tolerance)[1]
    assert len(qry) == 3351
    assert recall >= 0.259, "below the data README's reference figure"
    assert recall >= 0.43, f"the default extractor regressed: {recall:.3f} (measured 0.449)"


def test_as_image_list_accepts_batches_and_lists_and_names_bad_input():
    from hopslite.data.features import as_image_list

    batch = np.zeros((3, 4, 5, 3), dtype=np.uint8)
    assert [im.shape for im in as_image_list(batch)] == [(4, 5, 3)] * 3
    assert [im.shape for im in as_image_list([np.zeros((4, 5, 1), np.uint8)])] == [(4, 5)]
    with pytest.raises(TypeError, match="frames must have dtype uint8"):
        as_image_list(batch.astype(np.float32), "frames")
    with pytest.raises(ValueError, match="looks like one colour image"):
        as_image_list(batch[0])
    with pytest.raises(ValueError, match="is empty"):
        as_image_list([])


# ------------------------------------------------- cache hits checked against the call


def _entry(folder) -> Path:
    (path,) = Path(folder).glob("*.npy")
    return path


@pytest.mark.parametrize(
    "stored",
    [
        np.ones((2, 5), np.float32),
        np.ones((2, 7), np.float32),
        np.ones((3, 4), np.float32),
        np.ones((2, 4), np.float64),
    ],
)
def test_a_hit_of_another_shape_or_dtype_is_a_miss_and_replaced(tmp_path, stored):
    from hopslite.data.cache import CacheWarning

    ex, ims = Counting(), _images(2)
    expected = describe(ims, ex, cache=True)
    np.save(_entry(tmp_path / "cache" / "descriptors"), stored)
    with pytest.warns(CacheWarning, match="columns|rows|dtype"):
        got = describe(ims, ex, cache=True)
    assert ex.calls == 2 and np.array_equal(got, expected)
    assert np.array_equal(
        np.load(_entry(tmp_path / "cache" / "descriptors")), expected
    )  # replaced


def test_describe_cached_checks_the_row_count(tmp_path):
    from hopslite.data.cache import CacheWarning

    ex, ims = Counting(), _images(3)
    expected = describe_cached(ims, ex, key_parts="three")
    np.save(_entry(tmp_path / "cache" / "descriptors"), expected[:2])
    with pytest.warns(CacheWarning, match="has 2 rows, not 3"):
        assert np.array_equal(describe_cached(ims, ex, key_parts="three"), expected)
    np.save(_entry(tmp_path / "cache" / "descriptors"), expected[:2])
    with pytest.warns(CacheWarning, match="has 2 rows, not 3"):  # a callable with its count
        assert np.array_equal(
            describe_cached(lambda: ims, ex, key_parts="three", n_images=3), expected
        )
    assert ex.calls == 3
    with pytest.raises(ValueError, match="n_images is 2, but 3 images"):
        describe_cached(ims, ex, key_parts="three", n_images=2)


def test_a_header_claiming_a_huge_shape_allocates_nothing_and_is_replaced(tmp_path):
    from hopslite.data.cache import CacheWarning

    ex, ims = Counting(), _images(2)
    expected = describe(ims, ex, cache=True)
    path = _entry(tmp_path / "cache" / "descriptors")
    with open(path, "wb") as f:  # a valid header for (1e6, 1e6) float32 and no data
        np.lib.format.write_array_header_1_0(
            f, {"descr": "<f4", "fortran_order": False, "shape": (10**6, 10**6)}
        )
    with pytest.warns(CacheWarning, match=r"header says \(1000000, 1000000\)"):
        got = describe(ims, ex, cache=True)
    assert np.array_equal(got, expected) and np.array_equal(np.load(path), expected)


def test_a_symlinked_entry_is_not_read_and_is_replaced(tmp_path):
    from hopslite.data.cache import CacheWarning

    ex, ims = Counting(), _images(2)
    expected = describe(ims, ex, cache=True)
    path = _entry(tmp_path / "cache" / "descriptors")
    outside = tmp_path / "outside.npy"
    np.save(outside, np.zeros_like(expected))
    path.unlink()
    path.symlink_to(outside)
    with pytest.warns(CacheWarning, match="symbolic link"):
        got = describe(ims, ex, cache=True)
    assert np.array_equal(got, expected) and not path.is_symlink()
    assert np.array_equal(np.load(outside), np.zeros_like(expected))  # the target is left alone


@pytest.mark.parametrize("wrong", [lambda x: x[:-1], lambda x: x[:, :3], lambda x: x * np.nan])
def test_a_wrong_extractor_result_is_neither_returned_nor_cached(tmp_path, wrong):
    class Wrong(Counting):
        def __call__(self, images):
            return wrong(super().__call__(images))

    for cache in (None, True):
        with pytest.raises(ValueError, match="the extractor .* returned"):
            describe(_images(3), Wrong(), cache=cache)
    with pytest.raises(ValueError, match="the extractor .* returned"):
        describe_cached(_images(3), Wrong(), key_parts="wrong")
    assert not list((tmp_path / "cache").rglob("*.npy"))


def test_a_cache_folder_that_is_a_file_is_named(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="cache must be True or a folder; .*file is a file"):
        describe(_images(1), Counting(), cache=tmp_path / "file")


# ------------------------------------------------------------- describe_files


def _png_files(folder, images):
    """``images`` written as PNG files (lossless) into ``folder``; their paths in order."""
    cv2 = pytest.importorskip("cv2")
    folder.mkdir(exist_ok=True)
    paths = []
    for i, im in enumerate(images):
        path = folder / f"{i:02d}.png"
        assert cv2.imwrite(str(path), im)
        paths.append(path)
    return paths


def _decoder(paths, calls):
    """A function of no arguments decoding ``paths``; appends to ``calls`` when called."""
    import cv2

    def decode():
        calls.append(len(paths))
        return np.stack([cv2.imread(str(p), cv2.IMREAD_COLOR) for p in paths])

    return decode


def test_describe_files_decodes_only_when_a_file_changed(tmp_path):
    paths = _png_files(tmp_path / "ims", _images(3, 16, 24, seed=7))
    calls, ex = [], Counting()
    decode = _decoder(paths, calls)
    first = describe_files(decode, ex, files=paths)
    assert calls == [3] and ex.calls == 1
    entries = _cache_files(tmp_path / "cache" / "descriptors")
    assert len(entries) == 1
    # the entry of describe itself: describe hits it, and no second entry appears
    np.testing.assert_array_equal(describe(decode(), ex, cache=True), first)
    assert ex.calls == 1 and _cache_files(tmp_path / "cache" / "descriptors") == entries
    assert len(list((tmp_path / "cache" / "file-keys").glob("*.json"))) == 1
    calls.clear()
    np.testing.assert_array_equal(describe_files(decode, ex, files=paths), first)
    assert calls == []  # files unchanged: nothing decoded

    st = paths[1].stat()  # a newer modification time, the same pixels
    os.utime(paths[1], ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    np.testing.assert_array_equal(describe_files(decode, ex, files=paths), first)
    assert calls == [3] and ex.calls == 1  # decoded, and keyed by the same pixels
    describe_files(decode, ex, files=paths)
    assert calls == [3]  # remembered again

    changed = _images(3, 16, 24, seed=8)
    _png_files(tmp_path / "ims", changed[:1])  # another first image
    out = describe_files(decode, ex, files=paths)
    assert calls == [3, 3] and ex.calls == 2
    np.testing.assert_array_equal(out, describe(decode(), ex, cache=True))
    assert not np.array_equal(out[0], first[0]) and np.array_equal(out[1:], first[1:])


@pytest.mark.parametrize(
    "memo",
    [
        b"not json",
        b"\xff\xfe",
        b"[]",
        b'{"rows": 3}',
        b'{"key": 5, "rows": 3}',
        b'{"key": "KEY", "rows": "3"}',
        b'{"key": "KEY", "rows": true}',
        b'{"key": "KEY", "rows": 4}',
        b'{"key": "' + b"0" * 64 + b'", "rows": 3}',
    ],
)
def test_describe_files_with_a_bad_memo_decodes_again(tmp_path, memo):
    paths = _png_files(tmp_path / "ims", _images(3, 16, 24, seed=7))
    calls, ex = [], Counting()
    decode = _decoder(paths, calls)
    first = describe_files(decode, ex, files=paths)
    (path,) = (tmp_path / "cache" / "file-keys").glob("*.json")
    key = json.loads(path.read_text())["key"]
    path.write_bytes(memo.replace(b"KEY", key.encode()))
    np.testing.assert_array_equal(describe_files(decode, ex, files=paths), first)
    assert calls == [3, 3] and ex.calls == 1  # decoded again; the entry itself was a hit
    assert json.loads(path.read_text()) == {"key": key, "rows": 3}  # and the memo rewritten


def test_describe_files_recomputes_a_deleted_entry_and_refuses_no_cache(tmp_path):
    paths = _png_files(tmp_path / "ims", _images(2, 16, 24, seed=9))
    calls, ex = [], Counting()
    decode = _decoder(paths, calls)
    first = describe_files(decode, ex, files=paths)
    (entry,) = (tmp_path / "cache" / "descriptors").glob("*.npy")
    entry.unlink()  # the memo stays, naming a missing entry
    np.testing.assert_array_equal(describe_files(decode, ex, files=paths), first)
    assert calls == [2, 2] and ex.calls == 2 and entry.is_file()
    for cache in (False, None):
        with pytest.raises(ValueError, match="needs cache=True"):
            describe_files(decode, ex, files=paths, cache=cache)
    with pytest.raises(ValueError, match="2 files"):
        describe_files(lambda: decode()[:1], Counting(scale=3.0), files=paths)
    folder = tmp_path / "elsewhere"  # a cache folder of the caller's: the memo beside it
    np.testing.assert_array_equal(describe_files(decode, ex, files=paths, cache=folder), first)
    assert (
        len(list(folder.glob("*.npy"))) == 1 and len(list((folder / "file-keys").glob("*"))) == 1
    )


def test_the_features_namespace_keeps_its_names():
    """The names importable from hopslite.data.features before the split, the same objects."""
    from hopslite.data import descriptor_cache

    assert features.describe is descriptor_cache.describe
    assert features.describe_cached is descriptor_cache.describe_cached
    assert features.weights_sha256 is efficientnet.weights_sha256
    assert features.default_threads is extractors.default_threads
    for name in features.__all__:
        assert getattr(features, name) is getattr(
            extractors if hasattr(extractors, name) else descriptor_cache, name
        )
