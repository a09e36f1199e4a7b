"""Chapter 5's probes: direct calls of MultiplyMV and of the camera ray of listing 5-1.

Each probe is registered under the contract function it calls and a name the
exercises' manifests use (``probe = "rows"``).  It returns the cases to call,
each with the scene and options it runs in and a plain-words ``where`` for
messages.  Expected answers are never written here: the checker computes them
with the reference and with every catalogued mistake.

The inputs are chosen so that each rule makes a difference: no matrix is
symmetric (a transposed matrix gives another answer), no two rows are alike,
no row sums to what its diagonal entry gives, vectors have three different
components, and cameras sit away from the origin and off their rotation's
axis (so rotating the position moves it).
"""

from __future__ import annotations

import math
from dataclasses import replace

from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, PointLight, Scene, Sphere
from cgfs.teaching.material import probes as kit
from cgfs.teaching.material.probes import Case, ProbeLibrary

library = ProbeLibrary()
probe = library.probe


def _demo() -> Scene:
    """The official camera demo: chapter 4's scene from (3, 0, 1), turned 45 degrees (0.7071 as written)."""
    return kit.scene_beside(__file__, "official-camera-demo")


def _empty() -> Scene:
    """A scene for calls that read no scene (MultiplyMV)."""
    return Scene(spheres=(), lights=())


def _rotation(yaw_degrees: float, pitch_degrees: float) -> tuple:
    """A turn about y by ``yaw`` after one about x by ``pitch``, by rows: ``R = R_y(yaw) R_x(pitch)``.

    With both angles non-zero the matrix has no symmetry: its transpose (its
    inverse) is another turn.
    """
    a, b = math.radians(yaw_degrees), math.radians(pitch_degrees)
    ca, sa, cb, sb = math.cos(a), math.sin(a), math.cos(b), math.sin(b)
    return (
        (ca, sa * sb, sa * cb),
        (0.0, cb, -sb),
        (-sa, ca * sb, ca * cb),
    )


def _camera(position=(0.0, 0.0, 0.0), rotation=None, **viewport) -> Scene:
    """A small scene seen from ``position`` with ``rotation`` (identity when None), and its viewport."""
    spheres = (Sphere((0.0, -1.0, 3.0), 1.0, (255.0, 0.0, 0.0), 500.0, 0.2),)
    lights = (AmbientLight(0.2), PointLight(0.6, (2.0, 1.0, 0.0)))
    scene = Scene(spheres=spheres, lights=lights, camera_position=tuple(map(float, position)), **viewport)
    if rotation is not None:
        scene = replace(scene, camera_rotation=tuple(tuple(map(float, row)) for row in rotation))
    return scene


def _v(v) -> str:
    return "(" + ", ".join(f"{c:.4g}" for c in v) + ")"


# ---- MultiplyMV ----

#: A matrix with nothing alike: not symmetric, rows and columns all different, rows' sums not their diagonals.
_M = ((1.0, 2.0, 3.0), (-4.0, 5.0, 0.5), (7.0, -8.0, 10.0))


@probe("multiply_mv", "identity")
def identity():
    return [
        Case(
            (((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), (0.3, -1.5, 2.0)),
            _empty(),
            where="the identity matrix times (0.3, -1.5, 2): the vector comes back as it is",
        )
    ]


@probe("multiply_mv", "columns")
def columns():
    return [
        Case(
            (_M, axis),
            _empty(),
            where=f"M = {_M} times {_v(axis)}: the result is M's {name} column",
        )
        for axis, name in (((1.0, 0.0, 0.0), "first"), ((0.0, 0.0, 1.0), "third"))
    ]


@probe("multiply_mv", "rows")
def rows():
    return [
        Case(
            (_M, (0.5, -2.0, 3.0)),
            _empty(),
            where=f"M = {_M} times (0.5, -2, 3): each component is one row's dot product with v",
        ),
        Case(
            (((0.0, 1.0, 0.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)), (1.0, 2.0, 3.0)),
            _empty(),
            where="a matrix that permutes the axes ((0, 1, 0), (0, 0, 1), (1, 0, 0)) times (1, 2, 3)",
        ),
    ]


@probe("multiply_mv", "rotation")
def rotation():
    demo = _demo()
    R = _rotation(30, -20)
    return [
        Case(
            (demo.camera_rotation, (0.25, -0.125, 1.0)),
            demo,
            where="the camera demo's rotation (0.7071 as written) times a viewport point (0.25, -0.125, 1)",
        ),
        Case(
            (R, (-0.4, 0.3, 1.0)),
            _empty(),
            where="a turn of 30 degrees about y after -20 about x, times (-0.4, 0.3, 1)",
        ),
    ]


# ---- The camera ray (listing 5-1) ----


@probe("camera_ray", "identity")
def camera_identity():
    scene = _camera()
    return [
        Case(
            (10.0, -6.0),
            scene,
            where="canvas (10, -6) with the camera of chapters 2 to 4 (at the origin, not turned)",
        )
    ]


@probe("camera_ray", "position")
def camera_position():
    scene = _camera(position=(3.0, -1.0, 2.0))
    return [
        Case(
            (10.0, -6.0),
            scene,
            where="canvas (10, -6) with a camera moved to (3, -1, 2) and not turned: O is where the camera is",
        ),
        Case((0.0, 0.0), scene, where="the centre of the canvas, camera at (3, -1, 2), not turned"),
    ]


@probe("camera_ray", "rotation")
def camera_rotation():
    scene = _camera(rotation=_rotation(30, -20))
    return [
        Case(
            (12.0, 5.0),
            scene,
            where="canvas (12, 5) with a camera at the origin turned 30 degrees about y after -20 about x",
        ),
        Case(
            (0.0, 0.0),
            scene,
            where="the centre of the canvas with the same camera: D is the rotation's third column",
        ),
    ]


@probe("camera_ray", "demo")
def camera_demo():
    scene = _demo()
    return [
        Case(
            (0.0, 0.0), scene, where="the centre of the camera demo's canvas (camera at (3, 0, 1), turned 45 degrees)"
        ),
        Case((-32.0, 31.0), scene, where="the top left pixel's corner of the camera demo, canvas (-32, 31)"),
        Case((20.0, -11.0), scene, where="canvas (20, -11) of the camera demo"),
    ]


@probe("camera_ray", "moved_and_turned")
def moved_and_turned():
    scene = _camera(position=(-2.0, 1.5, 4.0), rotation=_rotation(-50, 25))
    wide = replace(_camera(), viewport_width=2.0, viewport_height=1.0, projection_distance=1.5)
    wide = replace(wide, camera_position=(1.0, 2.0, -3.0), camera_rotation=_rotation(40, 15))
    options = RenderOptions(width=80, height=50)
    return [
        Case(
            (-20.0, 14.0),
            scene,
            where="canvas (-20, 14), camera at (-2, 1.5, 4) turned -50 degrees about y after 25 about x",
        ),
        Case(
            (25.0, -10.0),
            wide,
            options,
            where="canvas (25, -10) of an 80 x 50 canvas, viewport 2 x 1 at d = 1.5, camera at (1, 2, -3) "
            "turned 40 degrees about y after 15 about x",
        ),
    ]


@probe("camera_ray", "not_orthonormal")
def not_orthonormal():
    stretch = ((1.5, 0.2, 0.0), (0.0, 0.8, -0.3), (0.1, 0.0, 1.2))
    scene = _camera(position=(0.5, 0.0, -1.0), rotation=stretch)
    return [
        Case(
            (16.0, 8.0),
            scene,
            where=f"canvas (16, 8) with a camera at (0.5, 0, -1) whose matrix {stretch} is no rotation: "
            "it is used as given, and D is not normalized",
        )
    ]


__all__ = ["library"]
