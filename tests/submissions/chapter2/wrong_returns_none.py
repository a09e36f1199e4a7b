"""trace_ray that returns None when the ray meets nothing."""
import math


def trace_ray(O, D, t_min, t_max, scene, options):
    closest_t, closest_sphere = math.inf, None
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < closest_t:
                closest_t, closest_sphere = t, sphere
    if closest_sphere is not None:
        return closest_sphere.color
