"""Mode ``physical``: the scene rendered by stock Mitsuba plugins only.

The translation of :mod:`cgfs.reference.translate` (``point``,
``directional``, ``diffuse``, ``conductor``, ``blendbsdf``, ambient as a
``constant`` environment) with Mitsuba's ``path`` integrator at
``max_depth = r + 2`` (depth 1 sees emitters, depth 2 adds direct light, each
further one a bounce: ``r`` mirror bounces then still end in direct light).
Nothing of the chapter's model is imitated, so the image shows where that
model departs from light transport; the conformance check isolates each
departure in turn (:func:`cgfs.reference.conformance.difference_studies`).

The background: stock Mitsuba has no "colour of escaping rays" separate
from the lighting; rays that escape see the constant environment, i.e. the
ambient radiance (grey 0.2 for the shipped scenes), not the scene's
background colour.
"""

from __future__ import annotations

import time

import numpy as np

from cgfs.options import RenderOptions
from cgfs.rendering import Rendering
from cgfs.scene import Scene

from . import translate

#: Samples per pixel of the physical mode unless told otherwise.
DEFAULT_SPP = 64


def integrator_dict(options: RenderOptions) -> dict:
    """Mitsuba's ``path`` integrator with ``max_depth = r + 2``."""
    return {"type": "path", "max_depth": int(options.recursion_depth) + 2, "hide_emitters": False}


def physical_scene_dict(
    scene: Scene, options: RenderOptions, spp: int = DEFAULT_SPP, max_depth: int | None = None, jitter: bool = True
) -> dict:
    """The stock-plugin Mitsuba scene dictionary of the physical mode.

    ``jitter=False`` with ``spp=1`` traces the pixel-corner rays only
    (deterministic; exact for delta lights and matte surfaces).
    """
    integrator = integrator_dict(options)
    if max_depth is not None:
        integrator["max_depth"] = max_depth
    if (
        translate.pixel_aspect(scene, options) != 1.0
    ):  # non-square pixels: the stock integrator, given CanvasToViewport's rays
        from .pixels import stretch_dict

        integrator = stretch_dict(integrator, scene, options)
    return translate.scene_dict(scene, options, integrator, spp=spp, jitter=jitter)


def render_physical(
    scene: Scene,
    options: RenderOptions,
    spp: int = DEFAULT_SPP,
    seed: int = 0,
    max_depth: int | None = None,
    jitter: bool = True,
) -> Rendering:
    """Render with stock plugins: a :class:`~cgfs.rendering.Rendering` whose canvas is in cgfs units."""
    import mitsuba as mi

    mitsuba_scene = mi.load_dict(physical_scene_dict(scene, options, spp=spp, max_depth=max_depth, jitter=jitter))
    start = time.perf_counter()
    image = np.array(mi.render(mitsuba_scene, spp=spp, seed=seed), dtype=np.float64)
    return Rendering(scene, options, "mitsuba-physical", image[:, :, :3] * 255.0, time.perf_counter() - start)
