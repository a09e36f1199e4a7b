"""compute_lighting with a point light's L from the light to the point."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def compute_lighting(P, N, V, s, scene, options):
    # light vector from the light to the point
    intensity = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            intensity += light.intensity
            continue
        if isinstance(light, PointLight):
            L = (P[0] - light.position[0], P[1] - light.position[1], P[2] - light.position[2])
        else:
            L = light.direction
        nl = dot(N, L)
        if nl > 0:
            intensity += light.intensity * nl / (length(N) * length(L))
        if s != -1:
            R = subtract(scale(2 * nl, N), L)
            rv = dot(R, V)
            if rv > 0:
                intensity += light.intensity * (rv / (length(R) * length(V))) ** s
    return intensity
