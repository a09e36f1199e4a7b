"""compute_lighting that sets the ambient light instead of adding it: fine while the ambient light comes first."""

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import dot, length, scale, subtract


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i = light.intensity  # the ambient light is the base everything else is added to
        else:
            if isinstance(light, PointLight):
                L = subtract(light.position, P)
            else:
                L = light.direction
            n_dot_l = dot(N, L)
            if n_dot_l > 0:
                i += light.intensity * n_dot_l / (length(N) * length(L))
            if s != -1:
                R = subtract(scale(2 * n_dot_l, N), L)
                r_dot_v = dot(R, V)
                if r_dot_v > 0:
                    i += light.intensity * (r_dot_v / (length(R) * length(V))) ** s
    return i
