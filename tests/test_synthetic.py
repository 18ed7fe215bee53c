import numpy as np
import pytest

import hopslite as hl
from hopslite.data import augment, synthetic


def _images(n=4, h=12, w=16, seed=0):
    return np.random.default_rng(seed).integers(0, 256, size=(n, h, w, 3), dtype=np.uint8)


class _CountingExtractor:
    """Mean colour per image: a 3-D descriptor, counting its calls."""

    name = "counting"
    config = {"kind": "mean colour"}

    def __init__(self):
        self.calls = 0

    def __call__(self, images):
        self.calls += 1
        return np.stack([np.asarray(im, dtype=np.float32).mean(axis=(0, 1)) + 1 for im in images])


def test_augmentation_params_defaults_and_overrides():
    p = synthetic.augmentation_params("darken", {"exposure": 0.1})
    assert p["exposure"] == 0.1 and p["gamma"] == 1.3 and "seed" not in p
    assert synthetic.augmentation_params("down_up") == {"factor": 4.0}
    with pytest.raises(ValueError, match="no parameter"):
        synthetic.augmentation_params("down_up", {"peak": 3})
    with pytest.raises(ValueError, match="unknown augmentation"):
        synthetic.augmentation_params("blur")


def test_per_image_seeding_independent_of_batch():
    im = _images(5)
    batch = synthetic.augment_images(im, "poisson_noise", seed=3)
    shorter = synthetic.augment_images(list(im[:3]), "poisson_noise", seed=3)
    np.testing.assert_array_equal(batch[:3], shorter)  # other images do not matter
    assert batch.shape == im.shape and batch.dtype == np.uint8
    # the seed of image i is SeedSequence([seed, crc32(name), i]): check it by hand
    import zlib

    ss = np.random.SeedSequence([3, zlib.crc32(b"poisson_noise"), 4])
    np.testing.assert_array_equal(batch[4], augment.poisson_noise(im[4], seed=ss))
    assert not np.array_equal(batch, synthetic.augment_images(im, "poisson_noise", seed=4))


def test_down_up_matches_augment_and_params_are_passed():
    im = _images(3)
    np.testing.assert_array_equal(
        synthetic.augment_images(im, "down_up", params={"factor": 2}),
        augment.down_up(im, factor=2),
    )


def test_augmented_sets_keys_order_and_alignment():
    im = _images(3)
    sets = synthetic.augmented_sets(im, ("down_up", "darken"), seed=1)
    assert list(sets) == ["down_up", "darken"]
    assert all(v.shape == im.shape for v in sets.values())
    assert sets["darken"].mean() < im.mean()  # darker
    with pytest.raises(ValueError, match="twice"):
        synthetic.augmented_sets(im, ("darken", "darken"))
    with pytest.raises(ValueError, match="not in"):
        synthetic.augmented_sets(im, ("darken",), params={"down_up": {"factor": 2}})


def test_describe_augmented_caches_by_parameters():
    im = _images(4)
    ex = _CountingExtractor()
    d = synthetic.describe_augmented(
        im, ("down_up", "poisson_noise"), extractor=ex, original="real"
    )
    assert list(d) == ["real", "down_up", "poisson_noise"] and ex.calls == 3
    assert all(v.shape == (4, 3) and v.dtype == np.float32 for v in d.values())
    np.testing.assert_allclose(d["real"], ex(im), rtol=1e-6)
    ex.calls = 0
    d2 = synthetic.describe_augmented(
        im, ("down_up", "poisson_noise"), extractor=ex, original="real"
    )
    assert ex.calls == 0  # every entry from the cache, no augmentation computed
    np.testing.assert_array_equal(d2["poisson_noise"], d["poisson_noise"])
    synthetic.describe_augmented(
        im, ("down_up",), params={"down_up": {"factor": 2}}, extractor=ex, original=None
    )
    assert ex.calls == 1  # a new parameter value is a new key
    synthetic.describe_augmented(im, ("poisson_noise",), seed=9, extractor=ex, original=None)
    assert ex.calls == 2  # so is a new seed
    with pytest.raises(ValueError, match="clashes"):
        synthetic.describe_augmented(im, ("darken",), extractor=ex, original="darken")


def test_augmented_descriptors_feed_multi_reference_table():
    """describe_augmented's output is the augmented images described, and the table
    built on it ranks with the reference maps on those very descriptors."""
    images = _images(n=30, h=24, w=32, seed=4)
    ex = hl.PatchNormExtractor()
    refs = synthetic.describe_augmented(images, ("darken", "down_up"), seed=2, extractor=ex)
    assert list(refs) == ["original", "darken", "down_up"]
    np.testing.assert_allclose(refs["original"], ex(images), atol=1e-6)
    darkened = synthetic.augment_images(images, "darken", seed=2)
    assert not np.array_equal(darkened, images)
    np.testing.assert_allclose(refs["darken"], ex(darkened), atol=1e-6)
    night = synthetic.augment_images(images, "poisson_noise", seed=5)
    d = dict(refs, night=ex(night))
    t = hl.multi_reference_table(
        d, queries=["night"], references=["original", "darken", "down_up"]
    )
    assert list(t.recall.index) == [
        "original",
        "darken",
        "down_up",
        "dMat mean",
        "Pooling",
        "HOPS",
    ]
    truth = np.arange(len(images))
    want = 100 * hl.recall_at_n(hl.HOPS(list(refs.values())).rank(d["night"]), truth, 1)[1]
    assert t.recall.loc["HOPS", "night"] == want
