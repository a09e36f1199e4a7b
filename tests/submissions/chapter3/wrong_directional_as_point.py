"""compute_lighting that treats a directional light's direction as a position."""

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
        # every light shines from somewhere: a point light's position, a directional light's direction
        source = light.position if isinstance(light, PointLight) else light.direction
        L = subtract(source, P)
        n_dot_l = dot(N, L)
        if n_dot_l > 0:
            i += light.intensity * n_dot_l / (length(N) * length(L))
        if s != -1:
            R = subtract(scale(2 * n_dot_l, N), L)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * (r_dot_v / (length(R) * length(V))) ** s
    return i
