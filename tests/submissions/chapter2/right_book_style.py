"""A right answer close to the book: cgfs.vector helpers, the interval from the options."""
import math

from cgfs.vector import dot, subtract


def canvas_to_viewport(x, y, scene, options):
    return (
        x * scene.viewport_width / options.width,
        y * scene.viewport_height / options.height,
        scene.projection_distance,
    )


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


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = math.inf
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if options.interval.contains(t1, t_min, t_max) and t1 < closest_t:
            closest_t = t1
            closest_sphere = sphere
        if options.interval.contains(t2, t_min, t_max) and t2 < closest_t:
            closest_t = t2
            closest_sphere = sphere
    if closest_sphere is None:
        return scene.background
    return closest_sphere.color
