"""Chapter 3, "Light": ComputeLighting and the TraceRay that shades with it.

Chapter 3 keeps chapter 2's raytracer (:mod:`cgfs.basic_raytracing`) and
replaces one function, TraceRay, which now computes the hit point ``P``, the
normal ``N`` and the view vector ``V = -D`` and scales the sphere's colour by
the light that reaches ``P``::

    render ─ camera_ray ─ canvas_to_viewport        (chapter 2)
           ─ trace_ray ─ intersect_ray_sphere         (listing 3-3; chapter 2's search)
                       ─ compute_lighting             (listing 3-2)

Listing 3-1 computes the ambient and diffuse terms; listing 3-2 is the same
loop with the specular term added under ``if s != -1``.  So 3-2 called with
``s = -1`` performs exactly 3-1's operations, and one function serves both:
the diffuse-only model (``lighting = "diffuse"``) renders through it with
every sphere's ``s`` set to -1 (:func:`cgfs.model.modelled_scene`).  There
are no shadows yet: every light reaches every point that faces it.  Where
the text leaves the arithmetic open these functions do what the official
demos do (see :mod:`cgfs.listing`).
"""

from __future__ import annotations

import math

from .basic_raytracing import intersect_ray_sphere
from .options import RenderOptions
from .scene import NO_SPECULAR, AmbientLight, PointLight, Scene
from .vector import Vec3, add, dot, length, scale, subtract

INF = math.inf


def compute_lighting(P: Vec3, N: Vec3, V: Vec3, s: float, scene: Scene, options: RenderOptions) -> float:
    """ComputeLighting (listings 3-1 and 3-2): the light intensity at ``P``, diffuse and specular.

    ``N`` is the surface normal, ``V`` the vector towards the viewer and ``s``
    the specular exponent (-1 for none, which leaves listing 3-1).  A point
    light shines along ``L = position - P``, a directional one along its
    direction; the diffuse term counts only when ``<N, L> > 0``, the
    specular term only when ``<R, V> > 0`` for ``R = 2 N <N, L> - L``.
    """
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue

        if isinstance(light, PointLight):
            L = subtract(light.position, P)
        else:
            L = light.direction

        # Diffuse
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))

        # Specular
        if s != NO_SPECULAR:
            R = subtract(scale(2 * dot(N, L), N), L)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * math.pow(r_dot_v / (length(R) * length(V)), s)
    return i


def trace_ray(O: Vec3, D: Vec3, t_min: float, t_max: float, scene: Scene, options: RenderOptions) -> Vec3:
    """TraceRay with specular reflection (listing 3-3): the lit colour of the nearest sphere, or the background.

    The search is listing 2-4's; the hit point is ``P = O + t D``, its normal
    ``N = (P - C) / |N|`` (scaled by ``1 / |N|``, as the demos do) and the
    view vector ``-D``, not normalized.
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
    if closest_sphere is None:
        return scene.background

    P = add(O, scale(closest_t, D))  # compute intersection
    N = subtract(P, closest_sphere.center)  # compute sphere normal at intersection
    N = scale(1.0 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1.0, D), closest_sphere.specular, scene, options), closest_sphere.color)
