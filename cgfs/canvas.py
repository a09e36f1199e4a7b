"""The canvas: a float image, its one quantization to bytes, and PNG files.

Every renderer (both cgfs backends and the Mitsuba reference) produces the
same kind of array: shape ``(height, width, 3)``, float64, row 0 at the top,
values in "colour x intensity" units where 255 is full brightness and values
above it are allowed.  :func:`quantize` is the only way that becomes bytes.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .errors import CgfsError
from .files import check_output, write_atomically


def new_canvas(width: int, height: int) -> np.ndarray:
    """A black float canvas of ``height`` rows and ``width`` columns."""
    return np.zeros((height, width, 3), dtype=np.float64)


def row_to_canvas_y(row, height: int):
    """Screen row (0 at the top) to canvas ``y`` (0 in the middle, up), and back.

    PutPixel's ``row = Ch/2 - y - 1`` solved for ``y`` is the same
    expression, ``y = Ch/2 - row - 1``: the mapping is its own inverse, so
    this one function serves both directions.  Works on numbers and arrays.
    """
    return height / 2 - row - 1


def quantize(image: np.ndarray) -> np.ndarray:
    """Float canvas to 8-bit RGB: clamp to [0, 255], round half to even.

    This is what a browser's ``Uint8ClampedArray`` does with the values the
    official demos store in it, so it reproduces their canvases byte for
    byte.  NaN, should one ever appear, becomes 0 as it does there.
    """
    image = np.asarray(image, dtype=np.float64)
    clamped = np.clip(np.nan_to_num(image, nan=0.0), 0.0, 255.0)
    return np.rint(clamped).astype(np.uint8)


def write_png(path: str | Path, pixels: np.ndarray) -> Path:
    """Write 8-bit RGB ``pixels`` to ``path`` as PNG, atomically (see :mod:`cgfs.files`)."""
    from PIL import Image as PILImage

    pixels = np.asarray(pixels)
    if pixels.dtype != np.uint8 or pixels.ndim != 3 or pixels.shape[2] != 3:
        raise ValueError(f"write_png needs an (H, W, 3) uint8 array, got {pixels.dtype} {pixels.shape}")
    path = check_output(path, ".png")
    buffer = io.BytesIO()
    PILImage.fromarray(pixels).save(buffer, format="PNG")
    return write_atomically(path, buffer.getvalue())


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
