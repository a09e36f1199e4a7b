"""intersect_ray_sphere that rounds its roots to whole numbers (int() on each)."""
import math

from cgfs.vector import dot, subtract


def intersect_ray_sphere(O, D, sphere):
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - sphere.radius ** 2
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return math.inf, math.inf
    t1 = int((-b + math.sqrt(discriminant)) / (2 * a))
    t2 = int((-b - math.sqrt(discriminant)) / (2 * a))
    return float(t1), float(t2)
