"""compute_lighting whose specular cosine is divided by |R| only, as if V were a unit vector."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        if isinstance(light, PointLight):
            L = subtract(light.position, P)
        else:
            L = light.direction
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))
        if s != -1:
            R = subtract(scale(2 * n_dot_l, N), L)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * (r_dot_v / length(R)) ** s  # V is the unit view vector
    return i
