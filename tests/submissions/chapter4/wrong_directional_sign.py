"""compute_lighting that points a directional light's L away from the light (-direction)."""
import math

from cgfs.scene import AmbientLight, DirectionalLight
from cgfs.vector import dot, length, scale, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        if isinstance(light, DirectionalLight):
            L, t_max = scale(-1, light.direction), math.inf
        else:
            L, t_max = subtract(light.position, P), 1
        if closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)[0] is not None:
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
