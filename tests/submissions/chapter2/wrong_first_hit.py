"""trace_ray that stops at the first sphere with a root in the interval."""


def trace_ray(O, D, t_min, t_max, scene, options):
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if options.interval.contains(t1, t_min, t_max) or options.interval.contains(t2, t_min, t_max):
            return sphere.color
    return scene.background
