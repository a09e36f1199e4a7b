"""The parts of an expected answer, computed with the reference listings themselves.

What ComputeLighting adds up, light by light (:func:`lighting_terms`), and
what listing 4.4 mixes (:func:`trace_parts`).  Nothing here repeats the
listings' arithmetic: every part is a call of the chapter's own reference (a
:class:`~cgfs.child.binding.Listings`) on a smaller question (one light at a
time; no spheres to block it; no specular exponent; recursion depth 0), so a
part carries exactly the bits the reference would give it.  The relations
(:mod:`cgfs.chapters.raytracer.relations`) and the step-through's text
(:mod:`cgfs.chapters.raytracer.explain`) both read them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from cgfs.options import RenderOptions
from cgfs.scene import NO_SPECULAR, AmbientLight, PointLight, Scene
from cgfs.vector import Vec3


@dataclass(frozen=True)
class LightTerm:
    """What one light of the scene adds to ComputeLighting's sum at one point."""

    light: object
    kind: str  #: ``ambient``, ``point`` or ``directional``
    diffuse: float  #: its diffuse part when nothing blocks it (an ambient light's intensity)
    specular: float  #: its specular part when nothing blocks it
    blocked: bool  #: a sphere on its shadow ray takes what it would add away

    @property
    def alone(self) -> float:
        """What the light adds when nothing blocks it."""
        return self.diffuse + self.specular

    @property
    def added(self) -> float:
        """What the light adds to the reference's sum."""
        return 0.0 if self.blocked else self.alone


def lighting_terms(
    reference, P: Vec3, N: Vec3, V: Vec3, s: float, scene: Scene, options: RenderOptions
) -> list[LightTerm]:
    """ComputeLighting's sum at ``P``, one :class:`LightTerm` per light of ``scene``, in the scene's order.

    ``sum(t.added for t in terms)`` equals ``reference.compute_lighting(P, N,
    V, s, scene, options)`` within rounding (the reference adds them in this
    order).  Without shadows (chapter 3), no light is ever ``blocked``.
    """
    compute_lighting = reference.compute_lighting
    terms = []
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            terms.append(LightTerm(light, "ambient", light.intensity, 0.0, False))
            continue
        alone_scene = replace(scene, spheres=(), lights=(light,))
        alone = compute_lighting(P, N, V, s, alone_scene, options)
        diffuse = alone if s == NO_SPECULAR else compute_lighting(P, N, V, NO_SPECULAR, alone_scene, options)
        with_spheres = compute_lighting(P, N, V, s, replace(scene, lights=(light,)), options)
        kind = "point" if isinstance(light, PointLight) else "directional"
        terms.append(LightTerm(light, kind, diffuse, alone - diffuse, with_spheres != alone))
    return terms


@dataclass(frozen=True)
class TraceParts:
    """What listing 4.4 mixes for one ray: the local colour and, where it reflects, the reflected one."""

    hit: bool
    local: Vec3  #: the colour at recursion depth 0 (the background when nothing is hit)
    reflected: Vec3 | None  #: the reflected ray's colour, or None where the ray does not reflect
    r: float  #: the hit sphere's ``reflective`` (0 when nothing is hit)
    color: Vec3 | None = None  #: the hit sphere's own colour, unlit


def trace_parts(
    reference,
    O: Vec3,
    D: Vec3,
    t_min: float,
    t_max: float,
    recursion_depth: int,
    scene: Scene,
    options: RenderOptions,
) -> TraceParts:
    """The parts of listing 4.4's ``trace_ray(O, D, t_min, t_max, recursion_depth, ...)``, from the reference's calls.

    ``reference`` is a fresh :class:`~cgfs.child.binding.Listings` of chapter
    4's reference or a later one's; its ``trace_ray`` is spied on (rebound).
    """
    sphere, _ = reference.closest_intersection(O, D, t_min, t_max, scene, options)
    local = reference.trace_ray(O, D, t_min, t_max, 0, scene, options)
    if sphere is None:
        return TraceParts(False, local, None, 0.0)
    # The reflected colour is what the reference's own recursive call returns to it.
    listings = reference
    inner = listings.namespace["trace_ray"]
    depth = 0
    reflected: list = []

    def spy(*args):
        nonlocal depth
        depth += 1
        try:
            result = inner(*args)
        finally:
            depth -= 1
        if depth == 1:
            reflected.append(tuple(result))
        return result

    listings.rebind("trace_ray", spy)
    try:
        listings.trace_ray(O, D, t_min, t_max, recursion_depth, scene, options)
    finally:
        listings.rebind("trace_ray", inner)
    return TraceParts(True, local, reflected[0] if reflected else None, sphere.reflective, sphere.color)


def clamped(color: Vec3) -> Vec3:
    """``color`` as the canvas shows it: each component clamped to 0..255 (rounding aside)."""
    return tuple(min(255.0, max(0.0, c)) for c in color)


__all__ = ["LightTerm", "TraceParts", "clamped", "lighting_terms", "trace_parts"]
