"""compute_lighting without the ambient light and without the <N, L> > 0 test."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def compute_lighting(P, N, V, s, scene, options):
    # only real lights count; ambient is handled by the scene's colours
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            continue
        if isinstance(light, PointLight):
            L = subtract(light.position, P)
        else:
            L = light.direction
        i += light.intensity * dot(N, L) / (length(N) * length(L))
        if s != -1:
            R = subtract(scale(2 * dot(N, L), N), L)
            r_dot_v = dot(R, V)
            if r_dot_v > 0:
                i += light.intensity * (r_dot_v / (length(R) * length(V))) ** s
    return i
