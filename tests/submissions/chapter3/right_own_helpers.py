"""Chapter 3 in my own words: unit vectors first, then cosines; my own root search."""

import math

from cgfs.scene import AmbientLight, DirectionalLight, PointLight


def unit(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def dot3(a, b):
    return sum(x * y for x, y in zip(a, b))


def light_direction(light, point):
    if isinstance(light, PointLight):
        return tuple(q - p for q, p in zip(light.position, point))
    if isinstance(light, DirectionalLight):
        return light.direction
    return None


def compute_lighting(P, N, V, s, scene, options):
    n = unit(N)
    v = unit(V)
    total = sum(light.intensity for light in scene.lights if isinstance(light, AmbientLight))
    for light in scene.lights:
        L = light_direction(light, P)
        if L is None:
            continue
        l = unit(L)
        cos_nl = dot3(n, l)
        if cos_nl > 0:
            total += light.intensity * cos_nl
        if s == -1:
            continue
        # the reflection of l about n (both unit vectors, so r is one too)
        r = tuple(2 * cos_nl * nc - lc for nc, lc in zip(n, l))
        cos_rv = dot3(r, v)
        if cos_rv > 0:
            total += light.intensity * math.pow(cos_rv, s)
    return total


def roots(O, D, sphere):
    co = [o - c for o, c in zip(O, sphere.center)]
    a = dot3(D, D)
    b = 2 * dot3(co, D)
    c = dot3(co, co) - sphere.radius**2
    disc = b * b - 4 * a * c
    if disc < 0:
        return []
    return [(-b - math.sqrt(disc)) / (2 * a), (-b + math.sqrt(disc)) / (2 * a)]


def trace_ray(O, D, t_min, t_max, scene, options):
    hits = [
        (t, k)
        for k, sphere in enumerate(scene.spheres)
        for t in roots(O, D, sphere)
        if options.interval.contains(t, t_min, t_max)
    ]
    if not hits:
        return scene.background
    t, k = min(hits)
    sphere = scene.spheres[k]
    P = tuple(o + t * d for o, d in zip(O, D))
    N = unit(tuple(p - c for p, c in zip(P, sphere.center)))
    V = tuple(-d for d in D)
    light = compute_lighting(P, N, V, sphere.specular, scene, options)
    return tuple(light * c for c in sphere.color)
