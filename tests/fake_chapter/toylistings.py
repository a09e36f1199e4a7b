"""A course's own listing, for the fake chapter: chapter 2's raytracer seen through fog.

TraceRay finds the nearest sphere as listing 2-4 does and dims its colour by
the distance travelled, through ``fog``: the one function the fake chapter
grades.  It stands on chapter 2's IntersectRaySphere and main loop.
"""

from __future__ import annotations

import math

from cgfs.basic_raytracing import intersect_ray_sphere
from cgfs.options import RenderOptions
from cgfs.scene import Scene
from cgfs.vector import Vec3, scale

INF = math.inf


def fog(color: Vec3, t: float) -> Vec3:
    """The colour of a sphere seen through fog at ray parameter ``t``: dimmed by ``1 / t``."""
    return scale(1.0 / t, color)


def trace_ray(O: Vec3, D: Vec3, t_min: float, t_max: float, scene: Scene, options: RenderOptions) -> Vec3:
    """The nearest sphere's colour through the fog, or the background."""
    closest_t, closest = INF, None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest = t, sphere
    if closest is None:
        return scene.background
    return fog(closest.color, closest_t)
