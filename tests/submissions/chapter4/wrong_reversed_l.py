"""compute_lighting with a point light's L the wrong way round: P - position instead of position - P."""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        if isinstance(light, PointLight):
            L = subtract(P, light.position)
            t_max = 1
        else:
            L = light.direction
            t_max = math.inf
        blocker, _ = closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
        if blocker is not None:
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
