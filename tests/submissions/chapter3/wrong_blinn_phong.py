"""compute_lighting with the Blinn-Phong half vector instead of the book's R."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def compute_lighting(P, N, V, s, scene, options):
    # specular with the half vector between L and V (what my graphics course used)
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
            H = add(scale(1 / length(L), L), scale(1 / length(V), V))
            n_dot_h = dot(N, H)
            if n_dot_h > 0:
                i += light.intensity * (n_dot_h / (length(N) * length(H))) ** s
    return i
