"""Tasks: what a child process is asked to compute, and how its answers are read back.

A task (:class:`~cgfs.child.wire.Task`) is a call of one contract function on
given inputs, a small render, or a one-pixel trace, with one function the
student's (``target="compute_lighting"``: every other one the reference's) or
the student's whole pipeline (``target=None``).

The same :func:`evaluate` and :func:`encode` (:mod:`cgfs.child.answers`) run
in the child, on the student's functions, and in the trusted process, on the
reference and on the catalogue's mistakes, so both sides produce answers in
one form.  What comes back from a child is only ever read through
:func:`decode`, which accepts plain JSON of exactly the expected shape and
nothing else: NaN, ``None``, wrong lengths, booleans and other types are
failures, whatever the child claims.
"""

from __future__ import annotations

import base64
import math
from dataclasses import dataclass

import numpy as np

from ...child import answers as _answers
from ...child.answers import AnswerError
from ...child.record import MAX_DEPTH, MAX_NODES
from ...child.wire import SphereRef, Task
from ...safetext import visible

__all__ = ["Answer", "AnswerError", "SphereRef", "Task", "close", "decode", "encode", "evaluate", "results_match"]

#: Relative and absolute tolerance of a numeric answer: rounding, not mistakes.
REL_TOL = 1e-9
ABS_TOL = 1e-9


@dataclass(frozen=True)
class Answer:
    """A decoded answer: ``value`` when ``ok``, else ``error`` (and ``status``).

    ``status`` is the grader's own observation (ok, error, timeout, memory,
    crash) or ``not-implemented``; ``seconds`` is the time the grader saw the
    task take; ``output`` what the submission printed meanwhile (bounded, made
    visible), to be shown and never believed.
    """

    ok: bool
    value: object = None
    error: str = ""
    status: str = "ok"  #: ok, error, timeout, memory, crash, not-implemented
    seconds: float = 0.0
    output: str = ""  #: what the submission printed during this task (bounded, made visible); shown, never read
    ran: bool = True  #: False: the task never ran (the child ended before it, or the machine stopped it)


def evaluate(listings, task: Task, contract):
    """Run ``task`` with ``listings`` under ``contract`` (a :class:`~cgfs.child.contract.Contract`); its raw result."""
    return _answers.evaluate(listings, task, contract)


def encode(task: Task, result, contract) -> object:
    """The JSON-ready form of ``result``; :class:`AnswerError` when it has the wrong shape."""
    return _answers.encode(task, result, contract)


# ---- Reading answers (trusted side) ----


def decode(task: Task, payload, contract) -> object:
    """Validate a child's JSON answer for ``task`` under ``contract``; its value, or :class:`AnswerError`.

    Total: whatever JSON value a child sends (a 400-digit integer, deep
    nesting, a long string) is decoded or refused with :class:`AnswerError`,
    never another exception.
    """
    try:
        return _decode(task, payload, contract)
    except AnswerError:
        raise
    except (ArithmeticError, ValueError, TypeError, LookupError, RecursionError, MemoryError) as exc:
        raise AnswerError(f"malformed answer: {exc.__class__.__name__}") from None


def _decode(task: Task, payload, contract) -> object:
    if task.kind == "render":
        return _decode_canvas(task, payload)
    if task.kind == "trace":
        return validate_tree(payload, contract)
    kind = contract.function(task.function).result
    if kind == "number":
        return _plain_number(payload)
    if kind in ("vector", "roots"):
        n = 3 if kind == "vector" else 2
        if not isinstance(payload, list) or len(payload) != n:
            raise AnswerError(f"malformed answer: expected {n} numbers")
        return tuple(_plain_number(c) for c in payload)
    if kind == "ray":
        if not (
            isinstance(payload, list)
            and len(payload) == 2
            and all(isinstance(v, list) and len(v) == 3 for v in payload)
        ):
            raise AnswerError("malformed answer: expected a ray [O, D] of two 3-vectors")
        return tuple(tuple(_plain_number(c) for c in v) for v in payload)
    if not isinstance(payload, list) or len(payload) != 2:
        raise AnswerError("malformed answer: expected [sphere index, t]")
    index, t = payload
    if index is not None and (type(index) is not int or not 0 <= index < len(task.scene.spheres)):
        raise AnswerError("malformed answer: not a sphere of the scene")
    return (index, _plain_number(t))


def validate_tree(tree, contract) -> dict:
    """A tree read back from a child, checked for shape and size; ``AnswerError`` otherwise.

    Every node must be a recorded function's (or the pixel's) with ``args`` a
    table of plain values, a ``result`` and a list of ``calls``; an ``error``
    is a short text.  Texts are made visible (:func:`cgfs.safetext.visible`),
    so nothing a submission put in its tree can reach a terminal raw.
    """
    recorded = set(contract.recorded) | {"pixel"}
    count = 0

    def value(v, depth: int):
        if v is None or type(v) in (bool, int, float):
            return v
        if isinstance(v, str):
            return visible(v, 80, newlines=False)
        if isinstance(v, list) and len(v) <= 16 and depth < 4:
            return [value(c, depth + 1) for c in v]
        if isinstance(v, dict) and set(v) == {"sphere"} and type(v["sphere"]) is int:
            return v
        raise AnswerError("malformed call tree: a value is not plain data")

    def check(node, depth):
        nonlocal count
        count += 1
        if count > MAX_NODES + 10:
            raise AnswerError("the call tree is too large")
        if depth > MAX_DEPTH:  # the child's recorder keeps no deeper call: every reader may recurse
            raise AnswerError(f"malformed call tree: calls nested more than {MAX_DEPTH} deep")
        if not isinstance(node, dict) or node.get("function") not in recorded:
            raise AnswerError("malformed call tree")
        if not isinstance(node.get("args"), dict) or not isinstance(node.get("calls"), list) or "result" not in node:
            raise AnswerError("malformed call tree")
        node["args"] = {visible(k, 40, newlines=False): value(v, 0) for k, v in node["args"].items()}
        node["result"] = value(node["result"], 0)
        if "error" in node:
            if not isinstance(node["error"], str):
                raise AnswerError("malformed call tree")
            node["error"] = visible(node["error"], 80, newlines=False)
        for child in node["calls"]:
            check(child, depth + 1)

    check(tree, 0)
    return tree


def _plain_number(x) -> float:
    if type(x) not in (int, float) or x != x:
        raise AnswerError("malformed answer: not a number")
    try:
        return float(x)
    except OverflowError:  # an integer past float's range
        raise AnswerError("malformed answer: a number too large for a float") from None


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


def results_match(kind: str, expected, got) -> bool:
    """Whether two results of kind ``kind`` (a graded function's) agree: the one rule for answers and call trees."""
    if kind == "number":
        return close(expected, got)
    if kind == "vector":
        return all(close(a, b) for a, b in zip(expected, got))
    if kind == "roots":  # the order of the two roots changes no pixel
        return all(close(a, b) for a, b in zip(sorted(expected), sorted(got)))
    if kind == "ray":
        return all(close(a, b) for u, v in zip(expected, got) for a, b in zip(u, v))
    # hit: the same sphere; t matters only when something is hit
    (expected_index, expected_t), (index, t) = expected, got
    return index == expected_index and (index is None or close(expected_t, t))


def close(a: float, b: float) -> bool:
    """``a`` equals ``b`` within :data:`REL_TOL` / :data:`ABS_TOL` (infinities only themselves)."""
    if math.isinf(a) or math.isinf(b):
        return a == b
    return math.isclose(a, b, rel_tol=REL_TOL, abs_tol=ABS_TOL)
