"""Chapter 4's probes: direct calls chosen to exercise each rule the chapter states.

Each probe is a function registered under the contract function it calls and
a name that the exercises' manifests use (``probe = "tangent"``).  It returns
the cases to call, each with the scene and options it runs in and a plain
words ``where`` for messages.  Expected answers are never written here: the
checker computes them with the reference (under both interval conventions)
and with every catalogued mistake, so a probe only has to choose inputs where
the rule it tests makes a difference.

Inputs that must lie on a surface (a shadow ray's start, a reflection's) are
found by tracing a real primary ray with the reference, so they carry the
rounding that makes shadow acne happen.

Why one file of 500-odd lines: it is data, 36 probes for the chapter's five
functions in the order of its exercises, each a dozen lines a reader takes
in beside its manifest; the helpers they share are the probe kit's
(:mod:`cgfs.teaching.material.probes`), so nothing here is repeated.
"""

from __future__ import annotations

import math
from dataclasses import replace

from cgfs import listing
from cgfs.pixels import canvas_point
from cgfs.scene import AmbientLight, DirectionalLight, PointLight, Scene
from cgfs.teaching.checking.answers import SphereRef
from cgfs.teaching.material import probes as kit
from cgfs.teaching.material.probes import INF, ORIGIN, Case, ProbeError, ProbeLibrary
from cgfs.teaching.material.probes import PROBE_OPTIONS as OPTIONS
from cgfs.vector import add, dot, length, scale, subtract

library = ProbeLibrary()
probe = library.probe


def _surface(scene: Scene, D, O=ORIGIN, t_min=1.0):
    """``(P, N, V, sphere)`` where the ray ``O + t D`` first meets ``scene``, as trace_ray computes them."""
    return kit.surface(scene, O, D, listing.closest_intersection(O, D, t_min, INF, scene, OPTIONS))


def _acne_points(scene: Scene, count: int):
    """Surface points of primary hits that a shadow ray from ``t_min = 0`` finds blocked by their own sphere."""
    zero = replace(OPTIONS, shadow_epsilon=0.0, interval="open")
    found = []
    for row in range(0, OPTIONS.height, 3):
        for column in range(0, OPTIONS.width, 3):
            D = listing.canvas_to_viewport(*canvas_point(column, row, OPTIONS.width, OPTIONS.height), scene, OPTIONS)
            hit, _ = listing.closest_intersection(ORIGIN, D, 1.0, INF, scene, OPTIONS)
            if hit is None:
                continue
            P, N, V, sphere = _surface(scene, D)
            args = (P, N, V, sphere.specular)
            if listing.compute_lighting(*args, scene, zero) != listing.compute_lighting(*args, scene, OPTIONS):
                found.append((args, f"the surface point {kit.vec(P)} seen through pixel ({column}, {row})"))
                if len(found) == count:
                    return found
    raise ProbeError(f"no acne-prone surface point found in {scene.name}")


# ---- IntersectRaySphere (chapter 2) ----

_BALL = kit.sphere((0, 0, 5))


@probe("intersect_ray_sphere", "roots")
def roots():
    scene = kit.scene([_BALL, kit.sphere((1, 2, 10), radius=2)])
    return [
        Case((ORIGIN, (0.0, 0.0, 1.0), SphereRef(0)), scene, where="a ray along +z through a sphere at z = 5"),
        Case(
            (ORIGIN, (0.0, 0.0, 2.0), SphereRef(0)),
            scene,
            where="the same ray with D = (0, 0, 2): D is not normalized, so t halves",
        ),
        Case(((0.5, -0.5, 0.0), (0.05, 0.25, 1.0), SphereRef(1)), scene, where="an oblique ray from (0.5, -0.5, 0)"),
    ]


@probe("intersect_ray_sphere", "miss")
def miss():
    scene = kit.scene([_BALL])
    return [Case((ORIGIN, (0.0, 1.0, 1.0), SphereRef(0)), scene, where="a ray that passes above the sphere")]


@probe("intersect_ray_sphere", "tangent")
def tangent():
    scene = kit.scene([kit.sphere((1, 0, 5))])
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), SphereRef(0)),
            scene,
            where="a ray that grazes the sphere (discriminant exactly 0)",
        )
    ]


@probe("intersect_ray_sphere", "inside_and_behind")
def inside_and_behind():
    scene = kit.scene([_BALL, kit.sphere((0, 0, -6), radius=2)])
    return [
        Case(((0.0, 0.0, 5.0), (0.0, 0.0, 1.0), SphereRef(0)), scene, where="a ray starting at the sphere's centre"),
        Case((ORIGIN, (0.0, 0.0, 1.0), SphereRef(1)), scene, where="a sphere behind the ray's origin"),
    ]


@probe("intersect_ray_sphere", "ground")
def ground():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case(
            (ORIGIN, (0.1, -0.3, 1.0), kit.largest_sphere(scene)),
            scene,
            where="a camera ray down onto the radius-5000 ground",
        )
    ]


# ---- ClosestIntersection (listing 4.1) ----

_ROW = kit.scene([kit.sphere((0, 0, 9)), kit.sphere((0, 0, 5)), kit.sphere((0, 0, 13))])


@probe("closest_intersection", "nearest")
def nearest():
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF),
            _ROW,
            where="three spheres in a row along the ray, the nearest listed second",
        ),
        Case(
            ((1.0, 0.5, -1.0), (-0.1, -0.05, 1.0), 1.0, INF),
            _ROW,
            where="a ray from (1, 0.5, -1), off the camera, heading back towards -x and -y into the row",
        ),
    ]


@probe("closest_intersection", "miss")
def closest_miss():
    return [Case((ORIGIN, (1.0, 0.0, 0.0), 1.0, INF), _ROW, where="a ray that meets none of the spheres")]


@probe("closest_intersection", "t_min")
def t_min():
    near = kit.scene([kit.sphere((0, 0, 0.6), radius=0.3), kit.sphere((0, 0, 5)), kit.sphere((0, 0, -5))])
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF),
            near,
            where="a sphere between the camera and the projection plane (t < t_min = 1)",
        ),
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 0.001, INF),
            near,
            where="from the origin with t_min = 0.001: the sphere behind (t < 0) must not count",
        ),
    ]


@probe("closest_intersection", "inside")
def inside():
    scene = kit.scene([kit.sphere((0, 0, 0), radius=2), kit.sphere((0, 0, 6))])
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 0.001, INF),
            scene,
            where="a ray from inside a sphere (one root behind, one ahead) with another sphere further on",
        )
    ]


@probe("closest_intersection", "t_max")
def t_max():
    scene = kit.scene([kit.sphere((0, 0, 8)), kit.sphere((0, 0, 2.5), radius=0.5)])
    return [
        Case(
            ((0.0, 0.0, 0.0), (0.0, 0.0, 4.0), 0.001, 1.0),
            scene,
            where="a shadow ray towards a light at (0, 0, 4): only the sphere before the light counts",
        ),
        Case(
            ((0.0, 0.0, 0.0), (0.0, 0.0, 1.5), 0.001, 1.0),
            scene,
            where="a shadow ray towards a light at (0, 0, 1.5): both spheres lie beyond it",
        ),
    ]


@probe("closest_intersection", "bounds")
def bounds():
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 4.0, INF),
            _ROW,
            where="a root exactly at t_min = 4 (either interval convention is right)",
        )
    ]


# ---- ComputeLighting with shadows (listing 4.3) ----

_LIT = kit.sphere((0, 0, 5), specular=10)
_SHADE = [AmbientLight(0.2), PointLight(0.6, (0.0, 4.0, 3.0))]


def _top_of_lit(scene: Scene):
    return _surface(scene, (0.0, 0.19, 1.0))[:3]


@probe("compute_lighting", "ambient")
def ambient():
    scene = kit.scene([_LIT], [AmbientLight(0.35)])
    P, N, V = _top_of_lit(scene)
    twice = kit.scene([_LIT], [PointLight(0.5, (0.0, 4.0, 3.0)), AmbientLight(0.15), AmbientLight(0.2)])
    return [
        Case((P, N, V, 10.0), scene, where=f"only an ambient light of 0.35, at {kit.vec(P)}"),
        Case((P, N, V, -1.0), twice, where=f"a point light listed before two ambient lights (0.15 and 0.2), at "
             f"{kit.vec(P)}"),  # fmt: skip
    ]


@probe("compute_lighting", "diffuse")
def diffuse():
    scene = kit.scene([_LIT], _SHADE)
    P, N, V = _top_of_lit(scene)
    behind = kit.scene([], [AmbientLight(0.2), PointLight(0.6, (0.0, -4.0, 3.0))])
    return [
        Case((P, N, V, -1.0), scene, where=f"a matte point {kit.vec(P)} lit by a point light above it"),
        Case(
            (P, N, V, -1.0),
            behind,
            where=f"the point {kit.vec(P)} with its normal facing away from the light (no sphere in the scene)",
        ),
    ]


@probe("compute_lighting", "specular")
def specular():
    scene = kit.scene(
        [_LIT], [AmbientLight(0.1), PointLight(0.6, (0.0, 2.0, 0.0)), DirectionalLight(0.3, (0.0, 1.0, 0.2))]
    )
    P, N, V = _top_of_lit(scene)
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"a shiny point {kit.vec(P)} (s = 10) under a point and a directional light",
        ),
        Case((P, N, V, -1.0), scene, where=f"the same point {kit.vec(P)} when the sphere is matte (s = -1)"),
        # Listing 4.3 adds the highlight whatever <N, L> is: a light just below the surface, whose reflection
        # still leans towards the viewer.
        Case(
            (P, N, V, 10.0),
            kit.scene([], [AmbientLight(0.1), PointLight(0.6, _under_horizon(P, N, V))]),
            where=f"a shiny point {kit.vec(P)} (s = 10) with a point light just below its surface, no sphere in "
            "the scene: <N, L> < 0, but <R, V> > 0",
        ),
    ]


def _under_horizon(P, N, V):
    """A point just below the tangent plane at ``P``, on the side away from the viewer: <N, L> < 0 < <R, V>."""
    away = subtract(scale(dot(V, N), N), V)  # V's part along the surface, reversed: away from the viewer
    spot = add(P, add(scale(2.0 / length(away), away), scale(-0.05, N)))
    L = subtract(spot, P)
    R = subtract(scale(2 * dot(N, L), N), L)
    if not (dot(N, L) < 0 < dot(R, V)):
        raise ProbeError("the light below the horizon no longer reflects towards the viewer")
    return spot


@probe("compute_lighting", "directional")
def directional():
    scene = kit.scene([_LIT], [AmbientLight(0.2), DirectionalLight(0.5, (0.0, 1.0, 0.3))])
    P, N, V = _top_of_lit(scene)
    return [Case((P, N, V, -1.0), scene, where=f"a matte point {kit.vec(P)} under an ambient and a directional light")]


@probe("compute_lighting", "blocked")
def blocked():
    blocker = kit.sphere((0.0, 2.4, 4.0), radius=0.4)
    scene = kit.scene([_LIT, blocker], _SHADE)
    P, N, V = _top_of_lit(scene)
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"{kit.vec(P)} with a sphere between it and the point light (2 units up of 3.5)",
        )
    ]


@probe("compute_lighting", "beyond_light")
def beyond_light():
    beyond = kit.sphere((0.0, 6.5, 2.5), radius=1.0)
    scene = kit.scene([_LIT, beyond], _SHADE)
    P, N, V = _top_of_lit(scene)
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"{kit.vec(P)} with a sphere on the far side of the point light (t > 1)",
        )
    ]


@probe("compute_lighting", "directional_far")
def directional_far():
    far = kit.sphere((0.0, 60.0, 5.0), radius=3.0)
    scene = kit.scene([_LIT, far], [AmbientLight(0.2), DirectionalLight(0.5, (0.0, 1.0, 0.0))])
    P, N, V = _top_of_lit(scene)
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"{kit.vec(P)} under a directional light blocked by a sphere 55 units away (t_max = inf)",
        )
    ]


@probe("compute_lighting", "two_lights")
def two_lights():
    blocker = kit.sphere((0.0, 2.4, 4.0), radius=0.4)
    lights = [PointLight(0.6, (0.0, 4.0, 3.0)), AmbientLight(0.2), DirectionalLight(0.3, (0.0, 1.0, 0.5))]
    scene = kit.scene([_LIT, blocker], lights)
    P, N, V = _top_of_lit(scene)
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"{kit.vec(P)}: the point light is blocked, the ambient and directional lights after it are not",
        )
    ]


@probe("compute_lighting", "acne")
def acne():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [Case(args, scene, where=f"{where}, shadow_epsilon = 0.001") for args, where in _acne_points(scene, 3)]


@probe("compute_lighting", "epsilon_option")
def epsilon_option():
    P, N, V = _top_of_lit(kit.scene([_LIT], _SHADE))
    L = subtract(_SHADE[1].position, P)
    wide = replace(OPTIONS, shadow_epsilon=0.25)
    cases = []
    # A blocker nearer than t = 0.25 casts no shadow at this epsilon, however near or far it is in units of length:
    # one a tenth of a unit from P (within a constant 0.001) and one more than 0.25 units away (within |L| t).
    for distance, radius in ((0.15, 0.05), (0.6, 0.1)):
        t = distance / length(L)
        blocker = kit.sphere(add(P, scale(t, L)), radius=radius)
        cases.append(
            Case(
                (P, N, V, 10.0),
                kit.scene([_LIT, blocker], _SHADE),
                wide,
                where=f"{kit.vec(P)} with options.shadow_epsilon = 0.25 and a small sphere on the shadow ray at t = "
                f"{t:.2g} ({distance:g} units from P)",
            )
        )
    return cases


# ---- ReflectRay ----


@probe("reflect_ray", "formula")
def reflect_formula():
    scene = kit.scene([])
    s = 1 / math.sqrt(3)
    return [
        Case(((1.0, 2.0, 3.0), (0.0, 1.0, 0.0)), scene, where="R = (1, 2, 3) about N = (0, 1, 0)"),
        Case(((0.3, -2.0, 0.7), (s, s, s)), scene, where="R = (0.3, -2, 0.7) about a diagonal unit normal"),
        Case(((0.0, 0.0, 2.0), (0.0, 0.0, 1.0)), scene, where="R along N comes back unchanged"),
    ]


# ---- TraceRay (listings 4.2 and 4.4) ----

_MIRRORS = kit.scene(
    [
        kit.sphere((0, 0, 0), radius=1, color=(255, 0, 0), specular=50, reflective=0.9),
        kit.sphere((0, 0, 4), radius=1, color=(0, 0, 255), specular=50, reflective=0.9),
    ],
    [AmbientLight(0.2), PointLight(0.6, (0.0, 3.0, 2.0))],
)


@probe("trace_ray", "background")
def background():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [Case((ORIGIN, (0.0, 0.9, 1.0), 1.0, INF, 0), scene, where="a camera ray that meets nothing")]


@probe("trace_ray", "local")
def local():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case((ORIGIN, (0.05, -0.2, 1.0), 1.0, INF, 0), scene, where="a camera ray onto the red sphere, depth 0"),
        Case((ORIGIN, (-0.45, 0.05, 1.0), 1.0, INF, 0), scene, where="a camera ray onto the green sphere, depth 0"),
        Case(
            (ORIGIN, (0.05, -0.2, 1.0), 1.0, INF, 0),
            kit.scene(scene.spheres, [*scene.lights[1:], AmbientLight(0.1), AmbientLight(0.1)]),
            where="the camera ray onto the red sphere, depth 0, with the ambient light listed last, as two of 0.1",
        ),
    ]


@probe("trace_ray", "t_min")
def camera_t_min():
    scene = kit.scene(
        [kit.sphere((0, 0, 0.5), radius=0.2, color=(255, 0, 0)), kit.sphere((0, 0, 5), color=(0, 255, 0))],
        [AmbientLight(0.3), PointLight(0.6, (2.0, 2.0, 0.0))],
    )
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF, 0),
            scene,
            where="a camera ray (t_min = 1) past a small red sphere between the camera and the projection plane",
        )
    ]


@probe("trace_ray", "ground")
def trace_ground():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [Case((ORIGIN, (0.45, -0.4, 1.0), 1.0, INF, 0), scene, where="a camera ray onto the radius-5000 ground")]


@probe("trace_ray", "unit_normal")
def unit_normal():
    big = kit.sphere((0, -50, 8), radius=50, color=(200, 100, 50), specular=10)
    scene = kit.scene([big], [AmbientLight(0.2), PointLight(0.6, (1.0, 3.0, 4.0))])
    return [
        Case(
            (ORIGIN, (0.1, -0.3, 1.0), 1.0, INF, 0),
            scene,
            where="a camera ray onto a highlight on a sphere of radius 50, depth 0",
        )
    ]


@probe("trace_ray", "highlight")
def highlight():
    scene = kit.scene(
        [kit.sphere((0, 0, 4), color=(0, 0, 255), specular=50)], [AmbientLight(0.1), PointLight(0.8, (0.0, 0.0, 0.0))]
    )
    return [
        Case(
            (ORIGIN, (0.02, 0.03, 1.0), 1.0, INF, 0),
            scene,
            where="a camera ray onto a shiny sphere lit from the camera: the highlight faces the viewer",
        )
    ]


@probe("trace_ray", "depth_zero")
def depth_zero():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case(
            (ORIGIN, (-0.6, -0.5, 1.0), 1.0, INF, 0),
            scene,
            where="a camera ray onto the reflective ground with recursion_depth = 0: no reflection",
        )
    ]


@probe("trace_ray", "depth_argument")
def depth_argument():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case(
            (ORIGIN, (0.45, 0.02, 1.0), 1.0, INF, 1),
            scene,
            replace(OPTIONS, recursion_depth=0),
            where="a camera ray onto the blue sphere with recursion_depth = 1 and options.recursion_depth = 0",
        ),
        Case(
            (ORIGIN, (-0.6, -0.5, 1.0), 1.0, INF, 0),
            scene,
            replace(OPTIONS, recursion_depth=5),
            where="a camera ray onto the reflective ground with recursion_depth = 0 and options.recursion_depth = 5",
        ),
    ]


@probe("trace_ray", "not_reflective")
def not_reflective():
    def scene(r):
        return kit.scene(
            [
                kit.sphere((-1.2, 0, 5), color=(255, 0, 0), specular=10, reflective=r),
                kit.sphere((1.2, 0, 5), color=(0, 0, 255), specular=10),
            ],
            [AmbientLight(0.2), PointLight(0.6, (0.0, 3.0, 0.0))],
        )

    return [
        Case(
            (ORIGIN, (-0.24, 0.0, 1.0), 1.0, INF, 2),
            scene(0.0),
            where="a camera ray onto a red sphere at recursion_depth = 2 in a scene where nothing is reflective",
        ),
        Case(
            (ORIGIN, (-0.24, 0.0, 1.0), 1.0, INF, 2),
            scene(0.4),
            where="the same ray and depth when the red sphere is reflective (r = 0.4)",
        ),
    ]


@probe("trace_ray", "bright")
def bright():
    mirror = kit.sphere((0, 0, 4), color=(255, 255, 255), reflective=0.5)
    scene = kit.scene([mirror], [AmbientLight(0.8), PointLight(0.9, (0.0, 0.0, 0.0))], background=(0.0, 0.0, 0.0))
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF, 1),
            scene,
            where="a camera ray onto a white half-mirror lit to 1.7 (a local colour above 255), depth 1",
        )
    ]


@probe("trace_ray", "one_bounce")
def one_bounce():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case((ORIGIN, (0.45, 0.02, 1.0), 1.0, INF, 1), scene, where="a camera ray onto the blue sphere, depth 1"),
        Case((ORIGIN, (0.0, -0.3, 1.0), 1.0, INF, 1), scene, where="a camera ray onto the red sphere, depth 1"),
    ]


@probe("trace_ray", "deep")
def deep():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    return [
        Case(
            (ORIGIN, (-0.1, -0.6, 1.0), 1.0, INF, 3),
            scene,
            where="a camera ray onto the ground between the spheres, depth 3",
        )
    ]


@probe("trace_ray", "facing_mirrors")
def facing_mirrors():
    return [
        Case(
            ((0.0, 0.1, 2.0), (0.0, 0.0, 1.0), 0.001, INF, 5),
            _MIRRORS,
            where="a ray between two facing mirrors, recursion_depth = 5 (the limit must stop it)",
        ),
        Case(
            ((0.0, 0.1, 2.0), (0.0, 0.0, 1.0), 0.001, INF, 0),
            _MIRRORS,
            where="the same ray between the mirrors with recursion_depth = 0",
        ),
    ]


@probe("trace_ray", "reflection_start")
def reflection_start():
    scene = kit.scene_beside(__file__, "official-reflections-demo")
    cases = []
    zero = replace(OPTIONS, reflection_epsilon=0.0, interval="open")
    row = 51
    for column in range(0, OPTIONS.width, 2):
        D = listing.canvas_to_viewport(*canvas_point(column, row, OPTIONS.width, OPTIONS.height), scene, OPTIONS)
        if listing.trace_ray(ORIGIN, D, 1.0, INF, 1, scene, zero) != listing.trace_ray(
            ORIGIN, D, 1.0, INF, 1, scene, OPTIONS
        ):
            cases.append(
                Case((ORIGIN, D, 1.0, INF, 1), scene, where=f"the camera ray through pixel ({column}, {row}), depth 1")
            )
            if len(cases) == 2:
                return cases + _epsilon_along_r()
    raise ProbeError(f"no pixel of row {row} where reflection rays from t = 0 differ in {scene.name}")


def _epsilon_along_r():
    """Reflection rays start at t = epsilon along R itself (R = ReflectRay(-D, N), as long as D), not along a
    unit or a longer R: a small sphere 1.2 to 1.8 units from a mirror's hit point, along the reflected ray,
    is seen with reflection_epsilon = 1 where |D| = 1 (the ray starts 1 unit out) and not where |D| = 2 (2
    units out)."""
    mirror = kit.sphere((0, 0, 5), color=(0, 0, 255), reflective=0.8)
    options = replace(OPTIONS, reflection_epsilon=1.0)
    cases = []
    for size in (1.0, 2.0):
        D = scale(size / length((0.1, 0.0, 1.0)), (0.1, 0.0, 1.0))
        P, N, V, _ = kit.surface(kit.scene([mirror]), ORIGIN, D, listing.closest_intersection(
            ORIGIN, D, 1.0, INF, kit.scene([mirror]), options))  # fmt: skip
        R = listing.reflect_ray(V, N)
        blocker = kit.sphere(add(P, scale(1.5 / length(R), R)), radius=0.3, color=(255, 255, 0))
        scene = kit.scene([mirror, blocker], [AmbientLight(0.4), PointLight(0.6, (2.0, 1.0, 0.0))])
        if listing.closest_intersection(ORIGIN, D, 1.0, INF, scene, options)[0] is not mirror:
            raise ProbeError("the camera ray of the reflection-epsilon probe no longer meets the mirror first")
        seen = "seen" if size == 1.0 else "not seen: it lies within 2 units"
        cases.append(Case((ORIGIN, D, 1.0, INF, 1), scene, options,
                          where=f"a mirror, a camera ray D with |D| = {size:g} (so |R| = {size:g}) and "
                          "reflection_epsilon = 1: a small sphere 1.2 to 1.8 units from the hit point along R is "
                          f"{seen}"))  # fmt: skip
    return cases
