"""trace_ray with two catalogued mistakes: it reflects D (not -D) and mixes with r and 1 - r swapped."""
import math

from cgfs.vector import add, length, scale, subtract


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = add(O, scale(t, D))
    N = subtract(P, sphere.center)
    N = scale(1 / length(N), N)
    color = scale(compute_lighting(P, N, scale(-1, D), sphere.specular, scene, options), sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return color
    bounce = reflect_ray(D, N)
    seen = trace_ray(P, bounce, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return add(scale(r, color), scale(1 - r, seen))
