"""trace_ray that lights every sphere as matte: it passes -1 where the sphere's specular exponent goes."""

import math

from cgfs.vector import add, length, scale, subtract


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = math.inf
    closest_sphere = None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest_sphere = t, sphere
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    intensity = compute_lighting(P, N, scale(-1, D), -1, scene, options)  # no shine for now
    return scale(intensity, closest_sphere.color)
