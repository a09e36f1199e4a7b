"""trace_ray that normalises the reflected direction before it follows it (directions "should be unit")."""

import math

from cgfs.vector import add, length, scale, subtract


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = add(O, scale(t, D))
    N = subtract(P, sphere.center)
    N = scale(1 / length(N), N)
    local = scale(compute_lighting(P, N, scale(-1, D), sphere.specular, scene, options), sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local
    R = reflect_ray(scale(-1, D), N)
    R = scale(1 / length(R), R)
    bounced = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return add(scale(1 - r, local), scale(r, bounced))
