"""The difference studies: each way the chapter's model departs from light transport, isolated and measured.

A study renders a reduced version of the scene twice, so that exactly one
difference separates the two images, and measures it against a
:class:`Bound`.  Each is one function registered with :func:`study`
(:data:`STUDIES`), as each feature is one entry of
:data:`~.features.FEATURES`:

``falloff``
    Point light only, matte, no mirrors.  Physical / matched must equal
    ``1 / d^2`` (``d`` the distance to the light), pixel by pixel.
``one_over_pi``
    Directional light only, matte.  With ``E = pi i`` the physical render
    equals the chapter's; with ``E = i`` it is ``1/pi`` of it.
``phong_lobe``
    Directional light only, with highlights in the matched mode: inside the
    highlights the difference is the Phong term, which no stock BSDF has.
``ambient_occlusion``
    Ambient only, matte.  The chapter adds it everywhere; the constant
    environment reaches a point only through the unoccluded part of its
    hemisphere, so the ratio is below 1 near contacts and under spheres.
``indirect_light``
    All lights, matte, physical with ``max_depth = 2`` (direct light only)
    against ``max_depth = 5``: the difference is interreflection.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from cgfs.options import Lighting, RenderOptions
from cgfs.scene import NO_SPECULAR, AmbientLight, DirectionalLight, PointLight, Scene

from .framework import PHYSICAL_SPP, Renders, primary_points

#: The physical studies' bounds and pixel levels, named once: each study's verdict and the words
#: that state what it expects are both made from these (:class:`Bound`).
STUDY_TOLERANCE = 1e-3  #: falloff, 1/pi and Phong residuals


STUDY_LIT_LEVELS_MIN = 20.0  #: a pixel counts as lit from this many 8-bit levels (matched, cgfs units)


STUDY_HIGHLIGHT_LEVELS_MIN = 8.0  #: the Phong study's highlights: worth at least this many levels


STUDY_HIT_LEVELS_MIN = 1.0  #: the ambient study's hit pixels: brighter than this


OCCLUDED_AMBIENT_MAX = 0.7  #: the 5th percentile of physical / matched ambient lies below ...


AMBIENT_NEVER_ABOVE = 1.1  #: ... and its 99th percentile below this: occlusion only ever takes light away


INDIRECT_GAIN_MIN = 0.01  #: interreflection brightens the matte scene by more than this


@dataclass(frozen=True)
class Bound:
    """What a study's measurement must be: below, above, or within ``tolerance`` of ``around``.

    The verdict (:meth:`holds`) and the words (:meth:`text`) come from the
    same numbers.  A NaN (nothing to measure) never holds.
    """

    below: float | None = None
    above: float | None = None
    around: float | None = None  #: with ``tolerance``: ``|value - around| < tolerance``
    tolerance: float | None = None

    def holds(self, value: float) -> bool:
        if self.around is not None:
            return bool(abs(value - self.around) < self.tolerance)
        return bool((self.below is None or value < self.below) and (self.above is None or value > self.above))

    def text(self) -> str:
        if self.around is not None:
            return f"{self.around:g} +- {self.tolerance:g}"
        limits = (("<", self.below), (">", self.above))
        return " and ".join(f"{sign} {bound:g}" for sign, bound in limits if bound is not None)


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
    bound : Bound
        What ``value`` must be if the claim holds.
    left, right : ndarray
        The two float canvases compared (cgfs units); ``left`` is the
        chapter's model (matched mode) or the simpler physical render,
        ``right`` the physical one.
    panels : str
        What ``left`` and ``right`` are, for the figure's caption.
    also : tuple
        Further conditions, ``(what, value, Bound)`` each, that must hold too.
    note : str
        Words added to what is expected (for example what the value would be otherwise).
    """

    name: str
    claim: str
    metric: str
    value: float
    bound: Bound
    left: np.ndarray
    right: np.ndarray
    panels: str = ""
    also: tuple = ()
    note: str = ""

    @property
    def holds(self) -> bool:
        return self.bound.holds(self.value) and all(bound.holds(value) for _, value, bound in self.also)

    @property
    def expected(self) -> str:
        parts = [self.bound.text()] + [f"{what} {value:.3f} {bound.text()}" for what, value, bound in self.also]
        return "; ".join(parts) + (f" {self.note}" if self.note else "")

    def record(self) -> dict:
        """The study as ``conformance.json`` holds it."""
        return {
            "claim": self.claim,
            "metric": self.metric,
            "value": self.value,
            "expected": self.expected,
            "holds": self.holds,
        }


def _only(scene: Scene, *kinds, specular: bool = False, reflective: bool = False) -> Scene:
    """``scene`` with only lights of ``kinds``, and optionally no highlights or mirrors."""
    spheres = tuple(
        replace(s, specular=s.specular if specular else -1.0, reflective=s.reflective if reflective else 0.0)
        for s in scene.spheres
    )
    lights = tuple(light for light in scene.lights if isinstance(light, kinds))
    return replace(scene, spheres=spheres, lights=lights)


def _median_or_nan(values: np.ndarray) -> float:
    return float(np.median(values)) if values.size else math.nan


@dataclass(frozen=True)
class StudyScene:
    """What every study starts from: one scene's renders, chapter 4's lit model with shadows at r = 0, the spp.

    Every study compares chapter 4's lit model, shadows on, with stock
    Mitsuba (which always has shadows), whatever model the scene asks for.
    """

    renders: Renders
    options: RenderOptions
    spp: int

    @property
    def scene(self) -> Scene:
        return self.renders.scene

    def matched(self, reduced: Scene):
        """The chapter's model (mode matched) of ``reduced``."""
        return self.renders.matched(self.options, reduced)

    def exact_physical(self, reduced: Scene) -> np.ndarray:
        """Stock Mitsuba's direct light of ``reduced``: one ray per pixel, no jitter (where nothing is random)."""
        return self.renders.physical(self.options, reduced, spp=1, max_depth=2, jitter=False).canvas

    def sampled_physical(self, reduced: Scene, max_depth: int = 2) -> np.ndarray:
        """Stock Mitsuba's path tracing of ``reduced`` at the study's spp."""
        return self.renders.physical(self.options, reduced, spp=self.spp, max_depth=max_depth).canvas


#: The studies by name, in the order they are run and reported; each returns None where its scene has
#: nothing to study (no point light for ``falloff``).  :func:`study` registers one.
STUDIES: dict[str, Callable[[StudyScene], DifferenceStudy | None]] = {}


def study(name: str):
    """Decorator: register a difference study as ``name`` (see :func:`difference_studies`)."""

    def register(function):
        if name in STUDIES:
            raise ValueError(f"study {name!r} is registered twice")
        STUDIES[name] = function
        return function

    return register


def _brightest(canvas: np.ndarray) -> np.ndarray:
    return canvas.max(axis=2)


BLACK = (0.0, 0.0, 0.0)


@study("falloff")
def falloff(s: StudyScene) -> DifferenceStudy | None:
    """Point light only, matte, no mirrors: physical / matched must equal ``1 / d^2``, pixel by pixel."""
    point_lights = [light for light in s.scene.lights if isinstance(light, PointLight)]
    if not point_lights:
        return None
    reduced = replace(_only(s.scene, PointLight), lights=(point_lights[0],), background=BLACK)
    matched, physical = s.matched(reduced), s.exact_physical(reduced)
    P = primary_points(s.scene, s.options, matched.depth)
    d2 = np.sum((P - np.asarray(point_lights[0].position)) ** 2, axis=2)
    lit = (matched.sphere_index >= 0) & (_brightest(matched.canvas) > STUDY_LIT_LEVELS_MIN)
    ratio = _brightest(physical)[lit] / _brightest(matched.canvas)[lit]
    return DifferenceStudy(
        "falloff",
        "a Mitsuba point light dims as 1/d^2; the chapter's does not dim at all",
        "median |physical/matched * d^2 - 1| over lit pixels",
        _median_or_nan(np.abs(ratio * d2[lit] - 1.0)),
        Bound(below=STUDY_TOLERANCE),
        matched.canvas,
        physical,
        "the first point light alone, matte: the chapter's model (matched) | stock Mitsuba",
    )


def _directional(s: StudyScene) -> Scene:
    return replace(_only(s.scene, DirectionalLight), background=BLACK)


@study("one_over_pi")
def one_over_pi(s: StudyScene) -> DifferenceStudy | None:
    """Directional light only, matte: with ``E = pi i`` the physical render equals the chapter's; with ``E = i``
    it is ``1/pi`` of it."""
    if not any(isinstance(light, DirectionalLight) for light in s.scene.lights):
        return None
    matched, physical = s.matched(_directional(s)), s.exact_physical(_directional(s))
    lit = (matched.sphere_index >= 0) & (_brightest(matched.canvas) > STUDY_LIT_LEVELS_MIN)
    return DifferenceStudy(
        "one_over_pi",
        "a diffuse BSDF returns rho/pi; with irradiance E = pi i the physical render equals the chapter's",
        "median physical/matched over lit pixels (E = pi i)",
        _median_or_nan(_brightest(physical)[lit] / _brightest(matched.canvas)[lit]),
        Bound(around=1.0, tolerance=STUDY_TOLERANCE),
        physical / np.pi,
        physical,  # what E = i (no pi) would give: linear in E
        "directional light alone, matte: stock Mitsuba with E = i | with E = pi i",
        note="(E = i would give 1/pi = 0.318)",
    )


@study("phong_lobe")
def phong_lobe(s: StudyScene) -> DifferenceStudy | None:
    """Directional light only, with highlights in the matched mode: inside the highlights the difference is the
    Phong term, which no stock BSDF has (only where some sphere has a highlight)."""
    if not any(isinstance(light, DirectionalLight) for light in s.scene.lights):
        return None
    if not any(sphere.specular != NO_SPECULAR for sphere in s.scene.spheres):
        return None
    matched, physical = s.matched(_directional(s)), s.exact_physical(_directional(s))
    matched_phong = s.matched(replace(_only(s.scene, DirectionalLight, specular=True), background=BLACK))
    phong_term = _brightest(matched_phong.canvas - matched.canvas)
    unexplained = _brightest(matched_phong.canvas - physical) - phong_term
    highlight = phong_term > STUDY_HIGHLIGHT_LEVELS_MIN
    return DifferenceStudy(
        "phong_lobe",
        "the chapter's highlight has no stock BSDF: in the highlights, matched minus physical is the Phong term",
        "median |(matched - physical) - Phong term| / Phong term over highlight pixels",
        _median_or_nan(np.abs(unexplained[highlight]) / phong_term[highlight]),
        Bound(below=STUDY_TOLERANCE),
        matched_phong.canvas,
        physical,
        "directional light alone: the chapter's model with highlights | stock Mitsuba (no highlight)",
    )


@study("ambient_occlusion")
def ambient_occlusion(s: StudyScene) -> DifferenceStudy | None:
    """Ambient only, matte: the chapter adds it everywhere; the constant environment reaches a point only through
    the unoccluded part of its hemisphere, so the ratio is below 1 near contacts and under spheres."""
    if not any(isinstance(light, AmbientLight) for light in s.scene.lights):
        return None
    # The sky: escaping rays see the environment in Mitsuba, so let the matched render's background be that
    # radiance too; the figure then shows occlusion alone.
    sky = min(255.0, 255.0 * sum(light.intensity for light in s.scene.lights if isinstance(light, AmbientLight)))
    reduced = replace(_only(s.scene, AmbientLight), background=(sky, sky, sky))
    matched, physical = s.matched(reduced), s.sampled_physical(reduced)
    hit = (matched.sphere_index >= 0) & (_brightest(matched.canvas) > STUDY_HIT_LEVELS_MIN)
    ratio = _brightest(physical)[hit] / _brightest(matched.canvas)[hit]
    low, high = np.percentile(ratio, [5, 99]) if hit.any() else (math.nan, math.nan)
    return DifferenceStudy(
        "ambient_occlusion",
        "a constant environment lights a point only through its unoccluded hemisphere",
        "5th percentile of physical/matched over hit pixels (99th in the expectation)",
        float(low),
        Bound(below=OCCLUDED_AMBIENT_MAX),
        matched.canvas,
        physical,
        "ambient light alone: the chapter's model (everywhere) | stock Mitsuba (occluded)",
        also=(("its 99th percentile", float(high), Bound(below=AMBIENT_NEVER_ABOVE)),),
        note="(contacts and undersides are occluded; occlusion never adds light)",
    )


@study("indirect_light")
def indirect_light(s: StudyScene) -> DifferenceStudy:
    """All lights, matte, physical with ``max_depth = 2`` (direct light only) against ``max_depth = 5``: the
    difference is interreflection."""
    reduced = _only(s.scene, AmbientLight, PointLight, DirectionalLight)
    direct, bounced = s.sampled_physical(reduced, max_depth=2), s.sampled_physical(reduced, max_depth=5)
    return DifferenceStudy(
        "indirect_light",
        "light bounces between surfaces; the chapter counts only direct light (and ambient for the rest)",
        "mean brightness gain from max_depth 2 to 5",
        float(np.mean(bounced) / max(np.mean(direct), 1e-9) - 1.0),
        Bound(above=INDIRECT_GAIN_MIN),
        direct,
        bounced,
        "all lights, matte, stock Mitsuba: direct light only (max_depth 2) | with interreflection (max_depth 5)",
    )


def difference_studies(renders: Renders, spp: int = PHYSICAL_SPP) -> list[DifferenceStudy]:
    """Every registered study (:data:`STUDIES`) of ``renders``' scene that has something to study.

    Each renders a reduced version of the scene twice, so that exactly one
    difference separates the two images, and measures it.
    """
    options = replace(renders.options, recursion_depth=0, lighting=Lighting.SPECULAR, shadows=True)
    scene = StudyScene(renders, options, spp)
    return [found for measure in STUDIES.values() if (found := measure(scene)) is not None]
