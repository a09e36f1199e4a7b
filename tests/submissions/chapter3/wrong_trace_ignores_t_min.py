"""trace_ray that accepts every root in front of the camera, ignoring t_min."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        for t in (t1, t2):
            if 0 < t < closest_t:  # in front of the camera
                closest_t, closest_sphere = t, sphere
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options), closest_sphere.color)
