"""Mode ``physical``: the scene rendered by stock Mitsuba plugins only.

The translation of :mod:`cgfs.reference.translate` (``point``,
``directional``, ``diffuse``, ``conductor``, ``blendbsdf``, ambient as a
``constant`` environment) with Mitsuba's ``path`` integrator at
``max_depth = r + 2`` (depth 1 sees emitters, depth 2 adds direct light, each
further one a bounce: ``r`` mirror bounces then still end in direct light).
Nothing of the chapter's model is imitated, so the image shows where that
model departs from light transport: :func:`difference_studies` isolates each
departure in turn, one figure per difference.

The background: stock Mitsuba has no "colour of escaping rays" separate
from the lighting; rays that escape see the constant environment, i.e. the
ambient radiance (grey 0.2 for the shipped scenes), not the scene's
background colour.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, DirectionalLight, PointLight, Scene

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
    return translate.scene_dict(scene, options, integrator, spp=spp, jitter=jitter)


def render_physical(
    scene: Scene,
    options: RenderOptions,
    spp: int = DEFAULT_SPP,
    seed: int = 0,
    max_depth: int | None = None,
    jitter: bool = True,
) -> tuple[np.ndarray, float]:
    """Render with stock plugins; returns the float canvas in cgfs units and the seconds taken."""
    import mitsuba as mi

    mitsuba_scene = mi.load_dict(physical_scene_dict(scene, options, spp=spp, max_depth=max_depth, jitter=jitter))
    start = time.perf_counter()
    image = np.array(mi.render(mitsuba_scene, spp=spp, seed=seed), dtype=np.float64)
    return image[:, :, :3] * 255.0, time.perf_counter() - start


# ---- The differences, each isolated ----


@dataclass(frozen=True)
class DifferenceStudy:
    """One way the chapter's model departs from light transport, shown.

    Attributes
    ----------
    name : str
        Short identifier (``falloff``, ``one_over_pi``, ``phong_lobe``,
        ``ambient_occlusion``, ``indirect_light``).
    claim : str
        What the study demonstrates, in one sentence.
    metric : str
        What ``value`` measures.
    value : float
        The measurement.
    expected : str
        What the value should be if the claim holds.
    holds : bool
        Whether it does.
    left, right : ndarray
        The two float canvases compared (cgfs units); ``left`` is the
        chapter's model (matched mode) or the simpler physical render,
        ``right`` the physical one.
    """

    name: str
    claim: str
    metric: str
    value: float
    expected: str
    holds: bool
    left: np.ndarray
    right: np.ndarray


def _only(scene: Scene, *kinds, specular: bool = False, reflective: bool = False) -> Scene:
    """``scene`` with only lights of ``kinds``, and optionally no highlights or mirrors."""
    spheres = tuple(
        replace(s, specular=s.specular if specular else -1.0, reflective=s.reflective if reflective else 0.0)
        for s in scene.spheres
    )
    lights = tuple(light for light in scene.lights if isinstance(light, kinds))
    return replace(scene, spheres=spheres, lights=lights)


def difference_studies(scene: Scene, options: RenderOptions, spp: int = DEFAULT_SPP) -> list[DifferenceStudy]:
    """Isolate each difference between the chapter's model and the physical render.

    Every study renders a reduced version of ``scene`` twice, so that exactly
    one difference separates the two images, and measures it:

    ``falloff``
        Point light only, matte, no mirrors.  Physical / matched must equal
        ``1 / d^2`` (``d`` the distance to the light), pixel by pixel.
    ``one_over_pi``
        Directional light only, matte.  With ``E = pi i`` the physical
        render equals the chapter's; with ``E = i`` it is ``1/pi`` of it.
    ``phong_lobe``
        Directional light only, with highlights in the matched mode: inside
        the highlights the difference is the Phong term, which no stock BSDF
        has.
    ``ambient_occlusion``
        Ambient only, matte.  The chapter adds it everywhere; the constant
        environment reaches a point only through the unoccluded part of its
        hemisphere, so the ratio is below 1 near contacts and under spheres.
    ``indirect_light``
        All lights, matte, physical with ``max_depth = 2`` (direct light
        only) against ``max_depth = 5``: the difference is interreflection.
    """
    from .matched import render_matched

    opts0 = replace(options, recursion_depth=0)
    studies = []

    # ---- Falloff: the point light's 1 / d^2 ----
    point_lights = [light for light in scene.lights if isinstance(light, PointLight)]
    if point_lights:
        reduced = _only(scene, PointLight)
        reduced = replace(reduced, lights=(point_lights[0],), background=(0.0, 0.0, 0.0))
        matched = render_matched(reduced, opts0)
        physical, _ = render_physical(reduced, opts0, spp=1, max_depth=2, jitter=False)
        P = _primary_points(scene, opts0, matched.depth)
        d2 = np.sum((P - np.asarray(point_lights[0].position)) ** 2, axis=2)
        lit = (matched.sphere_index >= 0) & (matched.canvas.max(axis=2) > 20.0)
        ratio = physical.max(axis=2)[lit] / matched.canvas.max(axis=2)[lit]
        error = float(np.median(np.abs(ratio * d2[lit] - 1.0))) if lit.any() else float("nan")
        studies.append(
            DifferenceStudy(
                "falloff",
                "a Mitsuba point light dims as 1/d^2; the chapter's does not dim at all",
                "median |physical/matched * d^2 - 1| over lit pixels",
                error,
                "< 1e-3",
                bool(error < 1e-3),
                matched.canvas,
                physical,
            )
        )

    # ---- 1/pi: E = pi i cancels the Lambertian 1/pi ----
    if any(isinstance(light, DirectionalLight) for light in scene.lights):
        reduced = replace(_only(scene, DirectionalLight), background=(0.0, 0.0, 0.0))
        matched = render_matched(reduced, opts0)
        physical, _ = render_physical(reduced, opts0, spp=1, max_depth=2, jitter=False)
        unscaled = physical / np.pi  # what E = i (no pi) would give: linear in E
        lit = (matched.sphere_index >= 0) & (matched.canvas.max(axis=2) > 20.0)
        ratio_pi = (
            float(np.median(physical.max(axis=2)[lit] / matched.canvas.max(axis=2)[lit])) if lit.any() else float("nan")
        )
        studies.append(
            DifferenceStudy(
                "one_over_pi",
                "a diffuse BSDF returns rho/pi; with irradiance E = pi i the physical render equals the chapter's",
                "median physical/matched over lit pixels (E = pi i)",
                ratio_pi,
                "1 +- 1e-3 (E = i would give 1/pi = 0.318)",
                bool(abs(ratio_pi - 1.0) < 1e-3),
                unscaled,
                physical,
            )
        )

        # ---- Phong lobe: no stock counterpart ----
        with_phong = replace(_only(scene, DirectionalLight, specular=True), background=(0.0, 0.0, 0.0))
        matched_phong = render_matched(with_phong, opts0)
        phong_term = (matched_phong.canvas - matched.canvas).max(axis=2)
        unexplained = (matched_phong.canvas - physical).max(axis=2) - phong_term
        highlight = phong_term > 8.0
        residual = (
            float(np.median(np.abs(unexplained[highlight]) / phong_term[highlight]))
            if highlight.any()
            else float("nan")
        )
        studies.append(
            DifferenceStudy(
                "phong_lobe",
                "the chapter's highlight has no stock BSDF: "
                "in the highlights, matched minus physical is the Phong term",
                "median |(matched - physical) - Phong term| / Phong term over highlight pixels",
                residual,
                "< 1e-3",
                bool(residual < 1e-3),
                matched_phong.canvas,
                physical,
            )
        )

    # ---- Ambient: added everywhere vs occlusion-weighted ----
    if any(isinstance(light, AmbientLight) for light in scene.lights):
        # The sky: escaping rays see the environment in Mitsuba, so let the
        # matched render's background be that radiance too; the figure then
        # shows occlusion alone.
        sky = min(255.0, 255.0 * sum(light.intensity for light in scene.lights if isinstance(light, AmbientLight)))
        reduced = replace(_only(scene, AmbientLight), background=(sky, sky, sky))
        matched = render_matched(reduced, opts0)
        physical, _ = render_physical(reduced, opts0, spp=spp, max_depth=2)
        hit = (matched.sphere_index >= 0) & (matched.canvas.max(axis=2) > 1.0)
        ratio = physical.max(axis=2)[hit] / matched.canvas.max(axis=2)[hit]
        low, high = np.percentile(ratio, [5, 99]) if hit.any() else (float("nan"), float("nan"))
        studies.append(
            DifferenceStudy(
                "ambient_occlusion",
                "a constant environment lights a point only through its unoccluded hemisphere",
                "5th percentile of physical/matched over hit pixels (99th in the expectation)",
                float(low),
                f"< 0.7 (contacts, undersides), never above 1 (99th percentile {high:.3f} < 1.1)",
                bool(low < 0.7 and high < 1.1),
                matched.canvas,
                physical,
            )
        )

    # ---- Indirect light: interreflection between matte spheres ----
    reduced = _only(scene, AmbientLight, PointLight, DirectionalLight)
    direct, _ = render_physical(reduced, opts0, spp=spp, max_depth=2)
    bounced, _ = render_physical(reduced, opts0, spp=spp, max_depth=5)
    gain = float(np.mean(bounced) / max(np.mean(direct), 1e-9) - 1.0)
    studies.append(
        DifferenceStudy(
            "indirect_light",
            "light bounces between surfaces; the chapter counts only direct light (and ambient for the rest)",
            "mean brightness gain from max_depth 2 to 5",
            gain,
            "> 0.01",
            bool(gain > 0.01),
            direct,
            bounced,
        )
    )
    return studies


def _primary_points(scene: Scene, options: RenderOptions, depth: np.ndarray) -> np.ndarray:
    """Primary hit points ``O + t D`` (float64), ``(H, W, 3)``, from CanvasToViewport and ``t``."""
    from .chapter_queries import canvas_directions

    D = canvas_directions(scene, options)
    t = np.where(np.isfinite(depth), depth, 0.0)
    return np.asarray(scene.camera_position) + t[:, :, None] * D
