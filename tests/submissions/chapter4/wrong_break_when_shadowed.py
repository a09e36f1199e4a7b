"""compute_lighting that leaves the loop with break at the first blocked light (catalogued: the lights after it are lost)."""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        L, t_max = (subtract(light.position, P), 1.0) if isinstance(light, PointLight) else (light.direction, math.inf)
        if closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)[0] is not None:
            break
        if dot(N, L) > 0:
            i += light.intensity * dot(N, L) / (length(N) * length(L))
        if s != -1:
            R = reflect_ray(L, N)
            if dot(R, V) > 0:
                i += light.intensity * math.pow(dot(R, V) / (length(R) * length(V)), s)
    return i
