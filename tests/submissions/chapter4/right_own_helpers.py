"""A right answer in its own style: own vector helpers, the open interval, roots in the other order, ** for the power."""
import math


def _dot(a, b): return sum(x * y for x, y in zip(a, b))
def _sub(a, b): return tuple(x - y for x, y in zip(a, b))
def _mul(k, v): return tuple(k * x for x in v)
def _add(a, b): return tuple(x + y for x, y in zip(a, b))

def intersect_ray_sphere(O, D, sphere):
    co = _sub(O, sphere.center)
    a = _dot(D, D); b = 2 * _dot(co, D); c = _dot(co, co) - sphere.radius ** 2
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf, math.inf
    root = math.sqrt(disc)
    return (-b - root) / (2 * a), (-b + root) / (2 * a)

def closest_intersection(O, D, t_min, t_max, scene, options):
    best, best_t = None, math.inf
    for s in scene.spheres:
        for t in intersect_ray_sphere(O, D, s):
            if t_min < t < t_max and t < best_t:
                best, best_t = s, t
    return best, best_t

def reflect_ray(R, N):
    return _sub(_mul(2 * _dot(N, R), N), R)

def compute_lighting(P, N, V, s, scene, options):
    total = 0.0
    for light in scene.lights:
        kind = type(light).__name__
        if kind == "AmbientLight":
            total += light.intensity
            continue
        if kind == "PointLight":
            L, t_max = _sub(light.position, P), 1
        else:
            L, t_max = light.direction, math.inf
        blocker, _ = closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
        if blocker:
            continue
        nl = _dot(N, L)
        if nl > 0:
            total += light.intensity * nl / (math.sqrt(_dot(N, N)) * math.sqrt(_dot(L, L)))
        if s != -1:
            R = reflect_ray(L, N)
            rv = _dot(R, V)
            if rv > 0:
                total += light.intensity * (rv / (math.sqrt(_dot(R, R)) * math.sqrt(_dot(V, V)))) ** s
    return total

def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    sphere, t = closest_intersection(O, D, t_min, t_max, scene, options)
    if sphere is None:
        return scene.background
    P = _add(O, _mul(t, D))
    N = _sub(P, sphere.center)
    N = _mul(1 / math.sqrt(_dot(N, N)), N)
    local = _mul(compute_lighting(P, N, _mul(-1, D), sphere.specular, scene, options), sphere.color)
    r = sphere.reflective
    if recursion_depth <= 0 or r <= 0:
        return local
    R = reflect_ray(_mul(-1, D), N)
    reflected = trace_ray(P, R, options.reflection_epsilon, math.inf, recursion_depth - 1, scene, options)
    return _add(_mul(1 - r, local), _mul(r, reflected))
