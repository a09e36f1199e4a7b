"""trace_ray that keeps only the smaller root of each sphere, "since it is always the nearer one"."""

import math

from cgfs.vector import add, length, scale, subtract


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t, closest_sphere = math.inf, None
    for sphere in scene.spheres:
        t = min(intersect_ray_sphere(O, D, sphere))
        if options.interval.contains(t, t_min, t_max) and t < closest_t:
            closest_t, closest_sphere = t, sphere
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options), closest_sphere.color)
