"""intersect_ray_sphere that returns only the nearer root, twice."""
import math


def intersect_ray_sphere(O, D, sphere):
    CO = [O[k] - sphere.center[k] for k in range(3)]
    a = sum(d * d for d in D)
    b = 2 * sum(c * d for c, d in zip(CO, D))
    c = sum(x * x for x in CO) - sphere.radius * sphere.radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    t = (-b - math.sqrt(disc)) / (2 * a)
    return t, t
