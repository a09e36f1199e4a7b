"""trace_ray that never updates closest_t: the last sphere with a root in the interval wins."""
import math


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t = math.inf
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if t_min < t1 < t_max and t1 < closest_t:
            closest_sphere = sphere
        if t_min < t2 < t_max and t2 < closest_t:
            closest_sphere = sphere
    if closest_sphere is None:
        return scene.background
    return closest_sphere.color
