"""compute_lighting that adds the specular term whatever the sign of <R, V>."""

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
            i += light.intensity * (dot(R, V) / (length(R) * length(V))) ** s
    return i
