"""Chapter 2, "Basic Raytracing": your functions.

Write each function below, one exercise at a time, and check it with

    cgfs check chapter2.py --exercise 2.1      (or 2.2, 2.3)

A function that still raises NotImplementedError is replaced by the
reference's, so you can do the exercises in any order and the rest of the
raytracer keeps working.  Your functions call each other by name, as in the
book's pseudocode (trace_ray calls intersect_ray_sphere).

What you may use (see docs/teaching.md, "The student API"):
- options.width, options.height: the canvas size Cw and Ch, in pixels
- scene.viewport_width, scene.viewport_height: the viewport size Vw and Vh
- scene.projection_distance: d, the distance from the camera to the viewport
- scene.spheres: each has .center, .radius, .color
- scene.background: the colour of a ray that meets nothing
- options.interval (Interval.CLOSED or Interval.OPEN, with .contains(t, t_min, t_max))
- cgfs.vector: add, subtract, scale, dot, length on 3-tuples

Vectors and colours are tuples of three floats; return plain floats and tuples.
"""

import math

from cgfs.vector import add, dot, length, scale, subtract  # noqa: F401

INF = math.inf


def canvas_to_viewport(x, y, scene, options):
    """CanvasToViewport (listing 2-3): the point of the viewport seen through canvas point (x, y).

    Canvas coordinates have their origin in the middle of the canvas and y
    pointing up; x runs from -Cw/2 to Cw/2 and y from -Ch/2 to Ch/2.  The
    result (a 3-tuple) is also the direction D of the ray from the camera; do
    not normalize it.
    """
    raise NotImplementedError


def intersect_ray_sphere(O, D, sphere):
    """IntersectRaySphere (listing 2-5): where the ray O + t D meets the sphere.

    Solve a t^2 + b t + c = 0 for the sphere's center and radius.  D is not
    a unit vector.  Return (t1, t2), t1 the root with +sqrt, or (INF, INF)
    when the ray misses.
    """
    raise NotImplementedError


def trace_ray(O, D, t_min, t_max, scene, options):
    """TraceRay (listing 2-4): the colour of the nearest sphere the ray meets between t_min and t_max.

    Return that sphere's colour as it is (chapter 2 has no lights), or
    scene.background when no root of any sphere lies in the interval.
    """
    raise NotImplementedError
