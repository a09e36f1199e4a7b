"""Primary rays through the canvas, square pixels or not, and the plugin that stretches them.

Mitsuba's ``perspective`` sensor has square pixels: the vertical extent of
its view follows from the horizontal field of view and the film's aspect
ratio, and it refuses a scaled camera transform.  The chapter's
CanvasToViewport scales ``x`` by ``Vw / Cw`` and ``y`` by ``Vh / Ch``, so a
600 x 400 canvas on a 1 x 1 viewport is drawn stretched, as the book's code
and the official demos draw it.

The sensor of :mod:`cgfs.reference.translate` keeps the horizontal field of
view and sends one ray through each pixel corner.  :func:`canvas_direction`
reads from that ray which corner it passes (the canvas ``(x, y)``, in
units of the sensor's square pixels, rounded to the nearest half pixel,
which the float32 direction resolves many times over) and returns
CanvasToViewport's ``D = (x Vw / Cw, y Vh / Ch, d)`` for it, in float64
with the listing's operations: the very ray cgfs traces, square pixels or
not.  The matched integrator starts every primary ray there; for stock
integrators (the physical mode), :class:`StretchedPixels` (plugin
``cgfs_stretched_pixels``) wraps the integrator and hands it that ray.

Importing this module registers the plugin, so it needs a Mitsuba variant
set first (:func:`cgfs.reference.variants.activate`).
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from cgfs.scene import IDENTITY

if mi.variant() is None:
    raise ImportError("cgfs.reference.pixels defines a Mitsuba plugin: set a variant first (cgfs.reference.variants)")

#: Plugin name of :class:`StretchedPixels`.
PLUGIN_NAME = "cgfs_stretched_pixels"


def canvas_direction(sensor_direction, viewport_width, viewport_height, width, height, distance, turn=None):
    """The main loop's ``D`` (float64) for the pixel corner a sensor ray passes through.

    The sensor's pixels are square, ``Vw / Cw`` wide, so the ray meets the
    projection plane at canvas ``(x, y) = (D.x, D.y) Cw / Vw``; each is a
    whole or half number (half for odd sizes), recovered by rounding.
    ``D`` is CanvasToViewport's for that point.  For a turned camera
    (listing 5-1) ``turn`` is ``(rotation, inverse)``, each three rows: the
    sensor's world direction is taken back into the camera's frame with the
    inverse, and ``D`` is the rotation times CanvasToViewport's.
    """
    d = mi.Vector3d(sensor_direction)
    if turn is not None:
        d = rows_times(turn[1], d)
    on_plane = d * (distance / d.z)
    x = dr.round(2.0 * (on_plane.x * width / viewport_width)) * 0.5
    y = dr.round(2.0 * (on_plane.y * width / viewport_width)) * 0.5
    D = mi.Vector3d(x * viewport_width / width, y * viewport_height / height, mi.Float64(distance))
    return D if turn is None else rows_times(turn[0], D)


def rows_times(rows, v) -> mi.Vector3d:
    """The matrix given by its ``rows`` times ``v``: each component a row's dot product, summed left to right."""
    return mi.Vector3d(*(row[0] * v.x + row[1] * v.y + row[2] * v.z for row in rows))


def camera_turn(rotation):
    """``(rotation, inverse)`` as rows of floats, for :func:`canvas_direction`; ``None`` for an unturned camera."""
    rows = tuple(tuple(float(c) for c in row) for row in rotation)
    if rows == IDENTITY:
        return None
    inverse = np.linalg.inv(np.array(rows, dtype=np.float64))
    return rows, tuple(tuple(float(c) for c in row) for row in inverse)


def ray_through(camera, D) -> mi.Ray3f:
    """The Mitsuba ray from the projection plane (``t = 1``) along ``D``, unit length."""
    return mi.Ray3f(mi.Point3f(camera + D), mi.Vector3f(dr.normalize(D)))


def stretch_dict(integrator: dict, scene, options) -> dict:
    """``integrator`` wrapped in :class:`StretchedPixels`, for the scene's canvas and viewport."""
    camera = [float(c) for c in scene.camera_position]
    return {
        "type": PLUGIN_NAME,
        "viewport_width": float(scene.viewport_width),
        "viewport_height": float(scene.viewport_height),
        "width": int(options.width),
        "height": int(options.height),
        "projection_distance": float(scene.projection_distance),
        "camera_x": camera[0],
        "camera_y": camera[1],
        "camera_z": camera[2],
        **{f"camera_rotation_{i}{j}": float(scene.camera_rotation[i][j]) for i in range(3) for j in range(3)},
        "integrator": integrator,
    }


class StretchedPixels(mi.SamplingIntegrator):
    """A stock integrator, given primary rays through non-square canvas pixels."""

    def __init__(self, props):
        super().__init__(props)
        self.inner = props.get("integrator")
        self.geometry = tuple(
            props.get(key) for key in ("viewport_width", "viewport_height", "width", "height", "projection_distance")
        )
        self.camera = mi.Point3d(props.get("camera_x", 0.0), props.get("camera_y", 0.0), props.get("camera_z", 0.0))
        self.turn = camera_turn([[props.get(f"camera_rotation_{i}{j}", IDENTITY[i][j]) for j in range(3)]
                                 for i in range(3)])

    def sample(self, scene, sampler, ray, medium=None, active=True):
        # ---- CanvasToViewport's ray through the sensor ray's pixel corner, then the wrapped integrator ----
        D = canvas_direction(ray.d, *self.geometry, turn=self.turn)
        stretched = mi.RayDifferential3f(ray_through(self.camera, D))
        stretched.time, stretched.wavelengths = ray.time, ray.wavelengths
        return self.inner.sample(scene, sampler, stretched, medium, active)

    def aov_names(self):
        return self.inner.aov_names()

    def to_string(self):
        return f"StretchedPixels[viewport and canvas={self.geometry}, integrator={self.inner}]"


mi.register_integrator(PLUGIN_NAME, lambda props: StretchedPixels(props))
