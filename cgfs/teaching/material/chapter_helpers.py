"""What a chapter tells the engine about its own functions, beyond its contract.

The engine (:mod:`cgfs.teaching`) knows a chapter's functions only by what
``chapter.toml`` declares: names, parameters, result kinds.  A chapter may
add a *helpers* module (``[chapter] helpers = "cgfs.chapters.raytracer"``)
that knows what its functions mean, and the engine asks it, through
:class:`Knowledge`, for four things:

``find_relation(chapter, function, failures, memo)``
    an exact relation between a wrong function's answers and the expected
    values' parts (a :class:`Relation`), where no catalogued mistake explains
    them: "the sum without the ambient light";
``EXPLAIN``
    ``{function: explain(node, writer, indent)}``: how the step-through tells
    one call of that function (:class:`cgfs.teaching.stepthrough.pixel_trace.Writer`);
``ray_segments(tree)``
    the rays a call tree holds, ``[(kind, start, end)]``, for the trace's
    drawing;
``describe_value(function, value)``
    extra words for a value in a message, ``"(a colour; the canvas clamps
    it to ...)"``.

Each is optional: without it the engine says less (no relation, each call as
``name(args) -> result``, no rays drawn, the bare value) and is still right.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

from .contract import ChapterContract, ContractError


@dataclass(frozen=True)
class Failure:
    """One failing case: the call, the reference's answer and the student's."""

    task: object
    expected: object
    got: object


@dataclass(frozen=True)
class Relation:
    """A relation that holds on every failing case, and how to say it for each."""

    name: str
    sentences: tuple[str, ...]


class Knowledge:
    """A chapter's helpers module, or the engine's plain defaults where it has none."""

    def __init__(self, chapter: ChapterContract, module=None):
        self.chapter, self.module = chapter, module
        self.explainers: dict[str, Callable] = dict(getattr(module, "EXPLAIN", {}) or {})

    def relation(self, function: str, failures: list[Failure], memo: dict) -> Relation | None:
        find = getattr(self.module, "find_relation", None)
        return find(self.chapter, function, failures, memo) if find is not None and failures else None

    def ray_segments(self, tree: dict) -> list:
        segments = getattr(self.module, "ray_segments", None)
        return segments(tree) if segments is not None else []

    def describe_value(self, function: str, value) -> str:
        describe = getattr(self.module, "describe_value", None)
        return describe(function, value) if describe is not None else ""


@cache
def knowledge(chapter: ChapterContract) -> Knowledge:
    """The :class:`Knowledge` of ``chapter`` (its ``helpers`` module imported once)."""
    if not chapter.helpers:
        return Knowledge(chapter)
    try:
        module = importlib.import_module(chapter.helpers)
    except ImportError as exc:
        raise ContractError(f"{chapter.path}: [chapter] helpers: cannot import {chapter.helpers!r}: {exc}") from None
    return Knowledge(chapter, module)


__all__ = ["Failure", "Knowledge", "Relation", "knowledge"]
