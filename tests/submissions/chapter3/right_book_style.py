"""Chapter 3, written as the book's listings read."""

import math

from cgfs.scene import AmbientLight, PointLight
from cgfs.vector import add, dot, length, scale, subtract

INF = math.inf


def intersect_ray_sphere(O, D, sphere):
    r = sphere.radius
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - r * r
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return INF, INF
    t1 = (-b + math.sqrt(discriminant)) / (2 * a)
    t2 = (-b - math.sqrt(discriminant)) / (2 * a)
    return t1, t2


def compute_lighting(P, N, V, s, scene, options):
    i = 0.0
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
        else:
            if isinstance(light, PointLight):
                L = subtract(light.position, P)
            else:
                L = light.direction

            # Diffuse
            n_dot_l = dot(N, L)
            if n_dot_l > 0:
                i += light.intensity * n_dot_l / (length(N) * length(L))

            # Specular
            if s != -1:
                R = subtract(scale(2 * dot(N, L), N), L)
                r_dot_v = dot(R, V)
                if r_dot_v > 0:
                    i += light.intensity * (r_dot_v / (length(R) * length(V))) ** s
    return i


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if t_min <= t1 <= t_max and t1 < closest_t:
            closest_t = t1
            closest_sphere = sphere
        if t_min <= t2 <= t_max and t2 < closest_t:
            closest_t = t2
            closest_sphere = sphere
    if closest_sphere is None:
        return scene.background

    P = add(O, scale(closest_t, D))
    N = subtract(P, closest_sphere.center)
    N = scale(1 / length(N), N)
    return scale(compute_lighting(P, N, scale(-1, D), closest_sphere.specular, scene, options), closest_sphere.color)
