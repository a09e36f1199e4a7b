"""A right answer with index loops, a strict interval written out, and the nearer root tested first."""
import math


def canvas_to_viewport(x, y, scene, options):
    point = [0.0, 0.0, 0.0]
    point[0] = x / options.width * scene.viewport_width
    point[1] = y / options.height * scene.viewport_height
    point[2] = scene.projection_distance
    return tuple(point)


def intersect_ray_sphere(O, D, sphere):
    CO = [0.0, 0.0, 0.0]
    for i in range(3):
        CO[i] = O[i] - sphere.center[i]
    a = b = c = 0.0
    for i in range(3):
        a += D[i] * D[i]
        b += 2 * CO[i] * D[i]
        c += CO[i] * CO[i]
    c -= sphere.radius * sphere.radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    s = math.sqrt(disc)
    return (-b + s) / (2 * a), (-b - s) / (2 * a)


def trace_ray(O, D, t_min, t_max, scene, options):
    best_t = math.inf
    color = scene.background
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        for t in (t2, t1):
            if t_min < t < t_max and t < best_t:
                best_t = t
                color = sphere.color
    return color
