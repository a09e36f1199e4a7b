"""trace_ray that passes the ray's direction D as the view vector."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def trace_ray(O, D, t_min, t_max, scene, options):
    best_t, best = INF, None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if t_min < t < t_max and t < best_t:
                best_t, best = t, sphere
    if best is None:
        return scene.background
    P = add(O, scale(best_t, D))
    N = subtract(P, best.center)
    N = scale(1 / length(N), N)
    intensity = compute_lighting(P, N, D, best.specular, scene, options)  # the view direction
    return scale(intensity, best.color)
