"""What every conformance feature is made of: the renders of one scene, made once, and what a feature returns.

:class:`Renders` keeps each cgfs, matched and physical render by its scene
and options, so the features of one scene share them (the shadows, acne,
geometry and matched features share the matched r = 0 image, the
reflections feature the matched r = 0..3 images).  A feature is a
:class:`Feature` (its metric, threshold and ``measure`` function); its
``measure`` returns a :class:`Measurement`, and :func:`~.features.check`
makes a :class:`FeatureResult` of it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from cgfs import model
from cgfs.canvas import quantize
from cgfs.options import Lighting, RenderOptions
from cgfs.rendering import render_canvas
from cgfs.scene import AmbientLight, Scene

from .. import chapter_queries, compare

#: The chapter's epsilon, at which cgfs and Mitsuba must agree.
CHAPTER_EPSILON = RenderOptions.shadow_epsilon


#: Samples per pixel of the physical feature.
PHYSICAL_SPP = 64


@dataclass(frozen=True)
class Figure:
    """An 8-bit RGB image of a check, and the caption that says how to read it."""

    image: np.ndarray
    caption: str


@dataclass
class Measurement:
    """What a feature's ``measure`` returns: the value, its evidence and any further conditions."""

    value: float
    details: dict
    figures: dict = field(default_factory=dict)  #: file stem -> :class:`Figure`
    requires: dict = field(default_factory=dict)  #: condition -> bool, all must hold


@dataclass
class FeatureResult:
    """The verdict on one feature of one scene.

    ``comparison`` says how ``value`` meets ``threshold``: ``">="`` or
    ``"<="``.  ``requires`` names further conditions that must all hold for
    a pass.  A feature the scene cannot exercise (shadows without a point or
    directional light) is not ``applicable`` and counts as passed, with the
    reason in ``details``.  ``figures`` maps a file stem to a
    :class:`Figure`; the runner writes them and records their paths.
    """

    metric: str
    value: float
    threshold: float
    comparison: str
    seconds: float
    variant: str
    details: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    requires: dict = field(default_factory=dict)
    applicable: bool = True

    @property
    def passed(self) -> bool:
        if not self.applicable:
            return True
        if not math.isfinite(self.value) or not all(self.requires.values()):
            return False
        return self.value >= self.threshold if self.comparison == ">=" else self.value <= self.threshold


def variant() -> str:
    import mitsuba as mi

    return mi.variant()


class Renders:
    """The images and per-pixel answers the checks of one scene need, each computed once.

    ``cgfs(options)`` is the fast backend's 8-bit image, ``matched(options)``
    the matched reference, ``physical(options, ...)`` the stock render; each
    is kept by its scene and options.  ``queries`` holds cgfs's per-pixel
    decisions (:class:`~cgfs.reference.chapter_queries.ChapterQueries`).
    """

    def __init__(self, scene: Scene, options: RenderOptions):
        self.scene = scene
        self.options = options
        self.queries = chapter_queries.ChapterQueries(scene, options)
        self._kept = {}

    def at(self, recursion_depth: int, **changes) -> RenderOptions:
        """The scene's options at the chapter's epsilon and recursion depth ``r``, with ``changes``."""
        values = {"shadow_epsilon": CHAPTER_EPSILON, "reflection_epsilon": CHAPTER_EPSILON, **changes}
        return replace(self.options, recursion_depth=recursion_depth, **values)

    def _keep(self, key, make):
        if key not in self._kept:
            self._kept[key] = make()
        return self._kept[key]

    def cgfs_canvas(self, options: RenderOptions, scene: Scene | None = None) -> np.ndarray:
        """The fast backend's float canvas (cgfs units)."""
        scene = scene or self.scene
        return self._keep(("cgfs", scene, options), lambda: render_canvas(scene, options, backend="fast"))

    def cgfs(self, options: RenderOptions, scene: Scene | None = None) -> np.ndarray:
        """The fast backend's 8-bit image."""
        return quantize(self.cgfs_canvas(options, scene))

    def matched(self, options: RenderOptions, scene: Scene | None = None):
        from ..matched import render_matched

        scene = scene or self.scene
        return self._keep(("matched", scene, options), lambda: render_matched(scene, options))

    def physical(
        self,
        options: RenderOptions,
        scene: Scene | None = None,
        spp: int = PHYSICAL_SPP,
        max_depth: int | None = None,
        jitter: bool = True,
    ):
        from ..physical import render_physical

        scene = scene or self.scene
        key = ("physical", scene, options, spp, max_depth, jitter)
        return self._keep(key, lambda: render_physical(scene, options, spp=spp, max_depth=max_depth, jitter=jitter))


@dataclass(frozen=True)
class Feature:
    """One checked feature: what is measured, how it must compare, and the measurement."""

    name: str
    metric: str
    threshold: float
    comparison: str
    measure: Callable[..., Measurement]
    #: ``(scene, options)`` -> why the feature cannot be checked there, or ``None`` where it can
    inapplicable: Callable[[Scene, RenderOptions], str | None] = lambda scene, options: None


def without_shadow_rays(scene: Scene, options: RenderOptions) -> str | None:
    if not model.shadows(options):
        return "the scene's model checks no shadows (chapter 2 or 3): no shadow rays to compare"
    if not scene.spheres or all(isinstance(light, AmbientLight) for light in scene.lights):
        return "the scene has no point or directional light (or no sphere): no shadow rays to compare"
    return None


def without_reflections(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is Lighting.NONE or not any(sphere.reflective > 0 for sphere in scene.spheres):
        return "nothing in the scene's model reflects: every recursion limit gives the same image"
    return None


def unlit(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is Lighting.NONE or not scene.lights:
        return "the scene's model is unlit (chapter 2): there is no light transport to compare"
    return None


def lit(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is not Lighting.NONE:
        return "the scene's model is lit: its flat colours are not chapter 2's"
    return None


def unturned(scene: Scene, options: RenderOptions) -> str | None:
    if not model.rotated(scene):
        return "the scene's camera is not turned (no [camera] rotation)"
    return None


def side_by_side(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Two 8-bit images and the heat map of their difference, as one figure."""
    return compare.panels([ours, theirs, compare.difference_heatmap(ours, theirs)])


def share(mask: np.ndarray, where: np.ndarray, empty: float) -> float:
    """The share of ``where``'s pixels in ``mask`` (``empty`` when ``where`` holds none)."""
    return float(mask[where].mean()) if where.any() else empty


def primary_points(scene: Scene, options: RenderOptions, depth: np.ndarray) -> np.ndarray:
    """Primary hit points ``O + t D`` (float64), ``(H, W, 3)``, from CanvasToViewport and ``t``."""
    D = chapter_queries.canvas_directions(scene, options)
    t = np.where(np.isfinite(depth), depth, 0.0)
    return np.asarray(scene.camera_position) + t[:, :, None] * D
