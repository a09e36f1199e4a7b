"""The canvas: a float image, its one quantization to bytes, and PNG files.

Every renderer (both cgfs backends and the Mitsuba reference) produces the
same kind of array: shape ``(height, width, 3)``, float64, row 0 at the top,
values in "colour x intensity" units where 255 is full brightness and values
above it are allowed.  :func:`quantize` is the only way that becomes bytes.

PNG files are written by :func:`encode_png`, a few lines over the standard
library's ``zlib``: a render needs no image library, which keeps ``cgfs
render`` quick to start.  Reading goes through Pillow.
"""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from .errors import CgfsError
from .files import check_output, write_atomically


def new_canvas(width: int, height: int) -> np.ndarray:
    """A black float canvas of ``height`` rows and ``width`` columns."""
    return np.zeros((height, width, 3), dtype=np.float64)


def quantize(image: np.ndarray) -> np.ndarray:
    """Float canvas to 8-bit RGB: clamp to [0, 255], round half to even.

    This is what a browser's ``Uint8ClampedArray`` does with the values the
    official demos store in it, so it reproduces their canvases byte for
    byte.  NaN, should one ever appear, becomes 0 as it does there.
    """
    image = np.asarray(image, dtype=np.float64)
    clamped = np.clip(np.nan_to_num(image, nan=0.0), 0.0, 255.0)
    return np.rint(clamped).astype(np.uint8)


#: zlib level of the PNG data.  With the "Up" filter, level 1 writes the
#: 600 x 600 demo in about 5 ms (96 KB); level 6 takes 18 ms for 65 KB.
PNG_COMPRESSION = 1


def encode_png(pixels: np.ndarray) -> bytes:
    """8-bit RGB ``pixels`` ``(H, W, 3)`` as the bytes of a PNG file.

    Every row uses PNG's "Up" filter (the difference from the row above,
    modulo 256), which turns the large flat areas of a render into zeros
    that zlib compresses well.
    """
    pixels = _rgb8(pixels, "encode_png")
    height, width = pixels.shape[:2]
    rows = pixels.reshape(height, width * 3)
    filtered = np.empty((height, width * 3 + 1), dtype=np.uint8)
    filtered[:, 0] = 2  # filter type Up
    filtered[:1, 1:] = rows[:1]  # the row above the first is zeros
    np.subtract(rows[1:], rows[:-1], out=filtered[1:, 1:])  # uint8 arithmetic wraps modulo 256

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)  # 8-bit RGB, no interlace
    return b"".join((
        b"\x89PNG\r\n\x1a\n",
        chunk(b"IHDR", header),
        chunk(b"IDAT", zlib.compress(filtered.tobytes(), PNG_COMPRESSION)),
        chunk(b"IEND", b""),
    ))


def write_png(path: str | Path, pixels: np.ndarray) -> Path:
    """Write 8-bit RGB ``pixels`` to ``path`` as PNG, atomically (see :mod:`cgfs.files`)."""
    pixels = _rgb8(pixels, "write_png")
    path = check_output(path, ".png")
    return write_atomically(path, encode_png(pixels))


def _rgb8(pixels, who: str) -> np.ndarray:
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 3:
        raise ValueError(f"{who} needs an (H, W, 3) uint8 array, got {pixels.dtype} {pixels.shape}")
    return pixels


def read_png(path: str | Path) -> np.ndarray:
    """Read a PNG (or any image Pillow knows) as an ``(H, W, 3)`` uint8 array."""
    from PIL import Image as PILImage, UnidentifiedImageError

    path = Path(path)
    try:
        with PILImage.open(path) as im:
            return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
    except FileNotFoundError:
        raise CgfsError(f"{path}: no such image file") from None
    except (UnidentifiedImageError, OSError) as exc:
        raise CgfsError(f"{path}: not a readable image ({exc.__class__.__name__})") from None
