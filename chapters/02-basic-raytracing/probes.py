"""Chapter 2's probes: direct calls chosen to exercise each rule the chapter states.

Each probe is a function registered under the contract function it calls and
a name that the exercises' manifests use (``probe = "tangent"``).  It returns
the cases to call, each with the scene and options it runs in and a plain
words ``where`` for messages.  Expected answers are never written here: the
checker computes them with the reference (under both interval conventions)
and with every catalogued mistake, so a probe only has to choose inputs where
the rule it tests makes a difference.

CanvasToViewport's probes use canvases and viewports that are not square, in
two ways that tell the mistakes apart: a wide canvas with a viewport of the
same shape (swapping both widths with both heights changes nothing there)
and a square canvas with a stretched viewport.  Their scenes keep the
default 600 x 600 canvas of a scene file while the canvas drawn is another,
as a render at any size other than the scene file's has it.
"""

from __future__ import annotations

from dataclasses import replace

from cgfs.scene import Scene
from cgfs.teaching.checking.answers import SphereRef
from cgfs.teaching.material import probes as kit
from cgfs.teaching.material.probes import INF, ORIGIN, Case, ProbeLibrary
from cgfs.teaching.material.probes import PROBE_OPTIONS as OPTIONS

library = ProbeLibrary()
probe = library.probe

AHEAD = (0.0, 0.0, 1.0)
#: Not black and not white: a miss that returns either is seen.
BACKGROUND = (40.0, 80.0, 120.0)
RED, GREEN, BLUE, GREY = (255.0, 0.0, 0.0), (0.0, 255.0, 0.0), (0.0, 0.0, 255.0), (128.0, 128.0, 128.0)


def _scene(spheres=(), **viewport) -> Scene:
    """A scene of ``spheres`` on this chapter's background (chapter 2 has no lights)."""
    return kit.scene(spheres, background=BACKGROUND, **viewport)


# ---- CanvasToViewport (listing 2-3) ----


@probe("canvas_to_viewport", "square")
def square():
    scene = _scene()
    return [
        Case((0.0, 0.0), scene, where="the canvas's centre (0, 0) on a 64 x 64 canvas, viewport 1 x 1, d = 1"),
        Case((16.0, 8.0), scene, where="canvas point (16, 8) on a 64 x 64 canvas, viewport 1 x 1, d = 1"),
        Case((-32.0, -32.0), scene, where="the bottom-left corner (-32, -32) of a 64 x 64 canvas, viewport 1 x 1"),
    ]


@probe("canvas_to_viewport", "y_up")
def y_up():
    scene = _scene()
    return [
        Case((-8.0, 24.0), scene, where="canvas point (-8, 24), near the top of a 64 x 64 canvas, viewport 1 x 1"),
    ]


@probe("canvas_to_viewport", "wide_canvas")
def wide_canvas():
    # The scene file's canvas is 1600 x 900; the canvas drawn is 160 x 90.
    scene = _scene(viewport_width=1.6, viewport_height=0.9, canvas_width=1600, canvas_height=900)
    wide = replace(OPTIONS, width=160, height=90)
    return [
        Case(
            (40.0, 30.0),
            scene,
            wide,
            where="canvas point (40, 30) on a 160 x 90 canvas with a 1.6 x 0.9 viewport (d = 1)",
        ),
        Case(
            (-80.0, -12.0),
            scene,
            wide,
            where="canvas point (-80, -12), on the left edge of a 160 x 90 canvas with a 1.6 x 0.9 viewport",
        ),        Case(
            (40.0, 30.0),
            _scene(viewport_width=1.6, viewport_height=1.2, canvas_width=1600, canvas_height=900),
            wide,
            where="canvas point (40, 30) on a 160 x 90 canvas with a 1.6 x 1.2 viewport: its two axes scale apart",
        ),
    ]


@probe("canvas_to_viewport", "stretched")
def stretched():
    scene = _scene(viewport_width=4.0, viewport_height=2.0)
    return [
        Case(
            (16.0, 8.0),
            scene,
            where="canvas point (16, 8) on a square 64 x 64 canvas with a wide 4 x 2 viewport (d = 1)",
        ),
        Case(
            (24.0, -20.0),
            scene,
            where="canvas point (24, -20) on a square 64 x 64 canvas with a wide 4 x 2 viewport (d = 1)",
        ),
    ]


@probe("canvas_to_viewport", "distance")
def distance():
    scene = _scene(viewport_width=2.0, viewport_height=2.0, projection_distance=2.0)
    return [
        Case(
            (8.0, -24.0),
            scene,
            where="canvas point (8, -24) on a 64 x 64 canvas, a 2 x 2 viewport at projection distance d = 2",
        ),
    ]


# ---- IntersectRaySphere (listing 2-5) ----

_BALL = kit.sphere((0, 0, 5))


@probe("intersect_ray_sphere", "roots")
def roots():
    scene = _scene([_BALL, kit.sphere((1, 2, 10), radius=2)])
    return [
        Case((ORIGIN, AHEAD, SphereRef(0)), scene, where="a ray along +z through a sphere of radius 1 at z = 5"),
        Case(
            (ORIGIN, (0.0, 0.0, 2.0), SphereRef(0)),
            scene,
            where="the same ray with D = (0, 0, 2): D is not normalized, so t halves",
        ),
        Case(
            ((0.5, -0.5, 0.0), (0.05, 0.25, 1.0), SphereRef(1)),
            scene,
            where="an oblique ray from (0.5, -0.5, 0) through a sphere of radius 2",
        ),
    ]


@probe("intersect_ray_sphere", "miss")
def miss():
    scene = _scene([_BALL, kit.sphere((3, 0, 8), radius=2)])
    return [
        Case((ORIGIN, (0.0, 1.0, 1.0), SphereRef(0)), scene, where="a ray that passes above the sphere"),
        Case(
            (ORIGIN, (-0.1, 0.0, 1.0), SphereRef(1)),
            scene,
            where="a ray that passes beside a sphere of radius 2",
        ),
    ]


@probe("intersect_ray_sphere", "tangent")
def tangent():
    scene = _scene([kit.sphere((1, 0, 5))])
    return [Case((ORIGIN, AHEAD, SphereRef(0)), scene, where="a ray that grazes the sphere (discriminant exactly 0)")]


@probe("intersect_ray_sphere", "inside_and_behind")
def inside_and_behind():
    scene = _scene([_BALL, kit.sphere((0, 0, -6), radius=2), kit.sphere((0, 0, 5), radius=3)])
    return [
        Case(((0.0, 0.0, 5.0), AHEAD, SphereRef(0)), scene, where="a ray starting at the sphere's centre"),
        Case(
            ((0.0, 1.0, 7.0), AHEAD, SphereRef(2)),
            scene,
            where="a ray from (0, 1, 7), inside a sphere of radius 3 but off its centre",
        ),
        Case((ORIGIN, AHEAD, SphereRef(1)), scene, where="a sphere behind the ray's origin"),
    ]


@probe("intersect_ray_sphere", "ground")
def ground():
    scene = kit.scene_beside(__file__, "official-basic-demo")
    return [
        Case(
            (ORIGIN, (0.1, -0.3, 1.0), kit.largest_sphere(scene)),
            scene,
            where="a camera ray down onto the radius-5000 ground",
        )
    ]


# ---- TraceRay (listing 2-4) ----


@probe("trace_ray", "background")
def background():
    scene = kit.scene_beside(__file__, "official-basic-demo")
    own = _scene([kit.sphere((0, 0, 5), color=RED)])
    return [
        Case((ORIGIN, (0.0, 0.9, 1.0), 1.0, INF), scene, where="a camera ray into the demo's white sky"),
        Case(
            (ORIGIN, (1.0, 0.0, 1.0), 1.0, INF),
            own,
            where=f"a camera ray that misses the only sphere, background {BACKGROUND}",
        ),
    ]


@probe("trace_ray", "hit")
def hit():
    scene = kit.scene_beside(__file__, "official-basic-demo")
    return [
        Case((ORIGIN, (0.05, -0.2, 1.0), 1.0, INF), scene, where="a camera ray onto the demo's red sphere"),
        Case((ORIGIN, (-0.45, 0.05, 1.0), 1.0, INF), scene, where="a camera ray onto the demo's green sphere"),
        Case((ORIGIN, (0.45, -0.4, 1.0), 1.0, INF), scene, where="a camera ray onto the demo's yellow ground"),
    ]


@probe("trace_ray", "nearest")
def nearest():
    row = _scene(
        [kit.sphere((0, 0, 9), color=GREEN), kit.sphere((0, 0, 5), color=RED), kit.sphere((0, 0, 13), color=BLUE)]
    )
    return [
        Case(
            (ORIGIN, AHEAD, 1.0, INF),
            row,
            where="three spheres in a row along the ray: green at z = 9 listed first, red at z = 5 second, blue third",
        )
    ]


@probe("trace_ray", "overlap")
def overlap():
    # Along this ray the small sphere's two roots lie between the big one's: nearest by the near
    # roots is the big sphere, by the far roots (t1 alone) the small one.
    scene = _scene([kit.sphere((0, 2.5, 6), radius=1, color=RED), kit.sphere((0, 0, 6), radius=3, color=BLUE)])
    return [
        Case(
            ((0.0, 2.2, 0.0), AHEAD, 1.0, INF),
            scene,
            where="a ray from (0, 2.2, 0) through two overlapping spheres: a big blue one in front of a small red one "
            "poking out of it (red listed first)",
        )
    ]


@probe("trace_ray", "t_min")
def t_min():
    ahead = kit.sphere((0, 0, 5), color=GREEN)
    near = _scene([kit.sphere((0, 0, 0.5), radius=0.2, color=RED), ahead])
    behind = _scene([ahead, kit.sphere((0, 0, -4), radius=1, color=BLUE)])
    return [
        Case(
            (ORIGIN, AHEAD, 1.0, INF),
            near,
            where="a camera ray (t_min = 1) past a small red sphere between the camera and the projection plane",
        ),
        Case(
            (ORIGIN, AHEAD, 1.0, INF),
            behind,
            where="a camera ray (t_min = 1) with a blue sphere behind the camera (t < 0) and a green one ahead",
        ),
    ]


@probe("trace_ray", "t_max")
def t_max():
    far = _scene([kit.sphere((0, 0, 10), color=BLUE)])
    cut = _scene([kit.sphere((0, 0, 5), radius=1.5, color=RED)])
    return [
        Case((ORIGIN, AHEAD, 1.0, 6.0), far, where="a ray with t_max = 6 towards a sphere at z = 10, beyond it"),
        Case(
            (ORIGIN, AHEAD, 1.0, 5.0),
            cut,
            where="a ray with t_max = 5 into a sphere from z = 3.5 to 6.5: its near side lies inside the interval",
        ),
    ]


@probe("trace_ray", "inside")
def inside():
    scene = _scene([kit.sphere((0, 0, 0), radius=2, color=GREY), kit.sphere((0, 0, 6), color=BLUE)])
    plane = _scene([kit.sphere((0, 0, 1), radius=2, color=RED), kit.sphere((0, 0, 8), color=BLUE)])
    return [
        Case(
            (ORIGIN, AHEAD, 0.001, INF),
            scene,
            where="a ray from the centre of a grey sphere of radius 2, a blue sphere further on",
        ),
        Case(
            (ORIGIN, AHEAD, 1.0, INF),
            plane,
            where="a camera ray (t_min = 1) into a red sphere that the projection plane cuts (from z = -1 to 3)",
        ),
    ]
