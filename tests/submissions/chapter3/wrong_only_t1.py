"""trace_ray that tests only the first root IntersectRaySphere returns."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t, _ = intersect_ray_sphere(O, D, sphere)  # the first root is the hit
        if t_min <= t <= t_max and t < closest_t:
            closest_t = t
            closest_sphere = sphere
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options), closest_sphere.color)
