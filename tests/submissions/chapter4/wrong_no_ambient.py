"""compute_lighting that forgets the ambient light: it only looks at lights it can trace a shadow ray to."""
import math


def compute_lighting(P, N, V, s, scene, options):
    total = 0.0
    for light in scene.lights:
        if hasattr(light, "position"):
            L = tuple(light.position[k] - P[k] for k in range(3))
            t_max = 1.0
        elif hasattr(light, "direction"):
            L = tuple(light.direction)
            t_max = math.inf
        else:
            continue  # ambient: nothing to trace
        if closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)[0] is not None:
            continue
        nl = sum(n * l for n, l in zip(N, L))
        if nl > 0:
            total += light.intensity * nl / (math.hypot(*N) * math.hypot(*L))
        if s != -1:
            R = reflect_ray(L, N)
            rv = sum(r * v for r, v in zip(R, V))
            if rv > 0:
                total += light.intensity * (rv / (math.hypot(*R) * math.hypot(*V))) ** s
    return total
