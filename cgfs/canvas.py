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
    pixels = _rgb8_array(pixels, "encode_png")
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
    pixels = _rgb8_array(pixels, "write_png")
    path = check_output(path, ".png")
    return write_atomically(path, encode_png(pixels))


def _rgb8_array(pixels, who: str) -> np.ndarray:
    """``pixels`` as an array, if it is 8-bit RGB ``(H, W, 3)``; else a ValueError naming ``who``."""
    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 3:
        raise ValueError(f"{who} needs an (H, W, 3) uint8 array, got {pixels.dtype} {pixels.shape}")
    return pixels


def read_png(path: str | Path, max_pixels: int | None = None) -> np.ndarray:
    """Read a PNG (or any image Pillow knows) as an ``(H, W, 3)`` uint8 array.

    Grey and palette images become RGB; 16-bit channels are scaled to 8 bits
    (``round(v * 255 / 65535)``), not clipped.  An alpha channel is accepted
    only where every pixel is opaque: dropping real transparency would change
    what the image shows.  ``max_pixels`` refuses larger images before their
    pixels are decoded.  Every problem is a one-line :class:`CgfsError`.
    """
    import warnings

    from PIL import Image as PILImage
    from PIL import UnidentifiedImageError

    path = Path(path)
    try:
        if path.exists() and not path.is_dir() and not path.is_file():  # a FIFO would block, a device never end
            raise CgfsError(f"{path}: not a regular file; cgfs reads images from ordinary files only")
        with warnings.catch_warnings():
            warnings.simplefilter("error", PILImage.DecompressionBombWarning)
            with PILImage.open(path) as im:
                width, height = im.size
                if max_pixels is not None and width * height > max_pixels:
                    raise CgfsError(
                        f"{path}: {width} x {height} pixels is more than the {max_pixels:,} "
                        "that fit the memory budget (CGFS_MEMORY_BUDGET)"
                    )
                return _rgb8(im, path)
    except FileNotFoundError:
        raise CgfsError(f"{path}: no such image file") from None
    except IsADirectoryError:
        raise CgfsError(f"{path}: is a folder, not an image file") from None
    except (PILImage.DecompressionBombError, PILImage.DecompressionBombWarning):
        raise CgfsError(f"{path}: too many pixels to read safely (Pillow's decompression-bomb limit)") from None
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise CgfsError(f"{path}: not a readable image ({exc.__class__.__name__})") from None


def _rgb8(im, path: Path) -> np.ndarray:
    """An open Pillow image as 8-bit RGB, scaling 16-bit grey and refusing real transparency."""
    if im.mode.startswith("I;16") or im.mode == "I":
        values = np.asarray(im).astype(np.int64)
        if values.size and (values.min() < 0 or values.max() > 65535):
            raise CgfsError(f"{path}: {im.mode} pixels outside 0..65535; only 8- and 16-bit images are read")
        grey = np.rint(values * (255 / 65535)).astype(np.uint8)
        return np.repeat(grey[:, :, None], 3, axis=2)
    if im.mode not in ("1", "L", "P", "RGB", "RGBA", "LA", "PA", "RGBX", "CMYK", "YCbCr"):
        raise CgfsError(f"{path}: pixel format {im.mode} is not read; save it as 8- or 16-bit RGB or grey")
    if im.mode in ("RGBA", "LA", "PA") or "transparency" in im.info:
        rgba = np.asarray(im.convert("RGBA"))
        transparent = int(np.count_nonzero(rgba[:, :, 3] != 255))
        if transparent:
            raise CgfsError(
                f"{path}: {transparent:,} pixels are not opaque; cgfs compares opaque RGB images "
                "(flatten the alpha channel first)"
            )
        return np.ascontiguousarray(rgba[:, :, :3])
    return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
