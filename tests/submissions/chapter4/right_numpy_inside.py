"""A right answer that computes with numpy arrays inside and returns plain floats and tuples."""
import math

import numpy as np


def _v(x):
    return np.array(x, dtype=float)


def intersect_ray_sphere(O, D, sphere):
    O, D, C = _v(O), _v(D), _v(sphere.center)
    co = O - C
    a, b, c = float(np.dot(D, D)), 2.0 * float(np.dot(co, D)), float(np.dot(co, co)) - sphere.radius**2
    disc = b * b - 4.0 * a * c
    if disc < 0:
        return (math.inf, math.inf)
    s = math.sqrt(disc)
    return (float((-b + s) / (2 * a)), float((-b - s) / (2 * a)))


def closest_intersection(O, D, t_min, t_max, scene, options):
    best, best_t = None, math.inf
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if t_min <= t <= t_max and t < best_t:
                best, best_t = sphere, t
    return best, best_t


def reflect_ray(R, N):
    R, N = _v(R), _v(N)
    return tuple(float(c) for c in 2.0 * N * float(np.dot(N, R)) - R)


def compute_lighting(P, N, V, s, scene, options):
    P, N, V = _v(P), _v(N), _v(V)
    total = 0.0
    for light in scene.lights:
        if not hasattr(light, "position") and not hasattr(light, "direction"):
            total += light.intensity
            continue
        if hasattr(light, "position"):
            L, t_max = _v(light.position) - P, 1.0
        else:
            L, t_max = _v(light.direction), math.inf
        hit, _ = closest_intersection(tuple(P), tuple(L), options.shadow_epsilon, t_max, scene, options)
        if hit is not None:
            continue
        n_dot_l = float(np.dot(N, L))
        if n_dot_l > 0:
            total += light.intensity * n_dot_l / (np.linalg.norm(N) * np.linalg.norm(L))
        if s != -1:
            R = _v(reflect_ray(tuple(L), tuple(N)))
            r_dot_v = float(np.dot(R, V))
            if r_dot_v > 0:
                total += light.intensity * (r_dot_v / (np.linalg.norm(R) * np.linalg.norm(V))) ** s
    return float(total)


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return tuple(scene.background)
    P = _v(O) + t * _v(D)
    N = P - _v(sphere.center)
    N = N / np.linalg.norm(N)
    i = compute_lighting(tuple(P), tuple(N), tuple(-_v(D)), sphere.specular, scene, options)
    local = i * _v(sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return tuple(float(c) for c in local)
    R = reflect_ray(tuple(-_v(D)), tuple(N))
    reflected = _v(trace_ray(tuple(P), R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options))
    return tuple(float(c) for c in local * (1 - r) + reflected * r)
