"""trace_ray with the closed interval that lets a miss's root t = inf count when t_max = inf."""


def trace_ray(O, D, t_min, t_max, scene, options):
    hits = []
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if t_min <= t <= t_max:
                hits.append((t, sphere.color))
    if not hits:
        return scene.background
    hits.sort(key=lambda hit: hit[0])
    return hits[0][1]
