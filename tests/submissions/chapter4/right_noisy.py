"""A right answer that prints as it goes (megabytes over a whole check), with escape sequences in it."""
import math
import sys

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

print("loading my chapter 4 \x1b[31m(in red)\x1b[0m")


def intersect_ray_sphere(O, D, sphere):
    r = sphere.radius
    CO = subtract(O, sphere.center)
    a, b, c = dot(D, D), 2 * dot(CO, D), dot(CO, CO) - r * r
    discriminant = b * b - 4 * a * c
    if discriminant == 0:
        print("a tangent ray", O, D, sphere.center)
    if discriminant < 0:
        return math.inf, math.inf
    return (-b + math.sqrt(discriminant)) / (2 * a), (-b - math.sqrt(discriminant)) / (2 * a)


def closest_intersection(O, D, t_min, t_max, scene, options):
    closest_t, closest_sphere = math.inf, None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest_sphere = t, sphere
    if t_min == 1.0:
        print("camera ray", D, "hits", closest_sphere, "at", closest_t, file=sys.stderr)
    return closest_sphere, closest_t


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue
        L, t_max = (subtract(light.position, P), 1.0) if isinstance(light, PointLight) else (light.direction, math.inf)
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
    print("lighting at", P, "is", i)
    return i


def reflect_ray(R, N):
    print("reflect", R, "about", N)
    return subtract(scale(2 * dot(N, R), N), R)


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = add(O, scale(t, D))
    N = subtract(P, sphere.center)
    N = scale(1 / length(N), N)
    local = scale(compute_lighting(P, N, scale(-1, D), sphere.specular, scene, options), sphere.color)
    r = sphere.reflective
    print("\x1b[2Jtrace_ray depth", recursion_depth, "colour", local)
    if recursion_depth <= 0 or r <= 0:
        return local
    R = reflect_ray(scale(-1, D), N)
    reflected = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return add(scale(1 - r, local), scale(r, reflected))
