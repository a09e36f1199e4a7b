"""One entry point for rendering: scene + options + backend -> :class:`Rendering`.

Both backends return the same float canvas convention (see
:mod:`cgfs.canvas`); :class:`Rendering` wraps it with its 8-bit
quantization, shows itself inline in Jupyter and converts to numpy.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .canvas import quantize, write_png
from .errors import OptionsError
from .memory import check_render_memory
from .options import RenderOptions, resolve_options
from .scene import Scene
from .scenefile import check_scene

#: The renderers cgfs ships: ``listing`` is the chapter transcribed,
#: ``fast`` its vectorized twin with bit-identical 8-bit output.
BACKENDS = ("fast", "listing")


def render_canvas(
    scene: Scene,
    options: RenderOptions,
    backend: str = "fast",
    progress: Callable[[int, int], None] | None = None,
    listings=None,
) -> np.ndarray:
    """Render ``scene`` with ``backend`` and return the float canvas ``(H, W, 3)``.

    ``listings`` (from :func:`cgfs.teaching.load_submission`) renders with a
    submission's functions in place; it needs the listing backend.  The scene
    is checked by the scene file's rules and the memory the render needs
    against the budget (:mod:`cgfs.memory`) before anything is allocated.
    """
    check_scene(scene)
    if not isinstance(options, RenderOptions):
        raise OptionsError(f"options must be a cgfs RenderOptions, got {type(options).__name__}")
    if backend in BACKENDS:
        check_render_memory(options.width, options.height, len(scene.spheres), backend)
    if listings is not None:
        if backend != "listing":
            raise OptionsError(f"a submission's functions render with the listing backend, not {backend!r}")
        return listings.render(scene, options, progress=progress)
    if backend == "listing":
        from . import listing

        return listing.render(scene, options, progress=progress)
    if backend == "fast":
        from . import fast

        return fast.render(scene, options)
    raise OptionsError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")


@dataclass(frozen=True)
class Rendering:
    """A rendered image, with what produced it.

    ``np.asarray(rendering)`` gives the 8-bit RGB pixels; ``canvas`` holds
    the float values before quantization.  In Jupyter it displays inline.
    """

    scene: Scene
    options: RenderOptions
    backend: str
    canvas: np.ndarray = field(repr=False)
    seconds: float

    @property
    def pixels(self) -> np.ndarray:
        """The 8-bit RGB image, ``(H, W, 3)`` uint8 (see :func:`cgfs.canvas.quantize`)."""
        return quantize(self.canvas)

    def __array__(self, dtype=None, copy=None):
        pixels = self.pixels
        return pixels if dtype is None else pixels.astype(dtype)

    def save(self, path: str | Path) -> Path:
        """Write the image as PNG, atomically; returns the path."""
        return write_png(path, self.pixels)

    def _repr_png_(self) -> bytes:
        from PIL import Image as PILImage

        buffer = io.BytesIO()
        PILImage.fromarray(self.pixels).save(buffer, format="PNG")
        return buffer.getvalue()


def render(
    scene: Scene,
    options: RenderOptions | None = None,
    *,
    backend: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    listings=None,
    **overrides,
) -> Rendering:
    """Render a scene.

    Parameters
    ----------
    scene : Scene
        From :func:`cgfs.load_scene` or built in Python.
    options : RenderOptions, optional
        Complete options; if omitted they are resolved from the scene file's
        defaults and ``overrides`` (e.g. ``recursion_depth=1``).
    backend : {"fast", "listing"}, optional
        Which renderer to use; both give the same 8-bit image.  Default
        ``"fast"``, or ``"listing"`` when ``listings`` is given.
    progress : callable, optional
        ``progress(done, total)``; the listing backend reports per column.
    listings : Listings, optional
        A submission's functions in place of the reference's
        (:func:`cgfs.teaching.load_submission`); implies the listing backend.

    Returns
    -------
    Rendering
    """
    check_scene(scene)
    if options is None:
        options = resolve_options(scene, **overrides)
    elif overrides:
        raise OptionsError("pass either complete options or keyword overrides, not both")
    if backend is None:
        backend = "listing" if listings is not None else "fast"
    start = time.perf_counter()
    canvas = render_canvas(scene, options, backend, progress, listings)
    return Rendering(scene, options, backend, canvas, time.perf_counter() - start)
