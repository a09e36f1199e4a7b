"""Comparing two 8-bit images: SSIM, a difference heatmap, figure panels.

Plain functions over ``(H, W, 3)`` uint8 arrays, as produced by
:func:`cgfs.canvas.quantize` (or read by :func:`cgfs.canvas.read_png`).
SSIM is scikit-image's ``structural_similarity`` with the settings the
project fixes once, here: ``channel_axis=2``, ``data_range=255``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cgfs.errors import CgfsError

#: SSIM settings used everywhere in the cross-check.
SSIM_SETTINGS = {"channel_axis": 2, "data_range": 255}
#: Smallest side SSIM's default 7 x 7 window accepts.
MIN_SSIM_SIDE = 7
#: Bytes per pixel that comparing two images and drawing their heatmap needs
#: (measured with tracemalloc: 174 at 1000 x 1000).
COMPARE_PIXEL_BYTES = 200


@dataclass(frozen=True)
class Comparison:
    """The numbers :func:`compare_images` reports.

    Attributes
    ----------
    ssim : float
        Mean structural similarity, 1 for identical images.
    ssim_map : ndarray
        ``(H, W)`` per-pixel SSIM (averaged over channels).
    max_abs_difference : int
        Largest channel difference, 0..255.
    mean_abs_difference : float
        Mean over pixels and channels of ``|a - b|``.
    share_differing : float
        Share of pixels where any channel differs.
    """

    ssim: float
    ssim_map: np.ndarray
    max_abs_difference: int
    mean_abs_difference: float
    share_differing: float

    def summary(self) -> dict:
        """The scalar fields as a JSON-ready dict."""
        return {
            "ssim": self.ssim,
            "max_abs_difference": self.max_abs_difference,
            "mean_abs_difference": self.mean_abs_difference,
            "share_differing": self.share_differing,
        }


def read_image(path) -> np.ndarray:
    """An image file as ``(H, W, 3)`` uint8 for comparison; refused up front if comparing it would
    need more than the memory budget (:func:`cgfs.memory.memory_budget`)."""
    from cgfs.canvas import read_png
    from cgfs.memory import memory_budget

    return read_png(path, max_pixels=memory_budget() // COMPARE_PIXEL_BYTES)


def check_pair(a: np.ndarray, b: np.ndarray, names=("first image", "second image")) -> None:
    """Raise :class:`CgfsError` unless ``a`` and ``b`` are comparable 8-bit RGB images."""
    for image, name in zip((a, b), names):
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise CgfsError(f"{name}: needs 8-bit RGB pixels, got {image.dtype} {image.shape}")
        if min(image.shape[:2]) < MIN_SSIM_SIDE:
            raise CgfsError(
                f"{name}: {image.shape[1]} x {image.shape[0]} is too small for SSIM "
                f"(at least {MIN_SSIM_SIDE} x {MIN_SSIM_SIDE})"
            )
    if a.shape != b.shape:
        raise CgfsError(
            f"{names[0]} is {a.shape[1]} x {a.shape[0]} but {names[1]} is {b.shape[1]} x {b.shape[0]}; "
            "compare images of the same size"
        )


def ssim(a: np.ndarray, b: np.ndarray) -> float:
    """SSIM of two 8-bit RGB images with the project's settings."""
    from skimage.metrics import structural_similarity

    return float(structural_similarity(a, b, **SSIM_SETTINGS))


def compare_images(a: np.ndarray, b: np.ndarray, names=("first image", "second image")) -> Comparison:
    """SSIM, its map, and plain difference statistics of ``a`` against ``b``."""
    from skimage.metrics import structural_similarity

    check_pair(a, b, names)
    value, full = structural_similarity(a, b, full=True, **SSIM_SETTINGS)
    difference = np.abs(a.astype(np.int16) - b.astype(np.int16))
    return Comparison(
        ssim=float(value),
        ssim_map=full.mean(axis=2),
        max_abs_difference=int(difference.max()),
        mean_abs_difference=float(difference.mean()),
        share_differing=float(np.mean(difference.max(axis=2) > 0)),
    )


def heat_colors(values: np.ndarray) -> np.ndarray:
    """Map ``values`` in [0, 1] to a black - red - yellow - white ramp, ``(..., 3)`` uint8."""
    v = np.clip(np.nan_to_num(values, nan=0.0), 0.0, 1.0)
    rgb = np.stack([np.clip(3 * v, 0, 1), np.clip(3 * v - 1, 0, 1), np.clip(3 * v - 2, 0, 1)], axis=-1)
    return np.rint(rgb * 255).astype(np.uint8)


def difference_heatmap(a: np.ndarray, b: np.ndarray, full_scale: int | None = None) -> np.ndarray:
    """Per-pixel largest channel difference as a heat image.

    ``full_scale`` is the difference shown white (default: the image's own
    maximum, at least 1), so that small residuals stay visible.
    """
    difference = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2).astype(np.float64)
    scale = full_scale if full_scale is not None else max(float(difference.max()), 1.0)
    return heat_colors(difference / scale)


def mask_image(mask: np.ndarray) -> np.ndarray:
    """A boolean ``(H, W)`` mask as white-on-black RGB."""
    return np.repeat((np.asarray(mask, dtype=bool)[:, :, None] * 255).astype(np.uint8), 3, axis=2)


def mask_agreement_image(cgfs_mask: np.ndarray, other_mask: np.ndarray, considered: np.ndarray) -> np.ndarray:
    """Two masks in one picture: both true white, both false dark grey,
    only cgfs red, only the other cyan, not considered black."""
    image = np.zeros(cgfs_mask.shape + (3,), dtype=np.uint8)
    image[considered & cgfs_mask & other_mask] = (255, 255, 255)
    image[considered & ~cgfs_mask & ~other_mask] = (60, 60, 60)
    image[considered & cgfs_mask & ~other_mask] = (255, 0, 0)
    image[considered & ~cgfs_mask & other_mask] = (0, 255, 255)
    return image


def panels(images, gap: int = 4) -> np.ndarray:
    """Images of equal height side by side with a black gap: one figure."""
    images = [np.asarray(image, dtype=np.uint8) for image in images]
    height = max(image.shape[0] for image in images)
    parts = []
    for i, image in enumerate(images):
        if image.shape[0] < height:
            pad = np.zeros((height - image.shape[0],) + image.shape[1:], dtype=np.uint8)
            image = np.concatenate([image, pad], axis=0)
        if i:
            parts.append(np.zeros((height, gap, 3), dtype=np.uint8))
        parts.append(image)
    return np.concatenate(parts, axis=1)
