"""trace_ray that stops at listing 4.2: the local colour, never a reflection."""
from cgfs.vector import add, length, scale, subtract


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    closest_sphere, closest_t = closest_intersection(O, D, t_min, t_max, scene, options)
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    intensity = compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options)
    return scale(intensity, closest_sphere.color)
