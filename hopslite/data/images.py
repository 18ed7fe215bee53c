"""Image files of a dataset: PNG and JPEG headers checked, then decoded to RGB.

:func:`decode_image` reads one file as an (H, W, 3) uint8 RGB array. The header is read
first, from the bytes alone: a file that is neither a PNG nor a JPEG, or whose header
claims more than :data:`MAX_IMAGE_PIXELS` pixels, is refused with a ValueError naming
it before the decoder allocates anything. Decoding needs OpenCV (the ``features``
extra).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._optional import optional_import

__all__ = ["MAX_IMAGE_PIXELS", "decode_image"]

#: Largest image (width x height) the loader decodes; larger headers are refused.
MAX_IMAGE_PIXELS = 2**26


def _header_size(buf: np.ndarray) -> tuple[str, int, int] | None:
    """(format, width, height) from a PNG or JPEG header, or None if neither."""
    data = buf[: 1 << 16].tobytes()
    if data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) >= 24 and data[12:16] == b"IHDR":
        return "PNG", int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    if data[:2] != b"\xff\xd8":
        return None
    i = 2
    data = buf.tobytes() if buf.size > len(data) else data  # markers may run past 64 KiB
    while i + 4 <= len(data):
        if data[i] != 0xFF:
            return "JPEG", 0, 0  # not a marker: let the decoder judge
        marker = data[i + 1]
        if marker == 0xFF:
            i += 1
            continue
        if marker in (0xD8, 0x01) or 0xD0 <= marker <= 0xD7:
            i += 2
            continue
        length = int.from_bytes(data[i + 2 : i + 4], "big")
        if marker in (
            0xC0,
            0xC1,
            0xC2,
            0xC3,
            0xC5,
            0xC6,
            0xC7,
            0xC9,
            0xCA,
            0xCB,
            0xCD,
            0xCE,
            0xCF,
        ):
            if i + 9 > len(data):
                break
            height = int.from_bytes(data[i + 5 : i + 7], "big")
            width = int.from_bytes(data[i + 7 : i + 9], "big")
            return "JPEG", width, height
        if marker == 0xDA or length < 2:
            break
        i += 2 + length
    return "JPEG", 0, 0


def decode_image(path: Path) -> np.ndarray:
    """Read one image as RGB uint8 (H, W, 3); greyscale becomes 3 equal channels.

    The header is checked first: a file that is not a PNG or JPEG, or whose header
    claims more than :data:`MAX_IMAGE_PIXELS` pixels, is refused before any large
    allocation. Every failure is a ValueError naming the file.
    """
    cv2 = optional_import("cv2")

    try:
        buf = np.fromfile(path, dtype=np.uint8)
    except OSError as exc:
        raise ValueError(f"cannot read image {path}: {exc}") from None
    if buf.size:
        header = _header_size(buf)
        if header is None:
            raise ValueError(f"cannot decode image {path}: not a PNG or JPEG file")
        fmt, width, height = header
        if width * height > MAX_IMAGE_PIXELS:
            raise ValueError(
                f"image {path}: its {fmt} header claims {width} x {height} pixels, more than "
                f"the loader's limit of {MAX_IMAGE_PIXELS} (hopslite.data.images.MAX_IMAGE_PIXELS)"
            )
    try:
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR) if buf.size else None
    except cv2.error as exc:
        raise ValueError(
            f"cannot decode image {path}: {str(exc).strip().splitlines()[-1]}"
        ) from None
    if img is None:
        raise ValueError(f"cannot decode image {path} (corrupt, empty or not an image)")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
