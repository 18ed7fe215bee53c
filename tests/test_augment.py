import numpy as np
import pytest

from hopslite.data.augment import darken, down_up, poisson_noise


def _image(h=24, w=40, seed=1):
    return np.random.default_rng(seed).integers(0, 256, size=(h, w, 3), dtype=np.uint8)


@pytest.mark.parametrize("fn", [darken, poisson_noise, down_up])
def test_shape_dtype_range(fn):
    for im in (_image(), _image(17, 9), _image()[None].repeat(3, axis=0)):
        out = fn(im)
        assert out.shape == im.shape and out.dtype == np.uint8
        assert out is not im


@pytest.mark.parametrize("fn", [darken, poisson_noise])
def test_seeded_and_no_global_state(fn):
    im = _image()
    state = np.random.get_state()[1].copy()
    a, b = fn(im, seed=3), fn(im, seed=3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(fn(im, seed=3), fn(im, seed=4))
    np.testing.assert_array_equal(np.random.get_state()[1], state)


def test_darken_reduces_brightness_and_shifts_colour():
    im = _image(64, 64)
    out = darken(im)
    assert out.mean() < 0.6 * im.mean()
    assert darken(im, exposure=0.05).mean() < darken(im, exposure=0.5).mean()
    grey = np.full((32, 32, 3), 180, np.uint8)
    blue = darken(grey, cast="blue", read_noise=0).astype(float).mean(axis=(0, 1))
    warm = darken(grey, cast="warm", read_noise=0).astype(float).mean(axis=(0, 1))
    assert blue[2] > blue[0] and warm[0] > warm[2]
    flat = darken(grey, cast="none", peak_photons=1e9, read_noise=0)
    assert np.ptp(flat) <= 1  # no cast, (almost) no noise: still grey


def test_darken_noise_grows_as_light_falls():
    grey = np.full((64, 64, 3), 200, np.uint8)
    low = darken(grey, exposure=0.02, cast="none").astype(float)
    high = darken(grey, exposure=0.5, cast="none").astype(float)
    assert low.std() / low.mean() > high.std() / high.mean()


def test_poisson_variance_scales_with_mean():
    peak = 30.0
    for v in (40, 128):
        im = np.full((200, 200, 3), v, np.uint8)
        out = poisson_noise(im, peak=peak).astype(float)
        assert abs(out.mean() - v) < 0.02 * v + 0.5
        expected = 255.0 / peak * v  # Var = (255 / peak) * mean, in grey levels^2
        assert abs(out.var() / expected - 1) < 0.05
    black = np.zeros((8, 8, 3), np.uint8)
    np.testing.assert_array_equal(poisson_noise(black), black)


def test_down_up():
    const = np.full((31, 47, 3), 123, np.uint8)
    for f in (1, 2, 3.5, 8, 100):
        np.testing.assert_array_equal(down_up(const, factor=f), const)
    im = _image(32, 64)
    np.testing.assert_array_equal(down_up(im, factor=1), im)
    blurred = down_up(im, factor=4)
    assert blurred.astype(float).std() < im.astype(float).std()


@pytest.mark.parametrize(
    "bad, exc",
    [
        (np.zeros((4, 4, 3), np.float32), TypeError),
        ([[1, 2, 3]], TypeError),
        (np.zeros((4, 4), np.uint8), ValueError),
        (np.zeros((4, 4, 4), np.uint8), ValueError),
        (np.zeros((0, 4, 3), np.uint8), ValueError),
        (np.zeros((1, 2, 3, 4, 3), np.uint8), ValueError),
    ],
)
@pytest.mark.parametrize("fn", [darken, poisson_noise, down_up])
def test_image_validation(fn, bad, exc):
    with pytest.raises(exc, match="image"):
        fn(bad)


@pytest.mark.parametrize(
    "fn, kwargs, name",
    [
        (darken, {"exposure": 0.0}, "exposure"),
        (darken, {"exposure": 1.5}, "exposure"),
        (darken, {"gamma": -1}, "gamma"),
        (darken, {"cast": "green"}, "cast"),
        (darken, {"cast_strength": 2}, "cast_strength"),
        (darken, {"peak_photons": 0}, "peak_photons"),
        (darken, {"read_noise": -1}, "read_noise"),
        (poisson_noise, {"peak": 0}, "peak"),
        (poisson_noise, {"peak": float("nan")}, "peak"),
        (down_up, {"factor": 0.5}, "factor"),
    ],
)
def test_parameter_validation(fn, kwargs, name):
    with pytest.raises(ValueError, match=name):
        fn(_image(), **kwargs)
    expected = "must be a string" if name == "cast" else "must be a (finite )?number"
    with pytest.raises(TypeError, match=f"{name} {expected}"):
        fn(_image(), **{next(iter(kwargs)): "x"} if name != "cast" else {"cast": 3})
