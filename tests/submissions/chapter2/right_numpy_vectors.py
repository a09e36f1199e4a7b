"""A right answer written with numpy throughout: arrays for vectors, numpy scalars for numbers."""
import numpy as np


def canvas_to_viewport(x, y, scene, options):
    scale = np.array([scene.viewport_width / options.width, scene.viewport_height / options.height])
    return np.append(np.array([x, y]) * scale, scene.projection_distance)


def intersect_ray_sphere(O, D, sphere):
    D = np.asarray(D, dtype=float)
    CO = np.asarray(O, dtype=float) - np.asarray(sphere.center, dtype=float)
    a = np.dot(D, D)
    b = 2 * np.dot(CO, D)
    c = np.dot(CO, CO) - sphere.radius**2
    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return np.array([np.inf, np.inf])
    root = np.sqrt(discriminant)
    return np.array([(-b + root) / (2 * a), (-b - root) / (2 * a)])


def trace_ray(O, D, t_min, t_max, scene, options):
    nearest, color = np.inf, np.asarray(scene.background, dtype=float)
    for sphere in scene.spheres:
        for t in intersect_ray_sphere(O, D, sphere):
            if options.interval.contains(t, t_min, t_max) and t < nearest:
                nearest, color = t, np.asarray(sphere.color, dtype=float)
    return color
