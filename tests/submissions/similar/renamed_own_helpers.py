# Chapter 4 -- my raytracer (shadows + reflections)
# written by me :)
import math


def trace_ray(origin, direction, lo, hi, depth, scene, options):
    # follow one ray
    ball, dist = closest_intersection(origin, direction, lo, hi, scene, options)
    if ball is None:
        return scene.background   # nothing there
    point = plus(origin, times(dist, direction))
    normal = minus(point, ball.center)
    normal = times(1 / math.sqrt(inner(normal, normal)), normal)
    here = times(compute_lighting(point, normal, times(-1, direction), ball.specular, scene, options), ball.color)
    refl = ball.reflective
    if depth <= 0 or refl <= 0:
        return here
    bounce = reflect_ray(times(-1, direction), normal)
    there = trace_ray(point, bounce, options.reflection_epsilon, math.inf, depth - 1, scene, options)
    return plus(times(1 - refl, here), times(refl, there))


def reflect_ray(ray, normal):
    return minus(times(2 * inner(normal, ray), normal), ray)


def inner(u, v): return sum(p * q for p, q in zip(u, v))
def minus(u, v): return tuple(p - q for p, q in zip(u, v))
def times(f, v): return tuple(f * p for p in v)
def plus(u, v): return tuple(p + q for p, q in zip(u, v))


def compute_lighting(point, normal, view, shine, scene, options):
    amount = 0.0
    for lamp in scene.lights:
        what = type(lamp).__name__
        if what == "AmbientLight":
            amount += lamp.intensity
            continue
        if what == "PointLight":
            to_light, far = minus(lamp.position, point), 1
        else:
            to_light, far = lamp.direction, math.inf
        hit, _ = closest_intersection(point, to_light, options.shadow_epsilon, far, scene, options)
        if hit:
            continue
        cosine = inner(normal, to_light)
        if cosine > 0:
            amount += lamp.intensity * cosine / (math.sqrt(inner(normal, normal)) * math.sqrt(inner(to_light, to_light)))
        if shine != -1:
            mirror = reflect_ray(to_light, normal)
            rv = inner(mirror, view)
            if rv > 0:
                amount += lamp.intensity * (rv / (math.sqrt(inner(mirror, mirror)) * math.sqrt(inner(view, view)))) ** shine
    return amount


def closest_intersection(origin, direction, lo, hi, scene, options):
    """Nearest sphere along the ray."""
    found, found_t = None, math.inf
    for ball in scene.spheres:
        for t in intersect_ray_sphere(origin, direction, ball):
            if lo < t < hi and t < found_t:
                found, found_t = ball, t
    return found, found_t


def intersect_ray_sphere(origin, direction, ball):
    oc = minus(origin, ball.center)
    a = inner(direction, direction); b = 2 * inner(oc, direction); c = inner(oc, oc) - ball.radius ** 2
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    root = math.sqrt(disc)
    return (-b - root) / (2 * a), (-b + root) / (2 * a)
