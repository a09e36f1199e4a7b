"""A right answer close to the book: cgfs.vector helpers, the interval from the options."""
import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract


def intersect_ray_sphere(O, D, sphere):
    r = sphere.radius
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - r * r
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return math.inf, math.inf
    t1 = (-b + math.sqrt(discriminant)) / (2 * a)
    t2 = (-b - math.sqrt(discriminant)) / (2 * a)
    return t1, t2


def closest_intersection(O, D, t_min, t_max, scene, options):
    closest_t = math.inf
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if options.interval.contains(t1, t_min, t_max) and t1 < closest_t:
            closest_t, closest_sphere = t1, sphere
        if options.interval.contains(t2, t_min, t_max) and t2 < closest_t:
            closest_t, closest_sphere = t2, sphere
    return closest_sphere, closest_t


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
        else:
            if isinstance(light, PointLight):
                L = subtract(light.position, P)
                t_max = 1
            else:
                L = light.direction
                t_max = math.inf
            shadow_sphere, shadow_t = closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
            if shadow_sphere is not None:
                continue
            n_dot_l = dot(N, L)
            if n_dot_l > 0:
                i += light.intensity * n_dot_l / (length(N) * length(L))
            if s != -1:
                R = reflect_ray(L, N)
                r_dot_v = dot(R, V)
                if r_dot_v > 0:
                    i += light.intensity * pow(r_dot_v / (length(R) * length(V)), s)
    return i


def reflect_ray(R, N):
    return subtract(scale(2 * dot(N, R), N), R)


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    closest_sphere, closest_t = closest_intersection(O, D, t_min, t_max, scene, options)
    if closest_sphere is None:
        return scene.background
    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    local_color = scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options),
                        closest_sphere.color)
    r = closest_sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local_color
    R = reflect_ray(scale(-1, D), N)
    reflected_color = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return add(scale(1 - r, local_color), scale(r, reflected_color))
