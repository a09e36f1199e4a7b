"""Chapter 3's probes: direct calls chosen so that each rule of listings 3-1 to 3-3 makes a difference.

Each probe is registered under the contract function it calls and the name an
exercise's manifest uses (``probe = "lengths"``), and returns the cases to
call, each with its scene and plain words for messages.  Expected answers are
never written here: the checker computes them with the reference and with
every catalogued mistake.  So a probe only chooses inputs where a rule shows:

- normals that are not unit vectors and point lights far from ``P``, so that
  dividing by ``|N| |L|``, by ``|L|`` alone or by ``|N|`` alone all differ;
- lights behind the surface, so that a missing ``<N, L> > 0`` test and a
  reversed ``L`` both show (one subtracts light, the other adds it);
- scenes with several lights besides the ambient one, so that the ambient
  light added once per light is more than the ambient light once;
- highlights seen with a ``V`` that is not a unit vector, exponents other
  than 1, and reflections that face away from the viewer for an even and an
  odd exponent;
- TraceRay on spheres whose radius is not 1 and whose colour is not a
  primary, at highlights brighter than 1, and on rays whose farther root
  lies on another side of the sphere.

Surface points are found by tracing real camera rays with the reference, as
listing 3-3 computes them (``P = O + t D``, ``N`` divided by its length,
``V = -D``).
"""

from __future__ import annotations

from cgfs import basic_raytracing
from cgfs.pixels import canvas_point
from cgfs.scene import NO_SPECULAR, AmbientLight, DirectionalLight, PointLight, Scene
from cgfs.teaching.material import probes as kit
from cgfs.teaching.material.probes import INF, ORIGIN, Case, ProbeLibrary
from cgfs.teaching.material.probes import PROBE_OPTIONS as OPTIONS
from cgfs.vector import scale

library = ProbeLibrary()
probe = library.probe


def _nearest(scene: Scene, O, D, t_min=1.0):
    """The nearest root in ``(t_min, inf)`` and its sphere, as listing 3-3's search finds them."""
    best, hit = INF, None
    for sphere in scene.spheres:
        for t in basic_raytracing.intersect_ray_sphere(O, D, sphere):
            if t_min < t < best:
                best, hit = t, sphere
    return hit, best


def _surface(scene: Scene, D, O=ORIGIN):
    """``(P, N, V, sphere)`` where the camera ray ``O + t D`` first meets ``scene``, as trace_ray computes them."""
    return kit.surface(scene, O, D, _nearest(scene, O, D))


def _pixels(scene: Scene, pixels):
    """``(D, where)`` of the camera rays through ``pixels`` of the 64 x 64 canvas."""
    rays = []
    for column, row in pixels:
        x, y = canvas_point(column, row, OPTIONS.width, OPTIONS.height)
        rays.append((basic_raytracing.canvas_to_viewport(x, y, scene, OPTIONS), f"pixel ({column}, {row})"))
    return rays


# ---- ComputeLighting, diffuse (listing 3-1; s = -1) ----

#: A point on top of a unit sphere at (0, 0, 5), facing up, and the view back to the camera.
_TOP = (0.0, 1.0, 5.0)
_UP = (0.0, 1.0, 0.0)
_VIEW = (0.0, -1.0, -5.0)
#: A point light far above and to the side of _TOP (|L| = 6), one below it, a directional light from above.
_ABOVE = PointLight(0.6, (2.0, 6.0, 2.0))
_BELOW = PointLight(0.6, (1.0, -3.0, 3.0))
_SKY = DirectionalLight(0.3, (1.0, 4.0, 4.0))
#: _VIEW as a unit vector, and a point light behind and above _TOP whose reflection leans gently towards it.
_UNIT_VIEW = scale(1.0 / (26.0**0.5), _VIEW)
_BEHIND_ABOVE = PointLight(0.6, (0.0, 1.5, 5.5))
#: A point light just under the plane of _TOP's surface, on the side away from the camera.
_UNDER_HORIZON = PointLight(0.6, (0.0, 0.5, 7.0))


@probe("compute_lighting", "ambient")
def ambient():
    return [
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.35)]),
            where="only an ambient light of 0.35",
        ),
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.15), AmbientLight(0.2)]),
            where="two ambient lights, of 0.15 and 0.2",
        ),
    ]


@probe("compute_lighting", "point")
def point():
    return [
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.2), _ABOVE]),
            where=f"a matte point {kit.vec(_TOP)} facing up, a point light 0.6 at {kit.vec(_ABOVE.position)} "
            "(6 units away)",
        ),
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[_ABOVE, AmbientLight(0.2)]),
            where="the same point and lights, the point light listed before the ambient one",
        ),
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.2), _BELOW]),
            where=f"the same point with the point light below the surface, at {kit.vec(_BELOW.position)}",
        ),
    ]


@probe("compute_lighting", "directional")
def directional():
    under = DirectionalLight(0.3, (0.5, -2.0, 1.0))
    return [
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.2), _SKY]),
            where=f"a matte point {kit.vec(_TOP)} facing up, a directional light 0.3 along {kit.vec(_SKY.direction)}",
        ),
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.2), under]),
            where=f"the same point with a directional light along {kit.vec(under.direction)}, from below the surface",
        ),
    ]


@probe("compute_lighting", "lengths")
def lengths():
    return [
        Case(
            (_TOP, (0.0, 2.0, 0.0), _VIEW, NO_SPECULAR),
            kit.scene(lights=[AmbientLight(0.1), _ABOVE]),
            where=f"a normal N = (0, 2, 0) of length 2 and a point light 6 units away, at {kit.vec(_ABOVE.position)}",
        ),
        Case(
            (_TOP, (0.0, 0.0, -0.5), _VIEW, NO_SPECULAR),
            kit.scene(lights=[DirectionalLight(0.4, (1.0, 2.0, -2.0))]),
            where="a normal N = (0, 0, -0.5) of length 0.5 and a directional light along (1, 2, -2) (length 3)",
        ),
    ]


@probe("compute_lighting", "behind")
def behind():
    lights = [AmbientLight(0.2), _BELOW, DirectionalLight(0.3, (0.0, -1.0, 0.5)), _ABOVE]
    return [
        Case(
            (_TOP, _UP, _VIEW, NO_SPECULAR),
            kit.scene(lights=lights),
            where=f"a point {kit.vec(_TOP)} facing up with two lights below its surface and one above",
        )
    ]


@probe("compute_lighting", "diffuse_demo")
def diffuse_demo():
    scene = kit.scene_beside(__file__, "official-diffuse-demo")
    cases = []
    for D, where in _pixels(scene, [(32, 40), (14, 29), (50, 33), (40, 60), (20, 55)]):
        P, N, V, _ = _surface(scene, D)
        cases.append(
            Case((P, N, V, NO_SPECULAR), scene, where=f"the diffuse demo's surface point {kit.vec(P)} ({where})")
        )
    return cases


# ---- ComputeLighting, specular (listing 3-2; s > 0) ----

#: A shiny point lit by a point light so that its reflection comes back close to the viewer.
_SHINY_LIGHT = PointLight(0.6, (0.0, 5.0, 6.0))


def _shiny_point():
    scene = kit.scene([kit.sphere((0, 0, 5), specular=10)], [AmbientLight(0.1), _SHINY_LIGHT])
    P, N, V, _ = _surface(scene, (0.0, 0.19, 1.0))
    return P, N, V


@probe("compute_lighting", "highlight")
def highlight():
    P, N, V = _shiny_point()
    scene = kit.scene(lights=[AmbientLight(0.1), _SHINY_LIGHT])
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"a shiny point {kit.vec(P)} (s = 10) near the highlight of a point light",
        ),
        Case((P, N, V, 3.0), scene, where=f"the same point {kit.vec(P)} with s = 3"),
        # Listing 3-2 adds the highlight whatever <N, L> is: here the light is below the surface (<N, L> < 0),
        # and yet its reflection R leans towards the viewer (<R, V> > 0).
        Case(
            (_TOP, _UP, _VIEW, 10.0),
            kit.scene(lights=[AmbientLight(0.1), _UNDER_HORIZON]),
            where=f"a shiny point {kit.vec(_TOP)} (s = 10) with a point light just below its surface, at "
            f"{kit.vec(_UNDER_HORIZON.position)}: <N, L> < 0, but <R, V> > 0",
        ),
        # The highlight counts wherever <R, V> > 0, however small: here |V| = 1 and <R, V> is about 0.39.
        Case(
            (_TOP, _UP, _UNIT_VIEW, 3.0),
            kit.scene(lights=[AmbientLight(0.1), _BEHIND_ABOVE]),
            where=f"a shiny point {kit.vec(_TOP)} (s = 3) seen along a unit V, with a point light behind and above "
            f"it at {kit.vec(_BEHIND_ABOVE.position)}: 0 < <R, V> < 1",
        ),
    ]


@probe("compute_lighting", "specular_directional")
def specular_directional():
    P, N, V = _shiny_point()
    scene = kit.scene(lights=[AmbientLight(0.1), DirectionalLight(0.5, (0.1, 1.0, 0.8))])
    return [
        Case(
            (P, N, V, 20.0),
            scene,
            where=f"a shiny point {kit.vec(P)} (s = 20) under a directional light along (0.1, 1, 0.8)",
        )
    ]


@probe("compute_lighting", "facing_away")
def facing_away():
    P, N, V = _shiny_point()
    # A light in front, near the camera: <N, L> > 0, but the normal leans up, so the reflection of L leaves
    # upwards, away from the viewer (<R, V> < 0).
    scene = kit.scene(lights=[AmbientLight(0.1), PointLight(0.6, (0.0, 0.9, 0.0))])
    return [
        Case(
            (P, N, V, 10.0),
            scene,
            where=f"{kit.vec(P)} (s = 10) lit from beside the camera: the normal leans up, so R points away from V",
        ),
        Case((P, N, V, 3.0), scene, where=f"the same point {kit.vec(P)} with s = 3"),
    ]


@probe("compute_lighting", "matte")
def matte():
    P, N, V = _shiny_point()
    scene = kit.scene(lights=[AmbientLight(0.1), _SHINY_LIGHT])
    return [
        Case(
            (P, N, V, NO_SPECULAR),
            scene,
            where=f"the point {kit.vec(P)} near the highlight on a matte sphere (s = -1)",
        ),
        Case(
            (P, scale(2.0, N), V, NO_SPECULAR),
            scene,
            where=f"the same matte point {kit.vec(P)} with a normal of length 2 (only the diffuse term: its cosine)",
        ),
    ]


@probe("compute_lighting", "specular_demo")
def specular_demo():
    scene = kit.scene_beside(__file__, "official-specular-demo")
    cases = []
    for D, where in _pixels(scene, [(35, 40), (14, 29), (50, 33), (40, 60), (27, 45)]):
        P, N, V, sphere = _surface(scene, D)
        cases.append(
            Case(
                (P, N, V, sphere.specular),
                scene,
                where=f"the specular demo's surface point {kit.vec(P)} ({where}, s = {sphere.specular:g})",
            )
        )
    return cases


# ---- TraceRay (listing 3-3) ----

_LIT = [AmbientLight(0.2), PointLight(0.6, (2.0, 1.0, 0.0)), DirectionalLight(0.2, (1.0, 4.0, 4.0))]


@probe("trace_ray", "background")
def background():
    return [
        Case(
            (ORIGIN, (0.0, 0.9, 1.0), 1.0, INF),
            kit.scene([kit.sphere((0, 0, 5))], _LIT, background=(10.0, 20.0, 30.0)),
            where="a camera ray that passes above the only sphere (background (10, 20, 30))",
        ),
        Case(
            (ORIGIN, (0.3, 0.45, 1.0), 1.0, INF),
            kit.scene_beside(__file__, "official-specular-demo"),
            where="a camera ray of the specular demo that meets nothing",
        ),
    ]


@probe("trace_ray", "lit_colour")
def lit_colour():
    scene = kit.scene_beside(__file__, "official-specular-demo")
    return [
        Case((ORIGIN, (0.05, -0.2, 1.0), 1.0, INF), scene, where="a camera ray onto the demo's red sphere"),
        Case((ORIGIN, (-0.45, 0.05, 1.0), 1.0, INF), scene, where="a camera ray onto the demo's green sphere"),
        Case(
            (ORIGIN, (0.05, -0.2, 1.0), 1.0, INF),
            kit.scene(scene.spheres, [*scene.lights[1:], AmbientLight(0.1), AmbientLight(0.1)]),
            where="the camera ray onto the red sphere with the ambient light listed last, as two of 0.1",
        ),
        Case(
            (ORIGIN, (0.5, 0.1, 1.0), 1.0, INF),
            kit.scene([kit.sphere((1, 0, 4), specular=-1)], _LIT),
            where="a camera ray onto a matte sphere of colour (200, 100, 50)",
        ),        Case(
            ((1.0, 0.2, 0.0), (0.0, 0.0, 1.0), 1.0, INF),
            kit.scene([kit.sphere((1, 0, 4), specular=-1)], _LIT),
            where="a ray from (1, 0.2, 0), beside the camera, onto a matte sphere of colour (200, 100, 50)",
        ),
    ]


@probe("trace_ray", "bright")
def bright():
    scene = kit.scene(
        [kit.sphere((0, 0, 4), color=(200, 100, 50), specular=50)],
        [AmbientLight(0.3), PointLight(0.9, (0.0, 0.0, 0.0))],
    )
    return [
        Case(
            (ORIGIN, (0.02, 0.03, 1.0), 1.0, INF),
            scene,
            where="a camera ray onto a highlight lit above 1 (ambient 0.3, a point light 0.9 at the camera)",
        )
    ]


@probe("trace_ray", "unit_normal")
def unit_normal():
    big = kit.sphere((0, -50, 8), radius=50, color=(200, 100, 50), specular=10)
    small = kit.sphere((0.4, 0.0, 3.0), radius=0.25, color=(50, 150, 250), specular=20)
    lights = [AmbientLight(0.2), PointLight(0.6, (1.0, 3.0, 4.0))]
    return [
        Case(
            (ORIGIN, (0.1, -0.3, 1.0), 1.0, INF),
            kit.scene([big], lights),
            where="a camera ray onto a highlight on a sphere of radius 50",
        ),
        Case(
            (ORIGIN, (0.15, 0.02, 1.0), 1.0, INF),
            kit.scene([small], [AmbientLight(0.2), PointLight(0.6, (0.0, 2.0, 0.0))]),
            where="a camera ray onto a shiny sphere of radius 0.25",
        ),
    ]


@probe("trace_ray", "view")
def view():
    scene = kit.scene(
        [kit.sphere((0, 0, 4), color=(0, 0, 255), specular=50)], [AmbientLight(0.1), PointLight(0.8, (0.0, 0.0, 0.0))]
    )
    return [
        Case(
            (ORIGIN, (0.02, 0.03, 1.0), 1.0, INF),
            scene,
            where="a camera ray onto a shiny sphere lit from the camera: the highlight faces the viewer",
        )
    ]


@probe("trace_ray", "nearest_root")
def nearest_root():
    scene = kit.scene(
        [kit.sphere((0, 0, 5), specular=10), kit.sphere((0.0, -0.3, 7.0), color=(0, 255, 0), specular=10)],
        [AmbientLight(0.2), PointLight(0.6, (0.0, 5.0, 0.0)), DirectionalLight(0.2, (0.0, -1.0, 1.0))],
    )
    return [
        Case(
            (ORIGIN, (0.05, 0.1, 1.0), 1.0, INF),
            scene,
            where="a camera ray through a sphere, lit on its near side (its far side faces the other way)",
        ),
        Case(
            (ORIGIN, (0.0, -0.12, 1.0), 1.0, INF),
            scene,
            where="a camera ray through a sphere at z = 5 and on into one at z = 7",
        ),
    ]


@probe("trace_ray", "t_min")
def camera_t_min():
    scene = kit.scene(
        [kit.sphere((0, 0, 0.5), radius=0.2, color=(255, 0, 0)), kit.sphere((0, 0, 5), color=(0, 255, 0))],
        [AmbientLight(0.3), PointLight(0.6, (2.0, 2.0, 0.0))],
    )
    around = kit.scene(
        [kit.sphere((0, 0, 1.5), color=(255, 0, 0)), kit.sphere((0, 0, 5), color=(0, 255, 0))],
        [AmbientLight(0.3), PointLight(0.6, (0.0, 0.5, 2.0))],
    )
    return [
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF),
            scene,
            where="a camera ray (t_min = 1) past a small red sphere between the camera and the projection plane",
        ),
        Case(
            (ORIGIN, (0.0, 0.0, 1.0), 1.0, INF),
            around,
            where="a camera ray (t_min = 1) into a red sphere that holds the projection plane: its near root "
            "(t = 0.5) is below t_min, so the far root (t = 2.5), on the inside of its back, is the hit",
        ),
    ]


@probe("trace_ray", "ground")
def ground():
    scene = kit.scene_beside(__file__, "official-specular-demo")
    return [Case((ORIGIN, (0.45, -0.4, 1.0), 1.0, INF), scene, where="a camera ray onto the radius-5000 ground")]
