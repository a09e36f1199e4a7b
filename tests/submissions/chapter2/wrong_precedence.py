"""intersect_ray_sphere that writes / 2 * a: it divides by 2 and then multiplies by a."""
import math

from cgfs.vector import dot, subtract


def intersect_ray_sphere(O, D, sphere):
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - sphere.radius * sphere.radius
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return math.inf, math.inf
    t1 = (-b + math.sqrt(discriminant)) / 2 * a
    t2 = (-b - math.sqrt(discriminant)) / 2 * a
    return t1, t2
