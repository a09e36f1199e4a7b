"""Catalogued mistakes made in the reference: one at a time, or several in one function.

A mistake of the catalogue (``mistakes.toml``) is made in the reference's
function in one of two forms, or both:

- ``replace``: text edits.  Each ``[old, new]`` pair names every place where
  ``old`` occurs in the reference function's source, *as the listing has
  it*; the edits of several mistakes are placed by position in that one
  text, so they combine in any order.  Two mistakes whose edits overlap
  cannot be made together (they rewrite the same words).
- ``rewrite``: a function of the chapter's ``rewrites.py`` that changes the
  function's syntax tree (for a mistake that text edits would express only by
  quoting code that other mistakes edit too, such as "delete this whole
  test").  Rewrites run after the text edits, in catalogue order; one that no
  longer finds what it changes makes the combination impossible.

:func:`made` gives the reference with a set of mistakes in place, or
``None`` when they cannot all be made at once.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

from ...child.syntax import parse
from ...errors import CgfsError
from .contract import ChapterContract, reference_namespace
from .student_file import Listings, bind_listings


class MistakeError(CgfsError):
    """A catalogued mistake cannot be made in the reference (its text or its rewrite is stale)."""


@dataclass(frozen=True)
class Edit:
    """Characters ``start:end`` of a reference function's source, replaced by ``new``."""

    start: int
    end: int
    new: str


@cache
def _reference_function(chapter: ChapterContract, function: str):
    return reference_namespace(chapter)[function]


def reference_module(chapter: ChapterContract, function: str) -> str:
    """The name of the listing module whose ``function`` the chapter's reference holds."""
    return _reference_function(chapter, function).__module__


@cache
def reference_source(chapter: ChapterContract, function: str) -> str:
    """The source of the reference's ``function`` (one ``def``), as its listing module has it."""
    return inspect.getsource(_reference_function(chapter, function))


def edits(mistake) -> tuple[Edit, ...]:
    """Where ``mistake``'s text replacements fall in its function's source; :class:`MistakeError` if one is absent."""
    return _edits(mistake, mistake.chapter)  # equal mistakes of two chapters edit two sources: both in the key


@cache
def _edits(mistake, chapter) -> tuple[Edit, ...]:
    text = reference_source(chapter, mistake.function)
    found = []
    for old, new in mistake.replace:
        start = text.find(old)
        if not old or start < 0:
            where = f"{reference_module(mistake.chapter, mistake.function)}.{mistake.function}"
            raise MistakeError(f"mistake {mistake.id}: {old!r} does not occur in {where}")
        while start >= 0:
            found.append(Edit(start, start + len(old), new))
            start = text.find(old, start + len(old))
    return tuple(sorted(found, key=lambda e: e.start))


def made_source(mistakes: Sequence) -> str | None:
    """The function's source with every mistake of ``mistakes`` made, or ``None`` when they collide.

    All of ``mistakes`` are of one function.  Raises :class:`MistakeError` when
    one mistake alone cannot be made (the catalogue is stale).
    """
    code = _made(mistakes)
    if isinstance(code, ast.Module):
        return ast.unparse(code) + "\n"
    return code


def made(mistakes: Sequence) -> Listings | None:
    """The reference with ``mistakes`` (all of one function) made in it, or ``None`` if they collide."""
    code = _made(mistakes)
    if code is None:
        return None
    function, chapter = mistakes[0].function, mistakes[0].chapter
    label = "+".join(m.id for m in mistakes)
    namespace = dict(vars(importlib.import_module(reference_module(chapter, function))))
    exec(compile(code, f"<mistake {label}>", "exec"), namespace)
    return bind_listings({function: namespace[function]}, source=f"mistake {label}", chapter=chapter)


def _made(mistakes: Sequence) -> str | ast.Module | None:
    """The edited source text, or its syntax tree when a rewrite ran, or ``None`` when the mistakes collide."""
    if not mistakes:
        raise ValueError("no mistakes to make")
    function = mistakes[0].function
    if any(m.function != function for m in mistakes):
        raise ValueError("mistakes of different functions cannot be made in one function")
    text = reference_source(mistakes[0].chapter, function)
    placed = sorted((e for m in mistakes for e in edits(m)), key=lambda e: e.start)
    if any(a.end > b.start for a, b in zip(placed, placed[1:])):
        return None  # two mistakes edit the same words
    out, at = [], 0
    for e in placed:
        out += [text[at : e.start], e.new]
        at = e.end
    text = "".join(out) + text[at:]
    rewrites = [m for m in mistakes if m.rewrite is not None]
    if not rewrites:
        return text
    tree = parse(text)
    for m in rewrites:
        try:
            m.rewrite(tree.body[0])
        except LookupError as exc:
            if len(mistakes) == 1:
                where = f"{reference_module(m.chapter, function)}.{function}"
                raise MistakeError(f"mistake {m.id}: its rewrite does not apply to {where}: {exc}") from None
            return None  # an earlier edit removed what this rewrite changes
    return ast.fix_missing_locations(tree)


__all__ = ["Edit", "MistakeError", "edits", "made", "made_source", "reference_module", "reference_source"]
