"""compute_lighting whose specular term is the cosine times s, not to the power s."""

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
        L = subtract(light.position, P) if isinstance(light, PointLight) else light.direction
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))
        if s != -1:
            R = subtract(scale(2 * dot(N, L), N), L)
            cos_rv = dot(R, V) / (length(R) * length(V))
            if cos_rv > 0:
                i += light.intensity * s * cos_rv  # shinier surfaces reflect more
    return i
