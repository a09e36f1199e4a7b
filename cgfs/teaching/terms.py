"""The parts of an expected answer, computed with the reference listings themselves.

What listing 4.3 adds up, light by light (:func:`lighting_terms`), and what
listing 4.4 mixes (:func:`trace_parts`).  Nothing here repeats the listings'
arithmetic: every part is a call of :mod:`cgfs.listing` on a smaller question
(one light at a time; no spheres to block it; no specular exponent; recursion
depth 0), so a part carries exactly the bits the reference would give it.
The checker's relations (:mod:`cgfs.teaching.relations`) and the
step-through's text (:mod:`cgfs.teaching.trace`) both read them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .. import listing
from ..options import RenderOptions
from ..scene import NO_SPECULAR, AmbientLight, PointLight, Scene
from ..vector import Vec3
from .submission import reference_listings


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


def lighting_terms(P: Vec3, N: Vec3, V: Vec3, s: float, scene: Scene, options: RenderOptions) -> list[LightTerm]:
    """Listing 4.3's sum at ``P``, one :class:`LightTerm` per light of ``scene``, in the scene's order.

    ``sum(t.added for t in terms)`` equals ``compute_lighting(P, N, V, s, scene,
    options)`` within rounding (the reference adds them in this order).
    """
    terms = []
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            terms.append(LightTerm(light, "ambient", light.intensity, 0.0, False))
            continue
        alone_scene = replace(scene, spheres=(), lights=(light,))
        alone = listing.compute_lighting(P, N, V, s, alone_scene, options)
        diffuse = alone if s == NO_SPECULAR else listing.compute_lighting(P, N, V, NO_SPECULAR, alone_scene, options)
        with_spheres = listing.compute_lighting(P, N, V, s, replace(scene, lights=(light,)), options)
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
    O: Vec3, D: Vec3, t_min: float, t_max: float, recursion_depth: int, scene: Scene, options: RenderOptions
) -> TraceParts:
    """The parts of ``trace_ray(O, D, t_min, t_max, recursion_depth, ...)``, from the reference's own calls."""
    sphere, _ = listing.closest_intersection(O, D, t_min, t_max, scene, options)
    local = listing.trace_ray(O, D, t_min, t_max, 0, scene, options)
    if sphere is None:
        return TraceParts(False, local, None, 0.0)
    # The reflected colour is what the reference's own recursive call returns to it.
    listings = reference_listings()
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
    listings.trace_ray(O, D, t_min, t_max, recursion_depth, scene, options)
    return TraceParts(True, local, reflected[0] if reflected else None, sphere.reflective, sphere.color)


def clamped(color: Vec3) -> Vec3:
    """``color`` as the canvas shows it: each component clamped to 0..255 (rounding aside)."""
    return tuple(min(255.0, max(0.0, c)) for c in color)


__all__ = ["LightTerm", "TraceParts", "clamped", "lighting_terms", "trace_parts"]
