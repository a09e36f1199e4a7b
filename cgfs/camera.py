"""Chapter 5, "Extending the Raytracer": the camera anywhere, pointing anywhere (listing 5-1).

Until chapter 5 the camera sits where ``[camera] position`` puts it and looks
along +z with +y up.  Listing 5-1 changes the main loop in two places: the
ray's direction is the camera's rotation matrix times CanvasToViewport's
(❶), and its origin is the camera's position (❷).  Both are the ray the
main loop asks for, so chapter 5 replaces one function of chapter 2,
:func:`camera_ray`, and everything else stays as chapter 4 left it::

    render ─ camera_ray ─ canvas_to_viewport   (chapter 2)
                        ─ multiply_mv
           ─ trace_ray ...                      (chapter 4)

The matrix is used as the scene gives it: the official camera demo writes
1/sqrt(2) as 0.7071, so its rows have length 0.99998, and its rays are
those of that matrix, not of an orthonormalised one.
"""

from __future__ import annotations

from .basic_raytracing import canvas_to_viewport
from .options import RenderOptions
from .scene import Matrix3, Scene
from .vector import Vec3, dot


def multiply_mv(M: Matrix3, v: Vec3) -> Vec3:
    """The matrix ``M`` (three rows) times the vector ``v``: ``(<M0, v>, <M1, v>, <M2, v>)``.

    Each component is the dot product of a row with ``v``, summed left to
    right (``MultiplyMV`` of the camera demo).
    """
    return (dot(M[0], v), dot(M[1], v), dot(M[2], v))


def camera_ray(x: float, y: float, scene: Scene, options: RenderOptions) -> tuple[Vec3, Vec3]:
    """The main loop's ray through canvas ``(x, y)`` with the camera placed and turned (listing 5-1): ``(O, D)``.

    ``D = camera.rotation * CanvasToViewport(x, y)`` (❶) and ``O`` is the
    camera's position (❷).
    """
    D = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))
    return scene.camera_position, D
