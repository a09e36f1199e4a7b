"""Chapter 2, "Basic Raytracing": the first raytracer, one Python function per listing.

What chapter 2 builds is the skeleton every later chapter keeps: the main loop
(listing 2-2) asks for one ray per canvas point, CanvasToViewport (2-3) gives
its direction, TraceRay (2-4) finds the nearest sphere with
IntersectRaySphere (2-5), and PutPixel paints the result.  Chapter 2's
TraceRay returns the colour of the sphere it hits, unlit::

    render ─ paint_canvas ─ put_pixel
           ─ pixel_color ─ camera_ray ─ canvas_to_viewport
                         ─ trace_ray ─ intersect_ray_sphere

Later chapters replace some of these by name, as the book rewrites them:
``trace_ray`` (listings 3-3 and 4.4), ``pixel_color`` (chapter 4 passes the
recursion limit) and ``camera_ray`` (listing 5-1).  CanvasToViewport,
IntersectRaySphere, PutPixel and the pixel loop are written once, here;
:mod:`cgfs.listing` (chapter 4) and :mod:`cgfs.camera` (chapter 5) import
them.  As everywhere in the listings, every function receives the ``scene``
it looks at and the ``options`` it obeys and calls the others by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from .options import RenderOptions
from .pixels import new_canvas, row_to_canvas_y
from .scene import Scene, Sphere
from .vector import Vec3, dot, subtract

if TYPE_CHECKING:
    import numpy as np

INF = math.inf


def canvas_to_viewport(x: float, y: float, scene: Scene, options: RenderOptions) -> Vec3:
    """CanvasToViewport (listing 2-3): the point of the viewport seen through canvas ``(x, y)``.

    The result is also the ray direction ``D`` from the camera; it is not
    normalized.  Canvas ``(x, y)`` is a pixel's corner, not its centre.
    """
    return (
        x * scene.viewport_width / options.width,
        y * scene.viewport_height / options.height,
        scene.projection_distance,
    )


def intersect_ray_sphere(O: Vec3, D: Vec3, sphere: Sphere) -> tuple[float, float]:
    """IntersectRaySphere (listing 2-5): the ray parameters where ``O + t D`` meets the sphere.

    Solves ``a t^2 + b t + c = 0`` and returns ``(t1, t2)`` with ``t1`` the
    root taken with ``+sqrt``; a ray that misses gives ``(inf, inf)``.
    """
    r = sphere.radius
    CO = subtract(O, sphere.center)

    a = dot(D, D)
    b = 2 * dot(CO, D)
    c = dot(CO, CO) - r * r

    discriminant = b * b - 4 * a * c
    if discriminant < 0:
        return INF, INF
    if a == 0:  # D = 0, e.g. a point light exactly at P: a ray with no direction meets nothing
        return INF, INF

    t1 = (-b + math.sqrt(discriminant)) / (2 * a)
    t2 = (-b - math.sqrt(discriminant)) / (2 * a)
    return t1, t2


def trace_ray(O: Vec3, D: Vec3, t_min: float, t_max: float, scene: Scene, options: RenderOptions) -> Vec3:
    """TraceRay (listing 2-4): the colour of the nearest sphere the ray meets, or the background.

    A root counts when it lies between ``t_min`` and ``t_max``
    (``options.interval`` says whether the bounds themselves do) and is
    nearer than the best so far; ``t1`` is tested before ``t2``.
    """
    closest_t = INF
    closest_sphere = None
    for sphere in scene.spheres:
        t1, t2 = intersect_ray_sphere(O, D, sphere)
        if options.interval.contains(t1, t_min, t_max) and t1 < closest_t:
            closest_t = t1
            closest_sphere = sphere
        if options.interval.contains(t2, t_min, t_max) and t2 < closest_t:
            closest_t = t2
            closest_sphere = sphere
    if closest_sphere is None:
        return scene.background
    return closest_sphere.color


def camera_ray(x: float, y: float, scene: Scene, options: RenderOptions) -> tuple[Vec3, Vec3]:
    """The main loop's ray through canvas ``(x, y)`` (listing 2-2): ``(O, D)``.

    ``O`` is the camera's position (the origin in chapter 2, anywhere from
    chapter 5 on) and ``D = CanvasToViewport(x, y)``: the camera looks along
    +z with +y up.  Listing 5-1 rotates ``D``.
    """
    return scene.camera_position, canvas_to_viewport(x, y, scene, options)


def pixel_color(x: float, y: float, scene: Scene, options: RenderOptions) -> Vec3:
    """The body of the main loop (listing 2-2): the colour seen through canvas ``(x, y)``.

    The ray is traced from ``t_min = 1``, the projection plane, so nothing
    between the camera and the viewport is drawn.
    """
    O, D = camera_ray(x, y, scene, options)
    return trace_ray(O, D, 1.0, INF, scene, options)


def render(scene: Scene, options: RenderOptions, progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """The main loop (listing 2-2): :func:`pixel_color` at every canvas point; the float canvas."""
    return paint_canvas(lambda x, y: pixel_color(x, y, scene, options), options, progress)


def paint_canvas(
    color_at: Callable[[float, float], Vec3],
    options: RenderOptions,
    progress: Callable[[int, int], None] | None = None,
) -> np.ndarray:
    """The main loop's two loops: ``PutPixel(x, y, color_at(x, y))`` for every canvas point; the float canvas.

    Canvas ``x`` runs over ``-Cw/2 .. Cw/2 - 1`` and ``y`` over
    ``-Ch/2 .. Ch/2 - 1`` (for an odd size these are half-integers, so every
    screen column and row is still painted exactly once).
    ``progress(done, total)`` is called after each canvas column if given.
    """
    width, height = options.width, options.height
    canvas = new_canvas(width, height)
    for column in range(width):
        x = column - width / 2
        for j in range(height):
            y = j - height / 2
            put_pixel(canvas, x, y, color_at(x, y))
        if progress is not None:
            progress(column + 1, width)
    return canvas


def put_pixel(canvas: np.ndarray, x: float, y: float, color: Vec3) -> None:
    """PutPixel (chapter 1): store ``color`` at canvas ``(x, y)``.

    Canvas coordinates have the origin in the middle and ``y`` up; the screen
    column is ``Cw/2 + x`` and the row ``Ch/2 - y - 1``.  The colour is stored
    unclamped; :func:`cgfs.canvas.quantize` clamps and rounds it later.
    """
    height, width = canvas.shape[:2]
    column = int(width / 2 + x)
    row = int(row_to_canvas_y(y, height))  # Ch/2 - y - 1
    if 0 <= column < width and 0 <= row < height:
        canvas[row, column] = color
