"""Synthetic image degradations: low light, photon noise, lost resolution.

The paper (Sec. 4) builds extra reference conditions by degrading real images: a
learned low-light model for darkening, Poisson noise, and resolution loss. Each
function here takes a uint8 RGB image (H, W, 3) -- or a batch (N, H, W, 3) -- and
returns a new uint8 array of the same shape. Random functions draw from a
``numpy.random.Generator`` seeded by their ``seed`` argument (never global state), so
the same call gives the same result. For a batch the whole batch is drawn from one
generator: image i of a batch is not bit-identical to image i degraded alone.
"""

from __future__ import annotations

import numpy as np

from .._optional import optional_import
from .._validation import check_real, check_seed

__all__ = ["darken", "poisson_noise", "down_up"]

# Rec. 709 / sRGB luminance weights of linear RGB.
_LUMA = np.array([0.2126, 0.7152, 0.0722])

# Relative channel gains (R, G, B) of the colour casts, at strength 1; renormalised to
# keep luminance. "blue": twilight / moonlight (and the eye's blue shift in mesopic
# vision); "warm": sodium and tungsten street lighting.
_CASTS = {
    "blue": np.array([0.55, 0.85, 1.6]),
    "warm": np.array([1.5, 1.0, 0.55]),
    "none": np.array([1.0, 1.0, 1.0]),
}


def _check_image(image, name: str = "image") -> np.ndarray:
    """Return ``image`` as a uint8 array (H, W, 3) or (N, H, W, 3), or raise naming it."""
    if not isinstance(image, np.ndarray):
        raise TypeError(
            f"{name} must be a NumPy uint8 array (H, W, 3) or (N, H, W, 3); "
            f"got a {type(image).__name__}"
        )
    if image.dtype != np.uint8:
        raise TypeError(f"{name} must have dtype uint8; got {image.dtype}")
    if image.ndim not in (3, 4):
        raise ValueError(
            f"{name} must have shape (H, W, 3) or (N, H, W, 3); got {image.ndim}-D shape "
            f"{image.shape}"
        )
    if image.shape[-1] != 3:
        raise ValueError(
            f"{name} must have 3 colour channels in its last axis; got shape {image.shape}"
        )
    if 0 in image.shape:
        raise ValueError(f"{name} is empty: shape {image.shape}")
    return image


def _srgb_to_linear(x: np.ndarray) -> np.ndarray:
    """sRGB-encoded values in [0, 1] -> linear light in [0, 1] (IEC 61966-2-1)."""
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """Linear light in [0, 1] -> sRGB-encoded values in [0, 1]."""
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def _to_uint8(x01: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(x01 * 255.0), 0, 255).astype(np.uint8)


def darken(
    image,
    *,
    seed=0,
    exposure: float = 0.2,
    gamma: float = 1.3,
    cast: str = "blue",
    cast_strength: float = 0.4,
    peak_photons: float = 1000.0,
    read_noise: float = 2.0,
) -> np.ndarray:
    """Simulate the same scene captured in low light (a physically motivated model).

    The paper darkens images with a learned low-light model that is not available
    offline; this is a hand-built camera model instead:

    1. linearise the sRGB pixel values (IEC 61966-2-1 transfer function);
    2. reduce the exposure: multiply linear light by ``exposure``;
    3. apply a tone ``gamma`` to the normalised linear signal (``gamma > 1`` crushes
       shadows and mid-tones further, as a camera's low-light tone curve does);
    4. shift the colour toward the cast of low light (``"blue"``: twilight and
       moonlight; ``"warm"``: sodium street lamps), keeping the luminance;
    5. add sensor noise in the linear domain: shot noise (a Poisson photon count with
       ``peak_photons`` expected photons for white at full exposure, so the darkened
       white receives ``exposure * peak_photons``) and Gaussian read noise of
       ``read_noise`` photo-electrons;
    6. re-encode to sRGB, round and clip to uint8.

    Parameters
    ----------
    image : uint8 array (H, W, 3) or (N, H, W, 3)
        RGB image(s).
    seed : int or numpy.random.SeedSequence
        Seed of the noise generator (``numpy.random.default_rng(seed)``).
    exposure : float in (0, 1]
        Fraction of the original light that reaches the sensor.
    gamma : float > 0
        Exponent applied to the exposure-normalised linear signal.
    cast : {"blue", "warm", "none"}
        Colour cast of the light.
    cast_strength : float in [0, 1]
        0: no cast; 1: the full cast gains.
    peak_photons : float > 0
        Expected photon count of a white pixel at full exposure (sensor well scale).
    read_noise : float >= 0
        Standard deviation of the read noise, in photo-electrons.

    Returns
    -------
    uint8 array of the same shape as ``image``.
    """
    image = _check_image(image)
    exposure = check_real(exposure, "exposure", low=0.0, high=1.0, low_open=True)
    gamma = check_real(gamma, "gamma", low=0.0, low_open=True)
    if not isinstance(cast, str):
        raise TypeError(f"cast must be a string; got {cast!r}")
    if cast not in _CASTS:
        raise ValueError(f"cast must be one of {sorted(_CASTS)}; got {cast!r}")
    cast_strength = check_real(cast_strength, "cast_strength", low=0.0, high=1.0)
    peak_photons = check_real(peak_photons, "peak_photons", low=0.0, low_open=True)
    read_noise = check_real(read_noise, "read_noise", low=0.0)
    rng = np.random.default_rng(check_seed(seed))

    linear = _srgb_to_linear(image.astype(np.float64) / 255.0)
    signal = exposure * linear**gamma  # steps 2-3: exposure, then tone gamma
    gains = 1.0 + cast_strength * (_CASTS[cast] - 1.0)
    gains = gains / (gains @ _LUMA)  # unit luminance gain
    signal = signal * gains  # step 4
    photons = rng.poisson(np.clip(signal, 0.0, None) * peak_photons).astype(np.float64)
    if read_noise > 0:
        photons += rng.normal(0.0, read_noise, size=photons.shape)
    return _to_uint8(_linear_to_srgb(photons / peak_photons))


def poisson_noise(image, *, seed=0, peak: float = 30.0) -> np.ndarray:
    """Photon-count (shot) noise: every pixel becomes a scaled Poisson draw.

    A pixel of value v (0-255) is replaced by ``255 / peak * Poisson(peak * v / 255)``,
    so its mean is kept and its variance is ``255 / peak * v`` (grey levels squared):
    a white pixel collects ``peak`` photons on average. The noise acts on the stored
    (sRGB-encoded) values, as in the denoising literature, and independently per
    channel.

    Parameters
    ----------
    image : uint8 array (H, W, 3) or (N, H, W, 3)
    seed : int or numpy.random.SeedSequence
        Seed of ``numpy.random.default_rng``.
    peak : float > 0
        Expected photon count of a white (255) pixel; lower is noisier.

    Returns
    -------
    uint8 array of the same shape (values clipped to 0-255 after rounding).
    """
    image = _check_image(image)
    peak = check_real(peak, "peak", low=0.0, low_open=True)
    rng = np.random.default_rng(check_seed(seed))
    counts = rng.poisson(image.astype(np.float64) * (peak / 255.0))
    return _to_uint8(counts / peak)


def down_up(image, factor: float = 4.0) -> np.ndarray:
    """Lose resolution: downsample by ``factor`` (area averaging), upsample back (bilinear).

    Parameters
    ----------
    image : uint8 array (H, W, 3) or (N, H, W, 3)
    factor : float >= 1
        Linear downsampling factor; the small image has ``max(1, round(H / factor))``
        x ``max(1, round(W / factor))`` pixels. ``factor=1`` returns a copy.

    Returns
    -------
    uint8 array of the same shape as ``image``.
    """
    cv2 = optional_import("cv2")

    image = _check_image(image)
    factor = check_real(factor, "factor", low=1.0)
    if image.ndim == 4:
        return np.stack([down_up(im, factor) for im in image])
    h, w = image.shape[:2]
    small = (max(1, int(round(w / factor))), max(1, int(round(h / factor))))
    if small == (w, h):
        return image.copy()
    low = cv2.resize(np.ascontiguousarray(image), small, interpolation=cv2.INTER_AREA)
    return cv2.resize(low, (w, h), interpolation=cv2.INTER_LINEAR)
