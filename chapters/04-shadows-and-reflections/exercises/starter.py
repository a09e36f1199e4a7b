"""Chapter 4, "Shadows and Reflections": your functions.

Write each function below, one exercise at a time, and check it with

    cgfs check chapter4.py --exercise 4.1      (or 4.2, 4.3, reflect-ray, 4.4)

A function that still raises NotImplementedError is replaced by the
reference's, so you can do the exercises in any order and the rest of the
raytracer keeps working.  Your functions call each other by name, as in the
book's pseudocode.

What you may use (see docs/teaching.md, "The student API"):
- scene.spheres: each has .center, .radius, .color, .specular, .reflective
- scene.lights: AmbientLight(.intensity), PointLight(.intensity, .position),
  DirectionalLight(.intensity, .direction)
- scene.background: the colour of a ray that meets nothing
- options.shadow_epsilon, options.reflection_epsilon, options.recursion_depth,
  options.interval (Interval.CLOSED or Interval.OPEN, with .contains(t, t_min, t_max))
- cgfs.vector: add, subtract, scale, dot, length on 3-tuples

Vectors are tuples of three floats; return plain floats and tuples.
"""

import math

from cgfs.scene import AmbientLight, DirectionalLight, PointLight  # noqa: F401
from cgfs.vector import add, dot, length, scale, subtract  # noqa: F401

INF = math.inf


def intersect_ray_sphere(O, D, sphere):
    """IntersectRaySphere (chapter 2): where the ray O + t D meets the sphere.

    Solve a t^2 + b t + c = 0 for the sphere's center and radius.  D is not
    a unit vector.  Return (t1, t2), t1 the root with +sqrt, or (INF, INF)
    when the ray misses.
    """
    raise NotImplementedError


def closest_intersection(O, D, t_min, t_max, scene, options):
    """ClosestIntersection (listing 4.1): the nearest sphere on the ray between t_min and t_max.

    Return (sphere, t), or (None, INF) when no root of any sphere lies in the
    interval.
    """
    raise NotImplementedError


def compute_lighting(P, N, V, s, scene, options):
    """ComputeLighting with shadows (listing 4.3): the light intensity at surface point P.

    N is the unit normal, V points back towards the viewer, s is the specular
    exponent (-1: matte).  A point or directional light adds nothing when a
    shadow ray from P along L meets a sphere between options.shadow_epsilon
    and t_max.
    """
    raise NotImplementedError


def reflect_ray(R, N):
    """ReflectRay (chapter 4): R mirrored about the unit normal N."""
    raise NotImplementedError


def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    """TraceRay (listing 4.2, then 4.4 with reflections): the colour seen along the ray.

    Exercise 4.2: the local colour of the nearest hit, or scene.background.
    Exercise 4.4: mix in the reflected colour, recursing at most
    recursion_depth times.
    """
    raise NotImplementedError
