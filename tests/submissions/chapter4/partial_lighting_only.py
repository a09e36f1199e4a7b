"""Only compute_lighting is written; the rest is still the starter's."""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, subtract


def intersect_ray_sphere(O, D, sphere):
    """Not done yet."""
    raise NotImplementedError


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        L, t_max = (subtract(light.position, P), 1.0) if isinstance(light, PointLight) else (light.direction, math.inf)
        if closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)[0] is not None:
            continue
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))
        if s != -1:
            R = reflect_ray(L, N)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * math.pow(r_dot_v / (length(R) * length(V)), s)
    return i


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    ...
