"""Chapter 3, "Light": your functions.

Write each function below, one exercise at a time, and check it with

    cgfs check chapter3.py --exercise 3.1      (or 3.2, 3.3)

A function that still raises NotImplementedError is replaced by the
reference's, so you can do the exercises in any order and the rest of the
raytracer keeps working.  Exercises 3.1 and 3.2 are the same function,
compute_lighting: write the diffuse part first (3.1), then add the specular
term to it (3.2).  Your functions call each other by name, as in the book's
pseudocode, and trace_ray may call chapter 2's IntersectRaySphere as
intersect_ray_sphere(O, D, sphere) without writing it (the reference's is
used; write your own chapter-2 version in this file to use yours).

What you may use (see docs/teaching.md, "The student API"):
- scene.spheres: each has .center, .radius, .color, .specular (-1: matte)
- scene.lights: AmbientLight(.intensity), PointLight(.intensity, .position),
  DirectionalLight(.intensity, .direction)
- scene.background: the colour of a ray that meets nothing
- options.interval (Interval.CLOSED or Interval.OPEN, with .contains(t, t_min, t_max))
- cgfs.vector: add, subtract, scale, dot, length on 3-tuples

Vectors are tuples of three floats; return plain floats and tuples.
"""

import math

from cgfs.scene import AmbientLight, DirectionalLight, PointLight  # noqa: F401
from cgfs.vector import add, dot, length, scale, subtract  # noqa: F401

INF = math.inf


def compute_lighting(P, N, V, s, scene, options):
    """ComputeLighting (listings 3-1 and 3-2): the light intensity at surface point P.

    N is the surface normal (not always a unit vector), V points back towards
    the viewer, s is the specular exponent (-1: matte, no specular term).
    Add up every light of scene.lights: an ambient light's intensity; for a
    point light (L = position - P) or a directional one (L = its direction),
    the diffuse term i <N, L> / (|N| |L|) when <N, L> > 0, and, unless
    s == -1, the specular term i (<R, V> / (|R| |V|))^s with
    R = 2 N <N, L> - L, when <R, V> > 0.
    """
    raise NotImplementedError


def trace_ray(O, D, t_min, t_max, scene, options):
    """TraceRay (listing 3-3): the lit colour of the nearest sphere on the ray O + t D.

    Find the nearest root t of any sphere with t between t_min and t_max
    (intersect_ray_sphere(O, D, sphere) gives both roots); none: return
    scene.background.  Otherwise P = O + t D, N = P - center divided by its
    length, and return the sphere's colour times
    compute_lighting(P, N, -D, sphere.specular, scene, options).
    """
    raise NotImplementedError
