"""compute_lighting with two catalogued mistakes: no <N, L> > 0 test, and a highlight on matte surfaces."""
import math

from cgfs.scene import AmbientLight, DirectionalLight
from cgfs.vector import dot, length, subtract


def compute_lighting(P, N, V, s, scene, options):
    result = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            result += light.intensity
        else:
            if isinstance(light, DirectionalLight):
                L, far = light.direction, math.inf
            else:
                L, far = subtract(light.position, P), 1.0
            in_shadow, _ = closest_intersection(P, L, options.shadow_epsilon, far, scene, options)
            if in_shadow:
                continue
            result += light.intensity * dot(N, L) / (length(N) * length(L))
            R = reflect_ray(L, N)
            cos_alpha = dot(R, V) / (length(R) * length(V))
            if cos_alpha > 0:
                result += light.intensity * cos_alpha ** s
    return result
