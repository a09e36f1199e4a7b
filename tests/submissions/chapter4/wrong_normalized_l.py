"""compute_lighting that normalises L first and sends the shadow ray up to t_max = |L|.

The shadow test still reaches the light, but t is now a distance, so options.shadow_epsilon is a
distance too: the listing's shadow ray starts at shadow_epsilon * |L|.
"""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, scale, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        if isinstance(light, PointLight):
            L = subtract(light.position, P)
            t_max = length(L)
        else:
            L = light.direction
            t_max = math.inf
        L = scale(1 / length(L), L)
        if closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)[0] is not None:
            continue
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / length(N)
        if s != -1:
            R = reflect_ray(L, N)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * (r_dot_v / (length(R) * length(V))) ** s
    return i
