"""Tasks: what a child process is asked to compute, and how its answers come back.

A task is a call of one contract function on given inputs, a small render, or
a one-pixel trace, with the submission's functions bound either all at once
(``target=None``: the student's whole pipeline) or one at a time
(``target="compute_lighting"``: that function is the student's, every other
one the reference's).

The same :func:`evaluate` and :func:`encode` run in the child, on the
student's functions, and in the trusted process, on the reference and on the
catalogue's mistakes, so both sides produce answers in one form.  What comes
back from a child is only ever read through :func:`decode`, which accepts
plain JSON of exactly the expected shape and nothing else: NaN, ``None``,
wrong lengths, booleans and other types are failures, whatever the child
claims.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass

import numpy as np

from ..options import RenderOptions
from ..scene import Scene

#: What each contract function returns, as :func:`encode` writes it.
RESULT_KINDS = {
    "intersect_ray_sphere": "roots",
    "closest_intersection": "hit",
    "compute_lighting": "number",
    "reflect_ray": "vector",
    "trace_ray": "vector",
}
#: Relative and absolute tolerance of a numeric answer: rounding, not mistakes.
REL_TOL = 1e-9
ABS_TOL = 1e-9


@dataclass(frozen=True)
class SphereRef:
    """An argument that is the scene's sphere number ``index`` (resolved in the child)."""

    index: int


@dataclass(frozen=True)
class Task:
    """One thing to compute with a submission's functions.

    ``kind`` is ``"call"`` (``function`` on ``args``), ``"render"`` (the
    listing backend's main loop at ``options``' size) or ``"trace"`` (every
    listing call for ``pixel``, see :mod:`cgfs.teaching.trace`).
    """

    id: str
    kind: str
    scene: Scene
    options: RenderOptions
    target: str | None = None
    function: str | None = None
    args: tuple = ()
    pixel: tuple[int, int] | None = None


class AnswerError(Exception):
    """A function's answer has the wrong shape or type; the message says how."""


@dataclass(frozen=True)
class Answer:
    """A decoded answer: ``value`` when ``ok``, else ``error`` (and ``status``)."""

    ok: bool
    value: object = None
    error: str = ""
    status: str = "ok"  #: ok, error, timeout, memory, crash, not-implemented
    seconds: float = 0.0
    output: str = ""  #: what the submission printed during this task (bounded, made visible); shown, never read


# ---- Computing (child and trusted side alike) ----


def evaluate(listings, task: Task):
    """Run ``task`` with ``listings`` and return its raw result."""
    if task.kind == "call":
        args = tuple(task.scene.spheres[a.index] if isinstance(a, SphereRef) else a for a in task.args)
        f = getattr(listings, task.function)
        if task.function in ("intersect_ray_sphere", "reflect_ray"):
            return f(*args)
        return f(*args, task.scene, task.options)
    if task.kind == "render":
        return listings.render(task.scene, task.options)
    if task.kind == "trace":
        from .trace import record_pixel

        return record_pixel(listings, task.scene, task.options, *task.pixel)
    raise ValueError(f"unknown task kind {task.kind!r}")


def encode(task: Task, result) -> object:
    """The JSON-ready form of ``result``; :class:`AnswerError` when it has the wrong shape."""
    if task.kind == "render":
        canvas = np.asarray(result)
        if canvas.dtype != np.float64 or canvas.shape != (task.options.height, task.options.width, 3):
            raise AnswerError(f"render gave a {canvas.dtype} {canvas.shape} canvas")
        return base64.b64encode(np.ascontiguousarray(canvas).tobytes()).decode("ascii")
    if task.kind == "trace":
        return result
    kind = RESULT_KINDS[task.function]
    if kind == "number":
        return _number(result, "the result")
    if kind == "vector":
        return _sequence(result, 3, "a vector of 3 numbers")
    if kind == "roots":
        return _sequence(result, 2, "the two roots (t1, t2)")
    # "hit": (sphere or None, t)
    if not isinstance(result, (tuple, list)) or len(result) != 2:
        raise AnswerError(f"returned {_describe(result)}; expected (sphere, t), or (None, inf) for no hit")
    sphere, t = result
    if sphere is None:
        index = None
    else:
        index = next((k for k, s in enumerate(task.scene.spheres) if s is sphere), "foreign")
        if index == "foreign":
            raise AnswerError(f"returned {_describe(sphere)} as the sphere; expected one of scene.spheres or None")
    return [index, _number(t, "t")]


def _number(x, what: str):
    if type(x) not in (int, float):
        raise AnswerError(f"{what} is {_describe(x)}; expected a plain Python float")
    if x != x:
        raise AnswerError(f"{what} is NaN")
    return float(x)


def _sequence(x, n: int, what: str) -> list:
    if not isinstance(x, (tuple, list)) or len(x) != n:
        raise AnswerError(f"returned {_describe(x)}; expected {what} as a tuple")
    return [_number(c, f"component {k}") for k, c in enumerate(x)]


def _describe(x) -> str:
    kind = type(x)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__qualname__}"
    if isinstance(x, (tuple, list)):
        return f"a {name} of length {len(x)}"
    return "None" if x is None else f"a {name}"


# ---- Reading answers (trusted side) ----


def decode(task: Task, payload) -> object:
    """Validate a child's JSON answer for ``task``; its value, or :class:`AnswerError`."""
    if task.kind == "render":
        return _decode_canvas(task, payload)
    if task.kind == "trace":
        from .trace import validate_tree

        return validate_tree(payload)
    kind = RESULT_KINDS[task.function]
    if kind == "number":
        return _plain_number(payload)
    if kind in ("vector", "roots"):
        n = 3 if kind == "vector" else 2
        if not isinstance(payload, list) or len(payload) != n:
            raise AnswerError(f"malformed answer: expected {n} numbers")
        return tuple(_plain_number(c) for c in payload)
    if not isinstance(payload, list) or len(payload) != 2:
        raise AnswerError("malformed answer: expected [sphere index, t]")
    index, t = payload
    if index is not None and (type(index) is not int or not 0 <= index < len(task.scene.spheres)):
        raise AnswerError("malformed answer: not a sphere of the scene")
    return (index, _plain_number(t))


def _plain_number(x) -> float:
    if type(x) not in (int, float) or x != x:
        raise AnswerError("malformed answer: not a number")
    return float(x)


def _decode_canvas(task: Task, payload) -> np.ndarray:
    shape = (task.options.height, task.options.width, 3)
    if not isinstance(payload, str) or len(payload) > 4 * (8 * math.prod(shape) + 2) // 3 + 4:
        raise AnswerError("malformed image")
    try:
        raw = base64.b64decode(payload, validate=True)
    except ValueError:
        raise AnswerError("malformed image") from None
    if len(raw) != 8 * math.prod(shape):
        raise AnswerError("malformed image: wrong size")
    return np.frombuffer(raw, dtype=np.float64).reshape(shape).copy()


def answers_match(task: Task, expected, got) -> bool:
    """Whether ``got`` equals ``expected`` within rounding, for a call task."""
    return results_match(task.function, expected, got)


def results_match(function: str, expected, got) -> bool:
    """Whether two results of contract function ``function`` agree: the one rule for answers and call trees."""
    kind = RESULT_KINDS[function]
    if kind == "number":
        return close(expected, got)
    if kind == "vector":
        return all(close(a, b) for a, b in zip(expected, got))
    if kind == "roots":  # the order of the two roots changes no pixel
        return all(close(a, b) for a, b in zip(sorted(expected), sorted(got)))
    # hit: the same sphere; t matters only when something is hit
    (expected_index, expected_t), (index, t) = expected, got
    return index == expected_index and (index is None or close(expected_t, t))


def close(a: float, b: float) -> bool:
    """``a`` equals ``b`` within :data:`REL_TOL` / :data:`ABS_TOL` (infinities only themselves)."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=ABS_TOL)
