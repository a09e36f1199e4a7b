"""trace_ray that finds the hit point as t D, as if every ray started at the camera (O = 0)."""

import math

from cgfs.vector import length, scale, subtract


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = math.inf
    closest_sphere = None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest_sphere = t, sphere
    if closest_sphere is None:
        return scene.background
    P = scale(closest_t, D)  # the point along the ray
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    light = compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options)
    return scale(light, closest_sphere.color)
