"""intersect_ray_sphere with a plus in the discriminant."""
import math

from cgfs.vector import dot, subtract


def intersect_ray_sphere(O, D, sphere):
    CO = subtract(O, sphere.center)
    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - sphere.radius ** 2
    disc = b ** 2 + 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    root = math.sqrt(disc)
    return (-b + root) / (2 * a), (-b - root) / (2 * a)
