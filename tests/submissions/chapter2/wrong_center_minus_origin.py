"""intersect_ray_sphere with the vector from the origin to the centre."""
import math


def intersect_ray_sphere(O, D, sphere):
    C = sphere.center
    OC = (C[0] - O[0], C[1] - O[1], C[2] - O[2])
    a = D[0] ** 2 + D[1] ** 2 + D[2] ** 2
    b = 2 * (OC[0] * D[0] + OC[1] * D[1] + OC[2] * D[2])
    c = OC[0] ** 2 + OC[1] ** 2 + OC[2] ** 2 - sphere.radius ** 2
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    return (-b + math.sqrt(disc)) / (2 * a), (-b - math.sqrt(disc)) / (2 * a)
