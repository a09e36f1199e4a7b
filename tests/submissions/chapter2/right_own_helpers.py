"""A right answer in a student's own words: no cgfs helpers, its own names, a closed interval, min() over hits."""
from math import inf, sqrt


def _dot(u, v):
    return sum(p * q for p, q in zip(u, v))


def canvas_to_viewport(x, y, scene, options):
    cw, ch = options.width, options.height
    vw, vh = scene.viewport_width, scene.viewport_height
    d = scene.projection_distance
    return (x * (vw / cw), y * (vh / ch), d)


def intersect_ray_sphere(O, D, sphere):
    origin_to_center = [o - c for o, c in zip(O, sphere.center)]
    qa = _dot(D, D)
    qb = 2.0 * _dot(origin_to_center, D)
    qc = _dot(origin_to_center, origin_to_center) - sphere.radius**2
    delta = qb**2 - 4.0 * qa * qc
    if delta < 0.0:
        return (inf, inf)
    root = sqrt(delta)
    return ((-qb + root) / (2.0 * qa), (-qb - root) / (2.0 * qa))


def trace_ray(O, D, t_min, t_max, scene, options):
    hits = [
        (t, k)
        for k, sphere in enumerate(scene.spheres)
        for t in intersect_ray_sphere(O, D, sphere)
        if t_min <= t <= t_max and t != inf  # a miss is (inf, inf), and t_max may be inf too
    ]
    if not hits:
        return scene.background
    _, nearest = min(hits)
    return tuple(scene.spheres[nearest].color)
