"""closest_intersection that keeps the largest t in the interval instead of the smallest."""
import math


def closest_intersection(O, D, t_min, t_max, scene, options):
    best_sphere, best_t = None, -math.inf
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if t_min <= t <= t_max and t > best_t:
                best_sphere, best_t = sphere, t
    if best_sphere is None:
        return None, math.inf
    return best_sphere, best_t
