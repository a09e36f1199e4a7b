"""compute_lighting whose shadow rays always run from 0.001 to infinity (two catalogued mistakes at once)."""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        L = subtract(light.position, P) if isinstance(light, PointLight) else light.direction
        if closest_intersection(P, L, 0.001, math.inf, scene, options)[0] is not None:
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
