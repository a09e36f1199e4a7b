"""Exact relations between what a student's function returned and what was expected.

When no catalogued mistake explains a function's answers, the checker can
still say *what* differs.  It knows the parts of every expected value
(:mod:`cgfs.chapters.raytracer.terms`: each light's diffuse and specular terms, the
local and reflected colours and the mix weight ``r``, every root on a ray),
so it tests simple relations between them and what came back: "the sum
without the ambient light", "the colour clamped to 0..255", "the roots
negated", "the farthest hit".

A relation is reported only when it holds within rounding on *every* failing
case of the function, and it is stated as what it is, a fact about numbers
("your result equals the reference's without the ambient light's 0.2"),
never as a cause.  :func:`find_relation` returns the first family that
holds, with one sentence per failing case.  A family reads only the parts
its function has in the chapter at hand: chapter 2's and 3's TraceRay (no
recursion) have no mix to relate, so only their colour families apply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from cgfs import listing
from cgfs.interval import Interval
from cgfs.teaching.checking.answers import SphereRef, Task, close
from cgfs.teaching.material.chapter_helpers import Failure, Relation
from cgfs.teaching.material.mistakes import MistakeError, made
from cgfs.teaching.material.student_file import reference_listings

from .terms import TraceParts, clamped, lighting_terms, trace_parts
from .value_relations import (
    constant_factor,
    negated,
    normalized,
    num,
    one_negated,
    permuted,
    pointwise,
    rounded,
    same_vec,
    swapped,
    vec,
)


def find_relation(chapter, function: str, failures: list[Failure], memo: dict | None = None) -> Relation | None:
    """The first relation of ``function``'s kind that holds on all ``failures``, or ``None``.

    ``chapter`` is the chapter's contract (:class:`cgfs.teaching.material.contract.ChapterContract`);
    ``memo`` keeps the parts and variants computed for each task (the checker
    passes one dict for its whole life: they depend on the task alone).
    """
    if not failures:
        return None
    context = _Context(chapter, {} if memo is None else memo)
    table = [(f, context.parts(f.task)) for f in failures]
    if any(p is None for _, p in table):
        return None  # the function has other parts in this chapter
    families = _FAMILIES.get(function, ())
    if function == "trace_ray" and not _recursive(chapter):
        families = _FLAT_TRACE_FAMILIES  # chapters 2 and 3: a colour, no mix
    for name, family in families:
        sentences = family(table, context)
        if sentences is not None and all(sentences):
            return Relation(name, tuple(sentences))
    return None


class _Context:
    """The trusted values a relation reads, computed once per task."""

    def __init__(self, chapter, memo: dict):
        self.chapter, self.memo = chapter, memo

    def parts(self, task: Task):
        key = ("parts", task.id, task.options.interval)
        if key not in self.memo:
            self.memo[key] = parts_of(self.chapter, task)
        return self.memo[key]

    def variant(self, variant: _Variant, task: Task):
        """What the reference with ``variant`` made answers to ``task`` (None if it fails)."""
        key = (variant.id, task.id, task.options.interval)
        if key not in self.memo:
            listings = self.memo.get(variant.id)
            if listings is None:
                try:
                    listings = made([replace(variant, chapter=self.chapter)])
                except MistakeError:  # the chapter's listing has no such expression: the relation is not of it
                    listings = False
                self.memo[variant.id] = listings
            if listings is False:
                return None
            try:
                self.memo[key] = tuple(getattr(listings, variant.function)(*_arguments(task), task.scene, task.options))
            except Exception:  # the variant cannot compute this case: it holds nowhere here
                self.memo[key] = None
        return self.memo[key]


@dataclass(frozen=True)
class _Variant:
    """The reference's function with one expression changed: a relation that holds at every level of a recursion.

    Made like a catalogued mistake (:mod:`cgfs.teaching.material.mistakes`), but it is
    no diagnosis: it only computes what "the mix without its weights, at every
    reflection" gives, to compare with what came back.
    """

    id: str
    function: str
    replace: tuple[tuple[str, str], ...]
    rewrite: None = None
    chapter: object = field(default=None, compare=False)


def parts_of(chapter, task: Task):
    """The parts of ``task``'s expected value that the relations of its function read; None: none apply."""
    args = _arguments(task)
    reference = reference_listings(chapter)
    if task.function == "compute_lighting":
        return lighting_terms(reference, *args, task.scene, task.options)
    if task.function == "trace_ray":
        if not _recursive(chapter):  # chapters 2 and 3: the nearest sphere's colour (lit in 3), no mix
            O, D, t_min, t_max = args
            sphere, _ = listing.closest_intersection(O, D, t_min, t_max, task.scene, task.options)  # 2-4's search
            local = reference.trace_ray(*args, task.scene, task.options)
            return TraceParts(sphere is not None, local, None, 0.0, None if sphere is None else sphere.color)
        return trace_parts(reference, *args, task.scene, task.options)
    if task.function == "closest_intersection":
        O, D, t_min, t_max = args
        roots = [(k, t) for k, s in enumerate(task.scene.spheres) for t in reference.intersect_ray_sphere(O, D, s)]
        return roots, t_min, t_max
    return args


def _recursive(chapter) -> bool:
    """Whether the chapter's TraceRay is listing 4.4's, with a recursion limit and a mix."""
    return "recursion_depth" in chapter.contract.function("trace_ray").parameters


def _arguments(task: Task) -> tuple:
    return tuple(task.scene.spheres[a.index] if isinstance(a, SphereRef) else a for a in task.args)


def _lights(terms, kind=None):
    return [t for t in terms if kind is None or t.kind == kind]


def _light_words(kind: str, terms) -> str:
    """``the point light's`` or ``the point lights'``."""
    names = {"ambient": "ambient light", "point": "point light", "directional": "directional light", None: "light"}
    return f"the {names[kind]}s'" if len(terms) > 1 else f"the {names[kind]}'s"


def _without(kind, part: str):
    """The reference's sum without some lights' terms (``part``: all, diffuse or specular)."""

    def test(f, terms):
        chosen = [t for t in _lights(terms, kind) if not t.blocked]
        if part == "diffuse":
            amount = sum(t.diffuse for t in chosen if t.kind != "ambient")
        elif part == "specular":
            amount = sum(t.specular for t in chosen)
        else:
            amount = sum(t.added for t in chosen)
        if amount == 0 or not close(f.expected - amount, f.got):
            return None
        whose = _light_words(kind, chosen)
        if kind == "ambient":
            return f"your result equals the reference's without {whose} {num(amount)}"
        if part == "all":
            return f"your result equals the reference's without {whose[:-2]} (which adds {num(amount)})"
        return f"your result equals the reference's without {whose} {part} term ({num(amount)})"

    return pointwise(test)


def _blocked_counted(part: str):
    """The reference's sum with the blocked lights (or one of their terms) added."""

    def test(f, terms):
        blocked = [t for t in terms if t.blocked]
        amount = sum(t.diffuse if part == "diffuse" else t.specular if part == "specular" else t.alone for t in blocked)
        if amount == 0 or not close(f.expected + amount, f.got):
            return None
        what = {"all": "", "diffuse": "'s diffuse term", "specular": "'s specular term"}[part]
        lights = "the blocked light" if len(blocked) == 1 else "the blocked lights"
        return (
            f"your result equals the reference's with {lights}{what} counted (+{num(amount)}), "
            "though a sphere blocks it"
        )

    return pointwise(test)


def _lighting_families():
    families = [("without the ambient light", _without("ambient", "all"))]
    for kind in ("point", "directional", None):
        label = f"{kind} lights" if kind else "lights"
        families += [
            (f"without the {label}' diffuse terms", _without(kind, "diffuse")),
            (f"without the {label}' specular terms", _without(kind, "specular")),
        ]
    families += [
        ("without the point lights", _without("point", "all")),
        ("without the directional lights", _without("directional", "all")),
        ("with the blocked lights counted", _blocked_counted("all")),
        ("with the blocked lights' diffuse terms counted", _blocked_counted("diffuse")),
        ("with the blocked lights' specular terms counted", _blocked_counted("specular")),
        ("whole number", pointwise(rounded)),
        ("scaled", constant_factor(lambda f, p: ([f.expected], [f.got]))),
    ]
    return families


def _equals_argument(table, context):
    names = ("R", "N")
    for k, name in enumerate(names):
        for sign, words in ((1.0, name), (-1.0, f"-{name}")):
            if all(same_vec([sign * x for x in p[k]], f.got) for f, p in table):
                return [f"your result equals the argument {words}"] * len(table)
    return None


#: Listing 4.4's mix, as cgfs.listing writes it: the relations below change it at every level.
_MIX = "return add(scale(1 - r, local_color), scale(r, reflected_color))"


def _every_level(variant: _Variant, words: str, needs_reflection: bool = True):
    """A family: the answer equals the reference with ``variant`` made (so at every level of the recursion)."""

    def family(table, context):
        out = []
        for f, parts in table:
            if needs_reflection and (not parts.hit or parts.reflected is None):
                return None
            value = context.variant(variant, f.task)
            if value is None or same_vec(value, f.expected) or not same_vec(value, f.got):
                return None
            out.append(words.format(r=f"{parts.r:g}", s=f"{1 - parts.r:g}"))
        return out

    return family


def _mix_variant(name: str, local: str, reflected: str) -> _Variant:
    return _Variant(
        f"relation:{name}",
        "trace_ray",
        ((_MIX, f"return add(scale({local}, local_color), scale({reflected}, reflected_color))"),),
    )


def _clamped(f, parts):
    c = clamped(f.expected)
    if same_vec(c, f.expected) or not same_vec(c, f.got):
        return None
    return f"your colour is the reference's {vec(f.expected)} clamped to 0..255; {CANVAS_CLAMPS}"


def _unlit(f, parts):
    if not parts.hit or not same_vec(parts.color, f.got):
        return None
    return f"your colour is the sphere's own colour {vec(parts.color)}, as if the light at the point were 1"


def _background(f, parts):
    if not parts.hit or not same_vec(f.task.scene.background, f.got):
        return None
    return "your colour is the scene's background, though the ray hits a sphere"


#: The mixes tried at every reflection: (name, weight of the local colour, of the reflected one, words).
_MIXES = (
    ("reflected colour only", "0.0", "1.0", "your colour is the reflected colour alone at each reflection"),
    (
        "no weights",
        "1.0",
        "1.0",
        "your colour is local + reflected at each reflection, without the weights 1 - r and r",
    ),
    (
        "no local weight",
        "1.0",
        "r",
        "your colour is local + reflected x {r} at each reflection, without the weight 1 - r on the local colour",
    ),
    (
        "no reflected weight",
        "1 - r",
        "1.0",
        "your colour is local x {s} + reflected at each reflection, without the weight r on the reflected colour",
    ),
    (
        "swapped weights",
        "r",
        "1 - r",
        "your colour is local x {r} + reflected x {s} at each reflection: the weights r and 1 - r the other way round",
    ),
)


_CLAMPED_LOCAL = _Variant(
    "relation:local colour clamped",
    "trace_ray",
    (
        (
            "    # If we hit the recursion limit",
            "    local_color = tuple(min(255.0, max(0.0, c)) for c in local_color)\n"
            "    # If we hit the recursion limit",
        ),
    ),
)


CANVAS_CLAMPS = "the colour is clamped only when it is written to the canvas, not inside trace_ray"

#: TraceRay lighting every hit as matte: ComputeLighting given s = -1, not the sphere's specular exponent.
_MATTE = _Variant(
    "relation:matte", "trace_ray", (("closest_sphere.specular, scene, options)", "-1, scene, options)"),)
)
#: The family of :data:`_MATTE`: in chapters 3 and 4 alike (one level, or every level of a recursion).
_MATTE_FAMILY = (
    "s = -1",
    _every_level(
        _MATTE,
        "your colour equals the reference's with every sphere lit as matte (compute_lighting given s = -1, "
        "not the sphere's specular exponent): the highlights are missing",
        needs_reflection=False,
    ),
)


def _colour_families():
    """What any TraceRay's colour may be, whether or not the chapter mixes reflections: the last families tried."""
    return [
        ("unlit", pointwise(_unlit)),
        ("background", pointwise(_background)),
        ("negated", pointwise(negated)),
        ("whole numbers", pointwise(rounded)),
        ("scaled", constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", permuted),
    ]


def _trace_families():
    return [
        ("clamped", pointwise(_clamped)),
        (
            "local colour clamped",
            _every_level(
                _CLAMPED_LOCAL,
                f"your colour equals the reference's with each local colour clamped to 0..255; {CANVAS_CLAMPS}",
                needs_reflection=False,
            ),
        ),
        _MATTE_FAMILY,
        *((name, _every_level(_mix_variant(name, a, b), words)) for name, a, b, words in _MIXES),
        *_colour_families(),
    ]


def _one_root(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if not all(math.isfinite(x) for x in e) or close(e[0], e[1]):
        return None
    for root in e:
        if any(close(root, x) for x in g) and all(close(root, x) or math.isinf(x) for x in g):
            other = next(x for x in e if x != root)
            return f"only one of your roots is the reference's (t = {num(root)}); the other root is {num(other)}"
    return None


def _roots_negated(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if all(math.isfinite(x) for x in e) and same_vec(sorted(-x for x in e), g):
        return "your roots are the reference's negated"
    return None


def _whole(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if not all(math.isfinite(x) for x in e):
        return None
    for rounding in (math.trunc, math.floor, round):
        whole = sorted(float(rounding(x)) for x in e)
        if same_vec(whole, g) and not same_vec(whole, e):
            return f"your roots are the reference's {vec(e)} rounded to whole numbers"
    return None


def _one_ratio(f, p):
    """CanvasToViewport with one axis's viewport-per-canvas ratio used for both."""
    x, y = p[:2]
    scene, options = f.task.scene, f.task.options
    ratios = ((scene.viewport_width / options.width, "the width's ratio Vw / Cw"),
              (scene.viewport_height / options.height, "the height's ratio Vh / Ch"))  # fmt: skip
    for ratio, words in ratios:
        if same_vec([x * ratio, y * ratio, scene.projection_distance], f.got):
            return f"your x and y are both scaled by {words} ({num(ratio)})"
    return None


def _in_interval(f, roots, t_min, t_max):
    return [(k, t) for k, t in roots if math.isfinite(t) and f.task.options.interval.contains(t, t_min, t_max)]


def _hit_words(k, t):
    return f"sphere {k} at t = {num(t)}"


def _farthest(f, p):
    roots, t_min, t_max = p
    inside = _in_interval(f, roots, t_min, t_max)
    if len(inside) < 2 or f.got[0] is None:
        return None
    k, t = max(inside, key=lambda kt: kt[1])
    if f.got[0] == k and close(f.got[1], t) and not close(t, f.expected[1]):
        return f"your hit is the farthest root in the interval ({_hit_words(k, t)}), not the nearest"
    return None


def _outside(f, p):
    roots, t_min, t_max = p
    k, t = f.got
    if k is None or not any(j == k and close(t, u) for j, u in roots):
        return None
    closed = Interval.CLOSED
    if closed.contains(t, t_min, t_max):
        return None
    side = f"below t_min = {num(t_min)}" if t < t_min else f"above t_max = {num(t_max)}"
    return f"your hit, {_hit_words(k, t)}, is a root {side}"


#: TraceRay of chapters 2 and 3 (listings 2-4 and 3-3): the colour families; there is no mix to relate.
_FLAT_TRACE_FAMILIES = [("clamped", pointwise(_clamped)), _MATTE_FAMILY, *_colour_families()]


_FAMILIES = {
    "compute_lighting": _lighting_families(),
    "reflect_ray": [
        ("negated", pointwise(negated)),
        ("equals an argument", _equals_argument),
        ("scaled", constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", permuted),
    ],
    "trace_ray": _trace_families(),
    "intersect_ray_sphere": [
        ("one root", pointwise(_one_root)),
        ("negated", pointwise(_roots_negated)),
        ("whole numbers", pointwise(_whole)),
        ("scaled", constant_factor(lambda f, p: (sorted(f.expected), sorted(f.got)))),
    ],
    "closest_intersection": [
        ("farthest", pointwise(_farthest)),
        ("outside the interval", pointwise(_outside)),
    ],
    "canvas_to_viewport": [
        ("one ratio for both axes", pointwise(_one_ratio)),
        ("a component negated", one_negated),
        ("normalised", pointwise(normalized)),
        ("whole numbers", pointwise(rounded)),
        ("scaled", constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", permuted),
    ],
    "camera_ray": [
        ("O and D swapped", pointwise(swapped)),
        ("normalised", pointwise(normalized)),
        ("a component negated", one_negated),
    ],
}


__all__ = ["find_relation", "parts_of"]
