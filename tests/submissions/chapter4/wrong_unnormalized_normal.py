"""trace_ray that uses N = P - C as the normal without dividing by its length."""
import math


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = tuple(o + t * d for o, d in zip(O, D))
    N = tuple(p - c for p, c in zip(P, sphere.center))
    V = tuple(-d for d in D)
    local = tuple(compute_lighting(P, N, V, sphere.specular, scene, options) * c for c in sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local
    R = reflect_ray(V, N)
    reflected = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return tuple((1 - r) * a + r * b for a, b in zip(local, reflected))
