"""What a chapter's probes vary and what they hold fixed, read from the probes themselves.

A slip shows only on an input where it makes a difference: the ambient light
assigned with ``=`` shows only where the ambient light is not listed first, a
ray's ``O`` forgotten only where ``O`` is not the origin.  Each property below
is a yes-or-no question about one probe case of one graded function.  Over a
function's cases a property is *varied* (yes on some, no on others), *always*
or *never*; a property held fixed is where a slip can hide.
:func:`variation` answers them for every graded function of a chapter;
docs/mistakes.md shows the answer (written by ``scripts/mistakes_doc.py``, so
it cannot drift from the probes), and ``tests/test_probe_inputs.py`` holds the
chapters to what must vary.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from cgfs import listing
from cgfs.scene import NO_SPECULAR, AmbientLight, DirectionalLight, PointLight
from cgfs.teaching.checking.answers import SphereRef
from cgfs.teaching.material.probes import PROBE_OPTIONS
from cgfs.vector import dot, length, scale, subtract

CONTEXT = ("scene", "options")


class Input:
    """One probe case seen by name: ``case.O``, ``case.scene``, ``case.options``."""

    def __init__(self, case, parameters):
        self.scene = case.scene
        self.options = case.options or PROBE_OPTIONS
        names = [p for p in parameters if p not in CONTEXT]
        self.values = {
            n: self.scene.spheres[a.index] if isinstance(a, SphereRef) else a for n, a in zip(names, case.args)
        }

    def __getattr__(self, name):
        try:
            return self.values[name]
        except KeyError:
            raise AttributeError(name) from None


def _unit(v) -> bool:
    return math.isclose(length(v), 1.0, rel_tol=1e-9)


def _negative(v) -> bool:
    return any(c < 0 for c in v)


def _ambient(i: Input) -> list:
    return [light for light in i.scene.lights if isinstance(light, AmbientLight)]


def _shining(i: Input):
    """Each light that is not ambient, with its L at P."""
    for light in i.scene.lights:
        if isinstance(light, PointLight):
            yield light, subtract(light.position, i.P)
        elif isinstance(light, DirectionalLight):
            yield light, light.direction


def _behind_yet_shiny(i: Input) -> bool:
    if i.s == NO_SPECULAR:
        return False
    for _, L in _shining(i):
        R = subtract(scale(2 * dot(i.N, L), i.N), L)
        if dot(i.N, L) <= 0 and dot(R, i.V) > 0:
            return True
    return False


def _blocked(i: Input) -> bool:
    for light, L in _shining(i):
        t_max = 1.0 if isinstance(light, PointLight) else math.inf
        if listing.closest_intersection(i.P, L, i.options.shadow_epsilon, t_max, i.scene, i.options)[0] is not None:
            return True
    return False


def _misses(i: Input) -> bool:
    return listing.closest_intersection(i.O, i.D, 1e-9, math.inf, i.scene, i.options)[0] is None


def _same_ratio(i: Input) -> bool:
    s, o = i.scene, i.options
    return math.isclose(s.viewport_width / o.width, s.viewport_height / o.height, rel_tol=1e-12)


#: The lights of a scene, for every function that lights a point.
_LIGHTS: list[tuple[str, Callable[[Input], bool]]] = [
    ("the ambient light listed first", lambda i: bool(i.scene.lights) and isinstance(i.scene.lights[0], AmbientLight)),
    ("two ambient lights or more", lambda i: len(_ambient(i)) >= 2),
    ("no ambient light", lambda i: not _ambient(i)),
    ("a point light", lambda i: any(isinstance(light, PointLight) for light in i.scene.lights)),
    ("a directional light", lambda i: any(isinstance(light, DirectionalLight) for light in i.scene.lights)),
]

#: A ray's questions, for every function that takes ``O`` and ``D``.
_RAY: list[tuple[str, Callable[[Input], bool]]] = [
    ("O at the origin", lambda i: all(c == 0 for c in i.O)),
    ("|D| = 1", lambda i: _unit(i.D)),
    ("a component of D below 0", lambda i: _negative(i.D)),
    ("the ray meets no sphere", _misses),
]

#: Function -> its questions (those of functions a chapter lacks are never asked).
PROPERTIES: dict[str, list[tuple[str, Callable[[Input], bool]]]] = {
    "canvas_to_viewport": [
        ("a square canvas", lambda i: i.options.width == i.options.height),
        ("Vw / Cw = Vh / Ch", _same_ratio),
        ("x below 0", lambda i: i.x < 0),
        ("y below 0", lambda i: i.y < 0),
        ("d = 1", lambda i: i.scene.projection_distance == 1),
    ],
    "intersect_ray_sphere": [
        *_RAY[:3],
        ("the ray misses the sphere", lambda i: math.isinf(min(listing.intersect_ray_sphere(i.O, i.D, i.sphere)))),
        ("radius 1", lambda i: i.sphere.radius == 1),
    ],
    "closest_intersection": [
        *_RAY,
        ("t_min = 1", lambda i: i.t_min == 1),
        ("t_max infinite", lambda i: math.isinf(i.t_max)),
        ("one sphere", lambda i: len(i.scene.spheres) == 1),
    ],
    "compute_lighting": [
        *_LIGHTS,
        ("|N| = 1", lambda i: _unit(i.N)),
        ("|V| = 1", lambda i: _unit(i.V)),
        ("matte (s = -1)", lambda i: i.s == NO_SPECULAR),
        ("a light with <N, L> <= 0 and <R, V> > 0", _behind_yet_shiny),
        ("a light blocked by a sphere", _blocked),
        ("a component of P below 0", lambda i: _negative(i.P)),
    ],
    "reflect_ray": [
        ("|N| = 1", lambda i: _unit(i.N)),
        ("a component of R below 0", lambda i: _negative(i.R)),
    ],
    "trace_ray": [
        *_RAY,
        ("t_min = 1", lambda i: i.t_min == 1),
        ("t_max infinite", lambda i: math.isinf(i.t_max)),
        ("recursion depth 0", lambda i: i.values.get("recursion_depth", 0) == 0),
        ("a reflective sphere", lambda i: any(s.reflective > 0 for s in i.scene.spheres)),
        *_LIGHTS,
    ],
    "multiply_mv": [
        ("M the identity", lambda i: [list(r) for r in i.M] == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]),
        ("M symmetric", lambda i: all(i.M[a][b] == i.M[b][a] for a in range(3) for b in range(3))),
        ("a component of v below 0", lambda i: _negative(i.v)),
    ],
    "camera_ray": [
        ("the camera at the origin", lambda i: all(c == 0 for c in i.scene.camera_position)),
        ("the camera not turned", lambda i: [list(r) for r in i.scene.camera_rotation]
         == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]),  # fmt: skip
        ("Vw / Cw = Vh / Ch", _same_ratio),
        ("x below 0", lambda i: i.x < 0),
        ("y below 0", lambda i: i.y < 0),
    ],
}


def variation(chapter) -> dict[str, dict[str, list[str]]]:
    """For each graded function with probes: its properties ``varied``, ``always`` true and ``never`` true.

    ``chapter`` is a :class:`cgfs.teaching.material.chapter.Chapter`; a
    function's cases are those of every probe its checks use.  Lights are
    asked about only where the function reads them (chapter 2's TraceRay
    does not light).
    """
    out = {}
    for function in chapter.functions:
        names = sorted({c.probe for e in chapter.exercises for c in e.checks if c.function == function and c.probe})
        cases = [case for name in names for case in chapter.probes.cases(function, name)]
        if not cases or function not in PROPERTIES:
            continue
        parameters = chapter.contract.contract.parameters(function)
        inputs = [Input(case, parameters) for case in cases]
        questions = PROPERTIES[function]
        if function == "trace_ray" and not any(i.scene.lights for i in inputs):
            questions = [q for q in questions if q not in _LIGHTS]
        if "recursion_depth" not in parameters:
            questions = [q for q in questions if q[0] not in ("recursion depth 0", "a reflective sphere")]
        result = {"varied": [], "always": [], "never": []}
        for label, question in questions:
            answers = {bool(question(i)) for i in inputs}
            result["varied" if len(answers) == 2 else "always" if True in answers else "never"].append(label)
        out[function] = result
    return out


__all__ = ["PROPERTIES", "variation"]
