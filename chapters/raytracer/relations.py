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

import itertools
import math
from dataclasses import dataclass, field, replace

from cgfs import listing
from cgfs.interval import Interval
from cgfs.teaching.checking.answers import SphereRef, Task, close
from cgfs.teaching.material.chapter_helpers import Failure, Relation
from cgfs.teaching.material.mistakes import made
from cgfs.teaching.material.student_file import reference_listings

from .terms import TraceParts, clamped, lighting_terms, trace_parts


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
                listings = self.memo[variant.id] = made([replace(variant, chapter=self.chapter)])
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


# ---- Helpers ----


def _num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.6g}"


def _vec(v) -> str:
    return "(" + ", ".join(_num(c) for c in v) + ")"


def _same_vec(a, b) -> bool:
    return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))


def _pointwise(test):
    """A family that is a test of each case on its own."""

    def family(table, context):
        return [test(f, p) for f, p in table]

    return family


def _constant_factor(values):
    """A family for a result scaled by one factor ``k`` on every case (``values(f, p)`` -> (expected, got) lists)."""

    def family(table, context):
        pairs = [values(f, p) for f, p in table]
        first = next(((e, g) for e, g in pairs if any(x != 0 for x in e)), None)
        if first is None:
            return None
        e, g = first
        j = max(range(len(e)), key=lambda i: abs(e[i]))
        k = g[j] / e[j]
        if not math.isfinite(k) or close(k, 1.0) or close(k, 0.0):
            return None
        if not all(_same_vec([k * x for x in e], g) for e, g in pairs):
            return None
        return [f"your result is the reference's times {k:.6g}"] * len(pairs)

    return family


def _as_list(x) -> list:
    return list(x) if isinstance(x, (tuple, list)) else [x]


# ---- ComputeLighting: the sum of listing 4.3 ----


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
            return f"your result equals the reference's without {whose} {_num(amount)}"
        if part == "all":
            return f"your result equals the reference's without {whose[:-2]} (which adds {_num(amount)})"
        return f"your result equals the reference's without {whose} {part} term ({_num(amount)})"

    return _pointwise(test)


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
            f"your result equals the reference's with {lights}{what} counted (+{_num(amount)}), "
            "though a sphere blocks it"
        )

    return _pointwise(test)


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
        ("whole number", _pointwise(_rounded)),
        ("scaled", _constant_factor(lambda f, p: ([f.expected], [f.got]))),
    ]
    return families


# ---- Vectors: ReflectRay ----


def _negated(f, p):
    e, g = _as_list(f.expected), _as_list(f.got)
    if any(x != 0 for x in e) and _same_vec([-x for x in e], g):
        return "your result is the reference's negated"
    return None


def _permuted(table, context):
    for order in itertools.permutations(range(3)):
        if order == (0, 1, 2):
            continue
        if all(
            not _same_vec(f.expected, [f.expected[i] for i in order])
            and _same_vec([f.expected[i] for i in order], f.got)
            for f, _ in table
        ):
            names = "xyz"
            shown = ", ".join(names[i] for i in order)
            return [f"your result has the reference's components in another order ({shown})"] * len(table)
    return None


def _equals_argument(table, context):
    names = ("R", "N")
    for k, name in enumerate(names):
        for sign, words in ((1.0, name), (-1.0, f"-{name}")):
            if all(_same_vec([sign * x for x in p[k]], f.got) for f, p in table):
                return [f"your result equals the argument {words}"] * len(table)
    return None


# ---- TraceRay: the mix of listing 4.4 ----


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
            if value is None or _same_vec(value, f.expected) or not _same_vec(value, f.got):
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
    if _same_vec(c, f.expected) or not _same_vec(c, f.got):
        return None
    return f"your colour is the reference's {_vec(f.expected)} clamped to 0..255; {CANVAS_CLAMPS}"


def _unlit(f, parts):
    if not parts.hit or not _same_vec(parts.color, f.got):
        return None
    return f"your colour is the sphere's own colour {_vec(parts.color)}, as if the light at the point were 1"


def _background(f, parts):
    if not parts.hit or not _same_vec(f.task.scene.background, f.got):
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


def _trace_families():
    return [
        ("clamped", _pointwise(_clamped)),
        (
            "local colour clamped",
            _every_level(
                _CLAMPED_LOCAL,
                f"your colour equals the reference's with each local colour clamped to 0..255; {CANVAS_CLAMPS}",
                needs_reflection=False,
            ),
        ),
        *((name, _every_level(_mix_variant(name, a, b), words)) for name, a, b, words in _MIXES),
        ("unlit", _pointwise(_unlit)),
        ("background", _pointwise(_background)),
        ("negated", _pointwise(_negated)),
        ("whole numbers", _pointwise(_rounded)),
        ("scaled", _constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", _permuted),
    ]


# ---- IntersectRaySphere: the roots ----


def _one_root(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if not all(math.isfinite(x) for x in e) or close(e[0], e[1]):
        return None
    for root in e:
        if any(close(root, x) for x in g) and all(close(root, x) or math.isinf(x) for x in g):
            other = next(x for x in e if x != root)
            return f"only one of your roots is the reference's (t = {_num(root)}); the other root is {_num(other)}"
    return None


def _roots_negated(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if all(math.isfinite(x) for x in e) and _same_vec(sorted(-x for x in e), g):
        return "your roots are the reference's negated"
    return None


def _whole(f, p):
    e, g = sorted(f.expected), sorted(f.got)
    if not all(math.isfinite(x) for x in e):
        return None
    for rounding in (math.trunc, math.floor, round):
        whole = sorted(float(rounding(x)) for x in e)
        if _same_vec(whole, g) and not _same_vec(whole, e):
            return f"your roots are the reference's {_vec(e)} rounded to whole numbers"
    return None


# ---- Any vector or number: slips of the value itself ----


def _flat(value) -> list:
    """A result's numbers in order: a ray's O then D, a vector's components, a number alone."""
    if isinstance(value, (tuple, list)) and value and isinstance(value[0], (tuple, list)):
        return [x for part in value for x in part]
    return _as_list(value)


def _component_names(n: int) -> list[str]:
    return ["x", "y", "z"] if n == 3 else [f"{part}'s {c}" for part in ("O", "D") for c in "xyz"] if n == 6 else [
        f"component {k}" for k in range(n)]  # fmt: skip


def _rounded(f, p):
    e, g = _flat(f.expected), _flat(f.got)
    if not all(math.isfinite(x) for x in e):
        return None
    for rounding, words in ((round, "rounded"), (math.floor, "rounded down"), (math.trunc, "cut")):
        whole = [float(rounding(x)) for x in e]
        if _same_vec(whole, g) and not _same_vec(whole, e):
            return f"your result is the reference's {_vec(e)} {words} to whole numbers"
    return None


def _one_negated(table, context):
    """A family: the same one component negated on every case (and not zero there)."""
    n = len(_flat(table[0][0].expected))
    for k, name in enumerate(_component_names(n)):
        def negated(values, k=k):
            return [-x if i == k else x for i, x in enumerate(values)]

        if all(_flat(f.expected)[k] != 0 and _same_vec(negated(_flat(f.expected)), _flat(f.got)) for f, _ in table):
            return [f"your result is the reference's with its {name} negated"] * len(table)
    return None


def _normalized(f, p):
    """A vector (or a ray's D, its O right) scaled to length 1."""
    e, g = _as_list(f.expected), _as_list(f.got)
    if len(e) == 2 and isinstance(e[0], (tuple, list)):  # a ray (O, D)
        if not _same_vec(e[0], g[0]):
            return None
        e, g, what = list(e[1]), list(g[1]), "D is the reference's D"
    else:
        what = "your result is the reference's"
    size = math.sqrt(sum(x * x for x in e))
    if size == 0 or close(size, 1.0) or not _same_vec([x / size for x in e], g):
        return None
    return f"{what} {_vec(e)} scaled to length 1 (its length is {_num(size)})"


def _swapped(f, p):
    e, g = f.expected, f.got
    if _same_vec(e[0], e[1]) or not (_same_vec(e[0], g[1]) and _same_vec(e[1], g[0])):
        return None
    return "your O and D are the reference's D and O, swapped"


def _one_ratio(f, p):
    """CanvasToViewport with one axis's viewport-per-canvas ratio used for both."""
    x, y = p[:2]
    scene, options = f.task.scene, f.task.options
    ratios = ((scene.viewport_width / options.width, "the width's ratio Vw / Cw"),
              (scene.viewport_height / options.height, "the height's ratio Vh / Ch"))  # fmt: skip
    for ratio, words in ratios:
        if _same_vec([x * ratio, y * ratio, scene.projection_distance], f.got):
            return f"your x and y are both scaled by {words} ({_num(ratio)})"
    return None


# ---- ClosestIntersection: which root wins ----


def _in_interval(f, roots, t_min, t_max):
    return [(k, t) for k, t in roots if math.isfinite(t) and f.task.options.interval.contains(t, t_min, t_max)]


def _hit_words(k, t):
    return f"sphere {k} at t = {_num(t)}"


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
    side = f"below t_min = {_num(t_min)}" if t < t_min else f"above t_max = {_num(t_max)}"
    return f"your hit, {_hit_words(k, t)}, is a root {side}"


#: TraceRay of chapters 2 and 3 (listings 2-4 and 3-3): the colour families; there is no mix to relate.
_FLAT_TRACE_FAMILIES = [
    ("clamped", _pointwise(_clamped)),
    ("unlit", _pointwise(_unlit)),
    ("background", _pointwise(_background)),
    ("negated", _pointwise(_negated)),
    ("whole numbers", _pointwise(_rounded)),
    ("scaled", _constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
    ("permuted", _permuted),
]

_FAMILIES = {
    "compute_lighting": _lighting_families(),
    "reflect_ray": [
        ("negated", _pointwise(_negated)),
        ("equals an argument", _equals_argument),
        ("scaled", _constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", _permuted),
    ],
    "trace_ray": _trace_families(),
    "intersect_ray_sphere": [
        ("one root", _pointwise(_one_root)),
        ("negated", _pointwise(_roots_negated)),
        ("whole numbers", _pointwise(_whole)),
        ("scaled", _constant_factor(lambda f, p: (sorted(f.expected), sorted(f.got)))),
    ],
    "closest_intersection": [
        ("farthest", _pointwise(_farthest)),
        ("outside the interval", _pointwise(_outside)),
    ],
    "canvas_to_viewport": [
        ("one ratio for both axes", _pointwise(_one_ratio)),
        ("a component negated", _one_negated),
        ("normalised", _pointwise(_normalized)),
        ("whole numbers", _pointwise(_rounded)),
        ("scaled", _constant_factor(lambda f, p: (list(f.expected), list(f.got)))),
        ("permuted", _permuted),
    ],
    "camera_ray": [
        ("O and D swapped", _pointwise(_swapped)),
        ("normalised", _pointwise(_normalized)),
        ("a component negated", _one_negated),
    ],
}
__all__ = ["find_relation", "parts_of"]
