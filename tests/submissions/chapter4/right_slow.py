"""A right answer written the long way: dot products in a loop, the roots through the quadratic formula in its
numerically careful form, every hit collected and sorted, the lights looked up by name each time. About twice
as slow as the book's way, within the limits."""
import math


def _dot(a, b):
    total = 0.0
    for x, y in zip(a, b):
        total = total + x * y
    return total


def _minus(a, b):
    return tuple(x - y for x, y in zip(a, b))


def _times(k, v):
    return tuple(k * x for x in v)


def _norm(v):
    return math.sqrt(_dot(v, v))


def intersect_ray_sphere(O, D, sphere):
    CO = _minus(O, sphere.center)
    a = _dot(D, D)
    b = 2 * _dot(CO, D)
    c = _dot(CO, CO) - sphere.radius * sphere.radius
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b)) if b != 0 else -0.5 * math.sqrt(disc)
    if q == 0:
        return 0.0, 0.0
    return q / a, c / q


def closest_intersection(O, D, t_min, t_max, scene, options):
    found = []
    for sphere in list(scene.spheres):
        for t in intersect_ray_sphere(O, D, sphere):
            if t < math.inf and options.interval.contains(t, t_min, t_max):
                found.append((t, id(sphere), sphere))
    if not found:
        return None, math.inf
    t, _, sphere = min(found, key=lambda item: item[0])
    return sphere, t


def compute_lighting(P, N, V, s, scene, options):
    total = 0.0
    for light in scene.lights:
        name = type(light).__name__
        if name == "AmbientLight":
            total += light.intensity
            continue
        if name == "PointLight":
            L, t_max = _minus(light.position, P), 1.0
        else:
            L, t_max = tuple(light.direction), math.inf
        blocker, _ = closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
        if blocker is not None:
            continue
        n_dot_l = _dot(N, L)
        if n_dot_l > 0:
            total += light.intensity * n_dot_l / (_norm(N) * _norm(L))
        if s != -1:
            R = reflect_ray(L, N)
            r_dot_v = _dot(R, V)
            if r_dot_v > 0:
                total += light.intensity * math.pow(r_dot_v / (_norm(R) * _norm(V)), s)
    return total


def reflect_ray(R, N):
    return _minus(_times(2 * _dot(N, R), N), R)


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return tuple(scene.background)
    P = tuple(o + t * d for o, d in zip(O, D))
    N = _minus(P, sphere.center)
    N = _times(1 / _norm(N), N)
    local = _times(compute_lighting(P, N, _times(-1, D), sphere.specular, scene, options), sphere.color)
    if recursion_depth <= 0 or sphere.reflective <= 0:
        return local
    R = reflect_ray(_times(-1, D), N)
    reflected = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    r = sphere.reflective
    return tuple((1 - r) * a + r * b for a, b in zip(local, reflected))
