"""trace_ray that divides P - C by r squared to normalize it."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if t_min < t1 < t_max and t1 < closest_t:
            closest_t, closest_sphere = t1, sphere
        if t_min < t2 < t_max and t2 < closest_t:
            closest_t, closest_sphere = t2, sphere
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    r = closest_sphere.radius
    N = scale(1 / (r * r), subtract(P, closest_sphere.center))  # divide by r^2 to normalize
    return scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options), closest_sphere.color)
