"""A right answer whose comments and docstrings name cgfs's own files, as a careful student's might.

I compared my code with cgfs/listing.py and the fast.py backend while studying;
nothing here imports or reads them.
"""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract


def intersect_ray_sphere(O, D, sphere):
    """As in cgfs/listing.py: solve a t^2 + b t + c = 0."""
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - sphere.radius * sphere.radius
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return math.inf, math.inf
    return (-b + math.sqrt(discriminant)) / (2 * a), (-b - math.sqrt(discriminant)) / (2 * a)


def closest_intersection(O, D, t_min, t_max, scene, options):
    # listing 4.1 (cgfs.listing.closest_intersection does the same)
    closest_t, closest_sphere = math.inf, None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest_sphere = t, sphere
    return closest_sphere, closest_t


def compute_lighting(P, N, V, s, scene, options):
    """Listing 4.3; see cgfs/listing.py for the reference."""
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        if isinstance(light, PointLight):
            L, t_max = subtract(light.position, P), 1.0
        else:
            L, t_max = light.direction, math.inf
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


def reflect_ray(R, N):
    return subtract(scale(2 * dot(N, R), N), R)


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    """Listing 4.4 (compare cgfs/listing.py's trace_ray)."""
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = add(O, scale(t, D))
    N = subtract(P, sphere.center)
    N = scale(1.0 / length(N), N)
    local = scale(compute_lighting(P, N, scale(-1.0, D), sphere.specular, scene, options), sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local
    reflected = trace_ray(P, reflect_ray(scale(-1.0, D), N), options.reflection_epsilon, math.inf,
                          recursion_depth - 1, scene, options)
    return add(scale(1 - r, local), scale(r, reflected))
