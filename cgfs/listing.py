"""Chapter 4's pseudocode, one Python function per listing.

This is the backend to read.  Each function carries the chapter's name for it
in its docstring and does what that listing does, step for step, in scalar
Python on plain tuples (:mod:`cgfs.vector`).  Nothing here is global: every
function receives the ``scene`` it looks at and the ``options`` it obeys, and
calls the other listings by name, so the call graph reads like the chapter's:

    render ─ pixel_color ─ camera_ray ─ canvas_to_viewport       (chapter 2)
                         ─ trace_ray ─ closest_intersection ─ intersect_ray_sphere (chapter 2)
                                     ─ compute_lighting ─ closest_intersection (shadow rays)
                                                        ─ reflect_ray (specular)
                                     ─ reflect_ray, trace_ray (reflections, recursively)
           ─ paint_canvas ─ put_pixel                                (chapter 2)

The functions chapter 4 stands on are chapter 2's (:mod:`cgfs.basic_raytracing`),
imported here so that this module's namespace holds the whole of chapter 4;
chapter 3's ComputeLighting and TraceRay (:mod:`cgfs.light`) are the ones
listings 4.3 and 4.4 rewrite.

Where the chapter's text leaves the floating-point details open, these
functions do what the official online demos do, so that their output matches
the demos bit for bit: the normal is scaled by ``1 / |N|``, roots are tested
``t1`` first, and ``V = -D`` is not normalized.  The interval question
(``[t_min, t_max]`` or ``(t_min, t_max)``) is ``options.interval``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from .basic_raytracing import camera_ray, canvas_to_viewport, intersect_ray_sphere, paint_canvas, put_pixel
from .options import RenderOptions
from .scene import NO_SPECULAR, AmbientLight, DirectionalLight, PointLight, Scene, Sphere
from .vector import Vec3, add, dot, length, scale, subtract

if TYPE_CHECKING:
    import numpy as np

INF = math.inf

#: Chapter 4's listings and the chapter-2 functions they call: the namespace a
#: chapter-4 submission is bound into.
__all__ = [
    "canvas_to_viewport",
    "intersect_ray_sphere",
    "closest_intersection",
    "trace_ray_local",
    "compute_lighting",
    "reflect_ray",
    "trace_ray",
    "camera_ray",
    "pixel_color",
    "render",
    "paint_canvas",
    "put_pixel",
]


def closest_intersection(
    O: Vec3, D: Vec3, t_min: float, t_max: float, scene: Scene, options: RenderOptions
) -> tuple[Sphere | None, float]:
    """ClosestIntersection (listing 4.1): the nearest sphere the ray meets between ``t_min`` and ``t_max``.

    Returns ``(sphere, t)``, or ``(None, inf)`` when nothing is hit.  Whether a
    root exactly on a bound counts is ``options.interval``.
    """
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if options.interval.contains(t1, t_min, t_max) and t1 < closest_t:
            closest_t = t1
            closest_sphere = sphere
        if options.interval.contains(t2, t_min, t_max) and t2 < closest_t:
            closest_t = t2
            closest_sphere = sphere
    return closest_sphere, closest_t


def trace_ray_local(
    O: Vec3, D: Vec3, t_min: float, t_max: float, scene: Scene, options: RenderOptions
) -> Vec3:
    """TraceRay (listing 4.2): the colour seen along a ray, lit but without reflections.

    The chapter-3 TraceRay rewritten on top of :func:`closest_intersection`.
    :func:`trace_ray` with ``recursion_depth = 0`` gives the same colours.
    """
    closest_sphere, closest_t = closest_intersection(O, D, t_min, t_max, scene, options)
    if closest_sphere is None:
        return scene.background

    P = add(O, scale(closest_t, D))  # intersection point
    N = subtract(P, closest_sphere.center)  # sphere normal at P
    N = scale(1.0 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1.0, D), closest_sphere.specular, scene, options), closest_sphere.color)


def compute_lighting(P: Vec3, N: Vec3, V: Vec3, s: float, scene: Scene, options: RenderOptions) -> float:
    """ComputeLighting with the shadow check (listing 4.3): the light intensity at ``P``.

    ``N`` is the surface normal, ``V`` the vector towards the viewer and ``s``
    the specular exponent (-1 for none).  For each point or directional light
    a shadow ray leaves ``P`` along the unnormalized ``L``; if it meets any
    sphere between ``options.shadow_epsilon`` and ``t_max`` (1 for a point
    light, which sits at ``t = 1``; infinity for a directional one), the
    light contributes nothing.
    """
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue

        if isinstance(light, PointLight):
            L = subtract(light.position, P)
            t_max = 1.0
        else:
            L = light.direction
            t_max = INF

        # Shadow check
        shadow_sphere, _ = closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
        if shadow_sphere is not None:
            continue

        # Diffuse
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))

        # Specular
        if s != NO_SPECULAR:
            R = reflect_ray(L, N)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * math.pow(r_dot_v / (length(R) * length(V)), s)
    return i


def shadow_ray(light: PointLight | DirectionalLight, P) -> tuple[Vec3, float]:
    """The shadow ray of listing 4.3 from ``P`` towards ``light``: ``(L, t_max)``, for array code.

    :func:`compute_lighting` spells the same two cases out as the chapter does;
    the reference's per-pixel queries and the float32 study call this instead.

    A point light sits at ``t = 1`` on ``L = position - P``; a directional
    light is infinitely far along ``L = direction``.  ``P`` is a 3-tuple, or
    anything indexed by component (a ``(3, n)`` array gives ``L`` per column).
    """
    if isinstance(light, PointLight):
        return (light.position[0] - P[0], light.position[1] - P[1], light.position[2] - P[2]), 1.0
    return light.direction, INF


def reflect_ray(R: Vec3, N: Vec3) -> Vec3:
    """ReflectRay (chapter 4): ``R`` mirrored about the normal ``N``, ``2 N <N, R> - R``."""
    return subtract(scale(2 * dot(N, R), N), R)


def trace_ray(
    O: Vec3,
    D: Vec3,
    t_min: float,
    t_max: float,
    recursion_depth: int,
    scene: Scene,
    options: RenderOptions,
) -> Vec3:
    """TraceRay with reflections (listing 4.4): the colour seen along a ray.

    The local colour is computed as in listing 4.2.  Unless the recursion
    limit is reached (``recursion_depth <= 0``) or the surface is not
    reflective (``r <= 0``), a reflected ray leaves ``P`` along
    ``ReflectRay(-D, N)``, starting at ``options.reflection_epsilon``, and the
    result is ``local * (1 - r) + reflected * r``.
    """
    closest_sphere, closest_t = closest_intersection(O, D, t_min, t_max, scene, options)
    if closest_sphere is None:
        return scene.background

    # Compute local color
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1.0 / length(N), N)
    local_color = scale(
        compute_lighting(P, N, scale(-1.0, D), closest_sphere.specular, scene, options), closest_sphere.color
    )

    # If we hit the recursion limit or the object is not reflective, we're done
    r = closest_sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local_color

    # Compute the reflected color
    R = reflect_ray(scale(-1.0, D), N)
    reflected_color = trace_ray(P, R, options.reflection_epsilon, INF, recursion_depth - 1, scene, options)

    return add(scale(1 - r, local_color), scale(r, reflected_color))


def pixel_color(x: float, y: float, scene: Scene, options: RenderOptions) -> Vec3:
    """The body of the main loop (listing 2-2 as chapter 4 runs it): the colour seen through canvas ``(x, y)``.

    The primary ray is traced from ``t_min = 1``, the projection plane, by
    listing 4.4's TraceRay with the recursion limit ``r``.
    """
    O, D = camera_ray(x, y, scene, options)
    return trace_ray(O, D, 1.0, INF, options.recursion_depth, scene, options)


def render(scene: Scene, options: RenderOptions, progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """The main loop (chapter 4): :func:`pixel_color` at every canvas point; the float canvas.

    ``progress(done, total)`` is called after each canvas column if given.
    """
    return paint_canvas(lambda x, y: pixel_color(x, y, scene, options), options, progress)
