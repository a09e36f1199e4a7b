"""One entry point for rendering: scene + options + backend -> :class:`Rendering`.

Every backend returns the same float canvas convention (see
:mod:`cgfs.canvas`); :class:`Rendering` wraps it with its 8-bit
quantization, shows itself inline in Jupyter and converts to numpy.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .canvas import encode_png, quantize, write_png
from .errors import OptionsError
from .memory import check_render_memory
from .options import RenderOptions, resolve_options
from .scene import Scene
from .scenefile import check_scene

#: The renderers cgfs ships, all with the same float canvas bit for bit:
#: ``listing`` is the chapters' listings transcribed (:mod:`cgfs.model` picks
#: which chapters); ``compiled`` the same arithmetic as machine code
#: (:mod:`cgfs.compiled`, built once with numba); ``numpy`` the vectorized
#: twin (:mod:`cgfs.fast`); ``fast``, the default, is ``compiled`` where it
#: can run and ``numpy`` elsewhere.
BACKENDS = ("fast", "compiled", "numpy", "listing")


def render_canvas(
    scene: Scene,
    options: RenderOptions,
    backend: str = "fast",
    progress: Callable[[int, int], None] | None = None,
    listings=None,
) -> np.ndarray:
    """Render ``scene`` with ``backend`` and return the float canvas ``(H, W, 3)``.

    ``listings`` (from :func:`cgfs.load_submission`) renders with a
    submission's functions in place; it needs the listing backend.  The scene
    is checked by the scene file's rules and the memory the render needs
    against the budget (:mod:`cgfs.memory`) before anything is allocated.
    """
    check_scene(scene)
    return _render_canvas(scene, options, backend, progress, listings)[0]


def _render_canvas(scene, options, backend, progress, listings=None) -> tuple[np.ndarray, str]:
    """The float canvas and the renderer that made it: ``compiled``, ``numpy`` or ``listing``.

    ``scene`` has passed :func:`check_scene` (each public entry point checks it once, first).
    """
    if not isinstance(options, RenderOptions):
        raise OptionsError(f"options must be a cgfs RenderOptions, got {type(options).__name__}")
    if backend not in BACKENDS:
        raise OptionsError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    check_render_memory(options.width, options.height, len(scene.spheres), backend)
    if listings is not None:
        if backend != "listing":
            raise OptionsError(f"a submission's functions render with the listing backend, not {backend!r}")
        return listings.render(scene, options, progress=progress), "listing"
    if backend == "listing":
        from . import model

        return model.render(scene, options, progress=progress), backend
    if backend in ("fast", "compiled"):
        from . import compiled

        try:
            return compiled.render(scene, options), "compiled"
        except compiled.KernelUnavailable as exc:
            if backend == "compiled":
                raise OptionsError(f"backend 'compiled': {exc}; backend 'numpy' needs only numpy") from None
    from . import fast

    return fast.render(scene, options), "numpy"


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
    renderer: str = ""  #: what ``backend`` ran: ``compiled``, ``numpy`` or ``listing``

    @property
    def backend_label(self) -> str:
        """The backend asked for, and what it ran where they differ: ``fast (compiled)``."""
        return self.backend if self.renderer in ("", self.backend) else f"{self.backend} ({self.renderer})"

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
        return encode_png(self.pixels)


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
    backend : {"fast", "compiled", "numpy", "listing"}, optional
        Which renderer to use; all give the same float canvas.  ``fast``
        (the default) runs ``compiled`` where it can (see :mod:`cgfs.compiled`)
        and ``numpy`` elsewhere; ``Rendering.renderer`` says which ran.
        ``listings`` implies ``listing``.
    progress : callable, optional
        ``progress(done, total)``; the listing backend reports per column.
    listings : Listings, optional
        A submission's functions in place of the reference's
        (:func:`cgfs.load_submission`); implies the listing backend.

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
    canvas, renderer = _render_canvas(scene, options, backend, progress, listings)
    return Rendering(scene, options, backend, canvas, time.perf_counter() - start, renderer)
