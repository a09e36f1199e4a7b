"""Rendering a scene in mode matched: its Mitsuba scene built with the integrator, rendered, read back."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mitsuba as mi
import numpy as np

from cgfs.model import modelled_scene
from cgfs.options import RenderOptions
from cgfs.rendering import Rendering
from cgfs.scene import AmbientLight, Scene

from .. import translate
from .facts import ChapterFacts, PrecisionMeasures, integrator_properties
from .integrator import ChapterIntegrator


def aov_names_for(scene: Scene) -> list[str]:
    """The extra film channels: primary sphere index, primary ``t``, one ``sees`` per light."""
    names = ["sphere", "depth"]
    names += [
        f"sees_{translate.light_key(j)}" for j, light in enumerate(scene.lights) if not isinstance(light, AmbientLight)
    ]
    return names


@dataclass(frozen=True)
class MatchedRender(Rendering):
    """A matched-mode :class:`~cgfs.rendering.Rendering`, with Mitsuba's answers per pixel.

    ``canvas`` is ``(H, W, 3)`` float64 in cgfs units (0..255 colour x
    intensity); ``seconds`` the wall time of ``mi.render`` (and the
    evaluation of its result).

    Attributes
    ----------
    sphere_index : ndarray
        ``(H, W)`` int, the sphere the primary ray hit, -1 for none.
    depth : ndarray
        ``(H, W)`` float64, Mitsuba's primary hit ``t`` (float32 on JIT
        variants, before any refinement) in CanvasToViewport units
        (``t >= 1``), ``inf`` for none.
    sees_light : dict
        Light index -> ``(H, W)`` bool: the primary hit sees that light
        (Mitsuba's visibility query); False where nothing is hit.
    variant : str
        The Mitsuba variant used.
    sensor_to_world : ndarray
        ``(4, 4)``: the camera-to-world transform of the sensor Mitsuba built.
    """

    sphere_index: np.ndarray = field(repr=False, default=None)
    depth: np.ndarray = field(repr=False, default=None)
    sees_light: dict = field(repr=False, default_factory=dict)
    variant: str = ""
    sensor_to_world: np.ndarray = field(repr=False, default=None)


def load_matched_scene(scene: Scene, options: RenderOptions, measures: PrecisionMeasures = PrecisionMeasures()):
    """The Mitsuba scene of the matched mode: its integrator built with the scene's facts and occluders.

    The scene is taken as the options' model sees it (:func:`cgfs.model.modelled_scene`: no
    highlights with diffuse lighting).
    """
    scene = modelled_scene(scene, options)
    occluders = []
    if measures.exclude_origin:
        occluders = [mi.load_dict(translate.occluder_dict(scene, skip=k)) for k in range(len(scene.spheres))]
    props = mi.Properties()
    for key, value in integrator_properties(options, measures).items():
        props[key] = value
    integrator = ChapterIntegrator(props, ChapterFacts.of(scene, options), occluders)
    return mi.load_dict(translate.scene_dict(scene, options, integrator))


def render_matched(
    scene: Scene,
    options: RenderOptions,
    measures: PrecisionMeasures = PrecisionMeasures(),
    mitsuba_scene=None,
) -> MatchedRender:
    """Render ``scene`` in the matched mode on the active Mitsuba variant.

    ``mitsuba_scene`` may pass a scene already loaded by
    :func:`load_matched_scene` with the same arguments (the benchmark does,
    to time the render alone).
    """
    if mitsuba_scene is None:
        mitsuba_scene = load_matched_scene(scene, options, measures)
    start = time.perf_counter()
    channels = np.array(mi.render(mitsuba_scene, spp=1, seed=0), dtype=np.float64)
    seconds = time.perf_counter() - start
    aov = {name: channels[:, :, 3 + i] for i, name in enumerate(aov_names_for(scene))}
    sphere_index = np.rint(aov["sphere"]).astype(int)
    sees = {
        j: aov[f"sees_{translate.light_key(j)}"] > 0.5
        for j, light in enumerate(scene.lights)
        if not isinstance(light, AmbientLight)
    }
    return MatchedRender(
        scene=scene,
        options=options,
        backend="mitsuba-matched",
        canvas=channels[:, :, :3],
        seconds=seconds,
        sphere_index=sphere_index,
        depth=np.where(sphere_index >= 0, aov["depth"], np.inf),
        sees_light=sees,
        variant=mi.variant(),
        sensor_to_world=_sensor_to_world(mitsuba_scene),
    )


def _sensor_to_world(mitsuba_scene) -> np.ndarray:
    """The ``(4, 4)`` camera-to-world matrix of the scene's sensor, as Mitsuba holds it."""
    matrix = mitsuba_scene.sensors()[0].world_transform().matrix
    return np.array(matrix, dtype=np.float64).reshape(-1, 4, 4)[0]
