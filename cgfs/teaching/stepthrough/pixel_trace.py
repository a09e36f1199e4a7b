"""The one-pixel step-through: every listing call behind one pixel, as a tree.

:func:`record_pixel` wraps the chapter's recorded functions of a
:class:`~cgfs.teaching.material.student_file.Listings` with a recorder and computes the
pixel's colour with the listings' own main-loop body, so the colour it ends
with is the one ``cgfs render`` writes there.  Each node holds
the function, its arguments by the contract's names (``scene`` and
``options`` left out: they never change), its result and the calls it made.
Nodes are plain JSON values, so a child process can record a submission's
tree and the trusted side can read it with :func:`validate_tree`.

:func:`first_divergence` walks a submission's tree beside the reference's,
every call of it whatever the pixel's colour, and blames the first function
whose own inputs matched but whose result, or the arguments of a call it
made, did not.  :func:`explain` turns a tree into the indented text a student
follows with the chapter open, marking where the submission's tree parts from
it: the chapter's helpers tell each function's part (:mod:`cgfs.teaching.material.chapter_helpers`),
and a call they do not know is shown as ``name(arguments) -> result``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from ...canvas import quantize
from ...child.record import record_pixel as _record_pixel
from ...options import RenderOptions
from ...safetext import visible
from ...scene import Scene
from ..checking.answers import close, results_match
from ..material.chapter_helpers import knowledge
from ..material.contract import ChapterContract, contract_of, load_contract
from ..material.student_file import Listings, reference_listings

#: Most characters of what a traced submission printed that are shown.
OUTPUT_LIMIT = 4000


# ---- Recording ----


def record_pixel(
    listings: Listings,
    scene: Scene,
    options: RenderOptions,
    column: int,
    row: int,
    chapter: ChapterContract | None = None,
) -> dict:
    """Trace pixel ``(column, row)`` with ``listings`` and return its call tree (:mod:`cgfs.child.record`)."""
    return _record_pixel(listings, (chapter or load_contract()).contract, scene, options, column, row)


# ---- Comparing two trees ----


def first_divergence(reference: dict, submission: dict, kinds: dict[str, str] | None = None) -> dict | None:
    """The first place the submission's tree leaves the reference's, or ``None``.

    Returns ``{"function", "path", "at", "kind", "expected", "got",
    "message"}``.  Every pair of matching calls is compared, whether or not
    the pixel's colour came out the same: the function blamed is the first (in
    call order, deepest first) whose own arguments matched the reference's but
    whose result (``kind = "result"``), or the arguments of a call it made
    (``kind = "arguments"``), did not.  ``at`` is the path of call indices of
    that node in the *reference's* tree.  Calls are paired by function and
    arguments, not by position, so a submission that makes its calls in another
    order, or skips a call that changes nothing, is not blamed; differences
    within rounding do not count.  ``kinds`` (function -> result kind, the
    chapter's: default the default chapter's) says how results compare.
    """
    return _diverge(reference, submission, [], [], kinds if kinds is not None else load_contract().kinds)


def _diverge(ref: dict, sub: dict, path: list[str], at: list[int], kinds: dict) -> dict | None:
    here = path + [ref["function"]]
    calls = ref["calls"]
    twins: dict[int, dict] = {}
    free = list(sub["calls"])
    for k, call in enumerate(calls):  # pair the calls made with the same arguments first
        twin = next(
            (c for c in free if c["function"] == call["function"] and _same_arguments(c["args"], call["args"])), None
        )
        if twin is not None:
            twins[k] = twin
            free.remove(twin)
    for k, call in enumerate(calls):
        twin = twins.get(k)
        if twin is not None:
            found = _diverge(call, twin, here, at + [k], kinds)
            if found is not None:
                return found
            continue
        other = next((c for c in free if c["function"] == call["function"]), None)
        if other is not None:  # the same call, made with other arguments
            return _blame_arguments(ref, call, other, here, at + [k])
    if not _results_match(ref, sub, kinds):
        return _blame_result(ref, sub, here, at)
    return None


def _blame_result(ref: dict, sub: dict, here: list[str], at: list[int]) -> dict:
    if "error" in sub:
        message = f"{ref['function']} raised {sub['error']}; expected {_text(ref['result'])}"
    else:
        message = f"{ref['function']} returned {_text(sub['result'])}; expected {_text(ref['result'])}"
        words = _vector_words(ref["result"], sub["result"], ref["args"])
        if words:
            message += f" (yours {words})"
    return {
        "function": ref["function"],
        "path": " > ".join(here),
        "at": at,
        "kind": "result",
        "expected": ref["result"],
        "got": sub.get("result"),
        "message": message,
    }


def _blame_arguments(caller: dict, call: dict, other: dict, here: list[str], at: list[int]) -> dict:
    differing = [k for k in call["args"] if not _same_arguments({k: other["args"].get(k)}, {k: call["args"][k]})]
    known = {**{f"the caller's {k}": v for k, v in caller["args"].items()}, **call["args"]}
    shown = []
    for k in differing:
        got, expected = other["args"].get(k), call["args"][k]
        words = _vector_words(expected, got, {n: v for n, v in known.items() if n != k})
        shown.append(f"{k} = {_text(got)} (expected {_text(expected)}{'; yours ' + words if words else ''})")
    return {
        "function": caller["function"],
        "path": " > ".join(here),
        "at": at,
        "kind": "arguments",
        "expected": {k: call["args"][k] for k in differing},
        "got": {k: other["args"].get(k) for k in differing},
        "message": f"{caller['function']} called {call['function']} with {', '.join(shown)}",
    }


def _vector_words(expected, got, known: dict) -> str:
    """How a wrong vector relates to the right one (:func:`vector_relation`), or ``""``."""
    if not (_is_numbers(expected) and _is_numbers(got) and len(expected) == len(got) == 3):
        return ""
    return vector_relation(expected, got, {k: v for k, v in known.items() if _is_numbers(v) and len(v) == 3})


def _results_match(ref: dict, sub: dict, kinds: dict) -> bool:
    """Whether two nodes' results agree: :func:`cgfs.teaching.checking.answers.results_match` for a graded function."""
    if "error" in sub or "error" in ref:
        return sub.get("error") == ref.get("error")
    a, b = ref["result"], sub["result"]
    kind = kinds.get(ref["function"])
    if kind is not None:
        expected, got = _as_answer(kind, a), _as_answer(kind, b)
        if expected is not None and got is not None:
            return results_match(kind, expected, got)
    return _match(a, b)


def _as_answer(kind: str, value):
    """A recorded result in the form :func:`~cgfs.teaching.checking.answers.results_match` compares, or ``None``."""
    if kind == "number":
        return value if type(value) is float else None
    if kind in ("vector", "roots"):
        n = 3 if kind == "vector" else 2
        return tuple(value) if _is_numbers(value) and len(value) == n else None
    if kind == "ray":
        ok = isinstance(value, list) and len(value) == 2 and all(_is_numbers(v) and len(v) == 3 for v in value)
        return tuple(tuple(v) for v in value) if ok else None
    if isinstance(value, list) and len(value) == 2 and type(value[1]) is float:
        sphere = value[0]
        if sphere is None:
            return (None, value[1])
        if isinstance(sphere, dict) and type(sphere.get("sphere")) is int:
            return (sphere["sphere"], value[1])
    return None


def vector_relation(expected, got, known: dict) -> str:
    """How one wrong vector ``got`` relates to the right one, in a few words, or ``""``.

    ``known`` names other vectors of the same computation (the call's other
    arguments, its caller's): ``"equals the caller's D"``, ``"is negated"``,
    ``"is scaled by 5000"``, ``"has its components in another order"``.
    """
    got, expected = list(got), list(expected)
    if any(x != 0 for x in expected) and _same_vec([-x for x in expected], got):
        return "is negated"
    for name, v in known.items():
        if _same_vec(list(v), got):
            return f"equals {name}"
        if any(x != 0 for x in v) and _same_vec([-x for x in v], got):
            return f"equals -{name}"
    j = max(range(3), key=lambda i: abs(expected[i]))
    if expected[j] != 0:
        k = got[j] / expected[j]
        if math.isfinite(k) and not close(k, 1.0) and k != 0 and _same_vec([k * x for x in expected], got):
            return f"is scaled by {k:.6g}"
    for order in itertools.permutations(range(3)):
        shuffled = [expected[i] for i in order]
        if order != (0, 1, 2) and not _same_vec(shuffled, expected) and _same_vec(shuffled, got):
            return "has its components in another order"
    return ""


def _same_vec(a, b) -> bool:
    return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))


def _is_numbers(v) -> bool:
    return isinstance(v, list) and all(type(x) is float for x in v)


def _match(a, b) -> bool:
    if type(a) is float and type(b) is float:
        return close(a, b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_match(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_match(a[k], b[k]) for k in a)
    return a == b


def _same_arguments(sub: dict, ref: dict) -> bool:
    """Whether a submission's call had the reference's arguments.

    A value the recording could only name (``"<float64>"``: not a plain
    number) cannot be compared, so it does not count against the call.
    """
    return sub.keys() == ref.keys() and all(_loose_match(sub[k], ref[k]) for k in ref)


def _loose_match(sub, ref) -> bool:
    if isinstance(sub, str) and sub.startswith("<") and sub.endswith(">"):
        return True
    if isinstance(sub, list) and isinstance(ref, list):
        return len(sub) == len(ref) and all(_loose_match(x, y) for x, y in zip(sub, ref))
    return _match(sub, ref)


def node_at(tree: dict, at: list[int]) -> dict | None:
    """The node of ``tree`` at the path of call indices ``at`` (a divergence's ``at``), or ``None``."""
    node = tree
    for k in at:
        if not isinstance(node.get("calls"), list) or not 0 <= k < len(node["calls"]):
            return None
        node = node["calls"][k]
    return node


# ---- Words ----


def _text(v) -> str:
    if type(v) is float:
        return "inf" if v == math.inf else "-inf" if v == -math.inf else f"{v:.6g}"
    if isinstance(v, dict) and "sphere" in v:
        return f"sphere {v['sphere']}"
    if isinstance(v, list):
        return "(" + ", ".join(_text(x) for x in v) + ")"
    return "None" if v is None else visible(v, 80, newlines=False)  # a submission's tree may hold any text


def _interval(t_min, t_max, options: RenderOptions) -> str:
    left, right = ("[", "]") if options.interval.value == "closed" else ("(", ")")
    return f"t in {left}{_text(t_min)}, {_text(t_max)}{right}"


@dataclass
class Writer:
    """Lines of the text tree, and the node where the submission's tree parts from it.

    A chapter's explainers (``EXPLAIN`` of its helpers) write through it:
    :meth:`add` a line (marking it where the trees part), :meth:`explain` a
    nested call (theirs or the plain form), :meth:`text` and :meth:`interval`
    for values; ``reference`` is the chapter's reference, for what an
    explainer computes itself (a light's terms).
    """

    scene: Scene
    options: RenderOptions
    chapter: ChapterContract | None = None
    marked: dict | None = None
    mark: str = ""
    lines: list = field(default_factory=list)
    explainers: dict = field(default_factory=dict)
    _reference: Listings | None = None

    @property
    def reference(self) -> Listings:
        if self._reference is None:
            self._reference = reference_listings(self.chapter)
        return self._reference

    @staticmethod
    def text(v) -> str:
        """A recorded value in a few characters: ``(0, 0, 1)``, ``sphere 2``, ``inf``."""
        return _text(v)

    def interval(self, t_min, t_max) -> str:
        return _interval(t_min, t_max, self.options)

    def explain(self, node: dict, indent: str = "") -> None:
        """One call and what it called: the chapter's words for its function, or the plain form."""
        explainer = self.explainers.get(node["function"])
        if explainer is not None:
            explainer(node, self, indent)
        else:
            _explain_raw(node, self, indent)

    def sphere_of(self, ref):
        """The scene's sphere a recorded ``{"sphere": k}`` names, or ``None``."""
        if (
            isinstance(ref, dict)
            and isinstance(ref.get("sphere"), int)
            and 0 <= ref["sphere"] < len(self.scene.spheres)
        ):
            return self.scene.spheres[ref["sphere"]]
        return None

    def add(self, text: str, node: dict | None = None, indent: str = "") -> None:
        self.lines.append(text)
        if node is not None and node is self.marked:
            self.lines.append(f"{indent}>> your trees part here: {self.mark}")


def explain(
    tree: dict,
    scene: Scene,
    options: RenderOptions,
    divergence: dict | None = None,
    chapter: ChapterContract | None = None,
) -> list[str]:
    """The tree as indented lines, each call told as the chapter's helpers tell it.

    With a ``divergence`` (from :func:`first_divergence`), the line of the node
    where the two trees part is followed by a marked line with both values.
    """
    chapter = chapter or load_contract()
    w = Writer(scene, options, chapter, explainers=knowledge(chapter).explainers)
    if divergence is not None and isinstance(divergence.get("at"), list):
        w.marked = node_at(tree, divergence["at"])
        w.mark = divergence["message"]
    args = tree["args"]
    w.add(f"pixel ({args['column']}, {args['row']}) = canvas ({_text(args['x'])}, {_text(args['y'])})")
    for node in tree["calls"]:
        w.explain(node, "")
    w.add(f"colour {_text(tree['result'])}", tree)
    return w.lines


def _explain_raw(node: dict, w: Writer, indent: str) -> None:
    args = ", ".join(f"{k} = {_text(v)}" for k, v in node["args"].items())
    w.add(f"{indent}{node['function']}({args}) -> {_text(node['result'])}", node, indent + "  ")
    for call in node["calls"]:
        w.explain(call, indent + "  ")


# ---- The step-through as a value ----


@dataclass
class PixelTrace:
    """One pixel's trace: the tree, its colour, and (with a submission) where it went wrong."""

    scene: Scene
    options: RenderOptions
    pixel: tuple[int, int]
    tree: dict
    chapter: ChapterContract | None = None  #: None: the default chapter
    submission_tree: dict | None = None
    divergence: dict | None = None
    submission_error: str | None = None
    submission_output: str = ""  #: what the submission printed while it was traced (bounded, made visible)
    written: tuple[str, ...] | None = None  #: the graded functions the submission's file writes out (None: unknown)

    def agreement(self) -> str:
        """The words for a submission whose tree does not part from the reference's at this pixel."""
        if self.written == ():
            return ("none of the chapter's functions is written yet (each is missing or still raises "
                    "NotImplementedError): the tree is the reference's")  # fmt: skip
        mine = f" (yours: {', '.join(self.written)})" if self.written else ""
        return f"your functions follow the reference at this pixel{mine}"

    @property
    def color(self) -> list[float]:
        return self.tree["result"]

    @property
    def rgb(self) -> list[int]:
        import numpy as np

        return [int(v) for v in quantize(np.array([[self.color]], dtype=float))[0, 0]]

    def lines(self) -> list[str]:
        return explain(self.tree, self.scene, self.options, self.divergence, self.chapter)

    def as_dict(self) -> dict:
        out = {
            "scene": self.scene.name,
            "pixel": list(self.pixel),
            "options": {
                "width": self.options.width,
                "height": self.options.height,
                "recursion_depth": self.options.recursion_depth,
                "shadow_epsilon": self.options.shadow_epsilon,
                "reflection_epsilon": self.options.reflection_epsilon,
                "interval": self.options.interval.value,
            },
            "color": self.color,
            "rgb": self.rgb,
            "tree": self.tree,
        }
        if self.submission_tree is not None or self.submission_error is not None:
            out["submission_tree"] = self.submission_tree
            out["first_divergence"] = self.divergence
            if self.submission_error:
                out["submission_error"] = self.submission_error
            out["submission_output"] = self.submission_output
        return out

    def svg(self) -> str:
        from .ray_pictures import trace_svg

        return trace_svg(self)

    def _repr_html_(self) -> str:
        from .ray_pictures import trace_html

        return trace_html(self)


def trace(
    scene: Scene,
    column: int,
    row: int,
    options: RenderOptions | None = None,
    *,
    listings=None,
    submission: str | None = None,
    chapter: ChapterContract | int | str | None = None,
    **overrides,
) -> PixelTrace:
    """Step through pixel ``(column, row)`` of ``scene``, for a notebook or a script.

    ``listings`` traces functions loaded in this process
    (:func:`~cgfs.teaching.material.student_file.load_submission`) beside the reference;
    ``submission`` (a path) runs the student's file in a child process instead,
    as ``cgfs trace --submission`` does.  Either adds ``submission_tree`` and
    ``first_divergence``.  ``chapter`` (a contract, a number or a chapter
    folder) says whose listings are traced: the default chapter's when not given.
    """
    from ...options import resolve_options

    chapter = contract_of(chapter)
    if options is None:
        options = resolve_options(scene, **overrides)
    tree = record_pixel(reference_listings(chapter), scene, options, column, row, chapter)
    result = PixelTrace(scene, options, (column, row), tree, chapter)
    if listings is not None:
        result.submission_tree = record_pixel(listings, scene, options, column, row, chapter)
    elif submission is not None:
        found = _trace_in_child(submission, scene, options, column, row, chapter)
        result.submission_tree, result.submission_error, result.submission_output, result.written = found
    if result.submission_tree is not None:
        result.divergence = first_divergence(tree, result.submission_tree, chapter.kinds)
    return result


def _trace_in_child(path: str, scene: Scene, options: RenderOptions, column: int, row: int, chapter):
    from pathlib import Path

    from ...child.binding import defined_functions
    from ..checking.answers import Task
    from ..checking.runner import run_tasks
    from ..material.student_file import imported_modules, modules_beside, read_source

    task = Task("trace", "trace", scene, options, pixel=(column, row))
    source = read_source(path)
    modules = imported_modules(source, modules_beside(path))  # the files beside it that it imports
    answer = run_tasks(source, [task], source_name=Path(path).name, chapter=chapter, modules=modules).answers["trace"]
    output = visible(answer.output, OUTPUT_LIMIT)
    defined = defined_functions(source, chapter.contract)
    written = tuple(f for f in chapter.names if f in defined)
    if answer.ok:
        return answer.value, None, output, written
    return None, answer.error, output, written
