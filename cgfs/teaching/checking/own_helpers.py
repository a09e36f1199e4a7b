"""A file's own versions of functions an earlier chapter grades: checked there, reported as a note.

A chapter 3 file may carry its own ``intersect_ray_sphere`` from chapter 2, and
a chapter 5 file its chapter 4 ``trace_ray``.  This chapter does not grade
them, so its functions are graded with the reference's in their place
(:mod:`cgfs.child.binding`): a slip in the old code costs nothing here and is
not blamed on the function that calls it.  The old code is still checked, on
its own chapter's checks, by a :class:`~.checker.Checker` of that chapter, and
what it finds comes back as an :class:`OwnHelper` note that costs no points.
"""

from __future__ import annotations

import ast
import threading
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from ...child.binding import stub_definitions
from ...child.syntax import parse
from ..material.chapter import Chapter, load_chapter
from ..material.contract import ChapterContract


@dataclass(frozen=True)
class OwnHelper:
    """The verdict on one of a file's own earlier-chapter functions."""

    function: str
    chapter: int  #: the chapter whose checks it was run on
    graded_chapter: int  #: the chapter being checked, which used the reference's
    passed: bool
    checked: bool = True  #: False: the machine could not run its checks (not the file's fault)
    check: str = ""  #: the first check it failed (its title), where it failed one
    message: str = ""  #: that check's message
    mistakes: tuple[str, ...] = ()  #: mistakes of its chapter's catalogue its answers match

    @property
    def line(self) -> str:
        """One line for a report: what was found, and that it cost nothing here."""
        used = f"chapter {self.graded_chapter}'s checks used the reference's"
        if not self.checked:
            return f"your own {self.function} (chapter {self.chapter}) could not be checked this time; {used}"
        if self.passed:
            return f"your own {self.function} (chapter {self.chapter}) passes chapter {self.chapter}'s checks; {used}"
        found = f"{self.check}: {self.message}" if self.check else self.message
        named = f" (mistake: {', '.join(self.mistakes)})" if self.mistakes else ""
        return f"your own {self.function} (chapter {self.chapter}) differs: {found}{named}; {used}, at no cost"

    def as_dict(self) -> dict:
        return {
            "function": self.function,
            "chapter": self.chapter,
            "passed": self.passed,
            "checked": self.checked,
            "check": self.check,
            "message": self.message,
            "mistakes": list(self.mistakes),
            "line": self.line,
        }


def own_earlier(source: str, contract: ChapterContract) -> dict[str, Path]:
    """The earlier chapters' functions ``source`` writes out at its top level (no stubs): name -> chapter folder."""
    if not contract.earlier:
        return {}
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return {}
    stubs = {name for name, _ in stub_definitions(source, contract.earlier)}
    defined = {node.name for node in tree.body
               if isinstance(node, ast.FunctionDef) and node.name in contract.earlier and node.name not in stubs}
    return {name: folder for name, folder in contract.earlier.items() if name in defined}


class EarlierChapters:
    """The earlier chapters' checkers, each made when first needed and kept (a batch shares them)."""

    def __init__(self, contract: ChapterContract, make: Callable[[Chapter], object]):
        """``make`` makes a checker of a chapter (the checker that owns this, with its own limits)."""
        self.contract = contract
        self.make = make
        self._checkers: dict[Path, object] = {}
        self._lock = threading.Lock()

    def _checker(self, folder: Path):
        with self._lock:
            if folder not in self._checkers:
                self._checkers[folder] = self.make(load_chapter(folder=folder))
            return self._checkers[folder]

    def check(self, source: str, *, name: str, file: str | None, modules: dict | None = None) -> list[OwnHelper]:
        """Each of the file's own earlier-chapter functions, run on its chapter's checks of it alone."""
        own = own_earlier(source, self.contract)
        by_chapter: dict[Path, list[str]] = {}
        for function, folder in own.items():
            by_chapter.setdefault(folder, []).append(function)
        notes = []
        for folder, functions in by_chapter.items():
            checker = self._checker(folder)
            exercises = [replace(e, checks=tuple(c for c in e.checks if c.function in functions))
                         for e in checker.chapter.exercises]  # fmt: skip
            exercises = [e for e in exercises if e.checks]
            report = checker.check(source, exercises, name=name, file=file, integrated=False, earlier=False,
                                   modules=modules)  # fmt: skip
            for function in functions:
                results = [r for r in report.results if r.function == function]
                failed = [r for r in results if not r.passed]
                mistakes = tuple(m for m in report.mistakes if checker.chapter.mistake(m).function == function)
                first = failed[0] if failed else None
                notes.append(
                    OwnHelper(
                        function,
                        checker.chapter.number,
                        self.contract.number,
                        passed=not failed,
                        checked=not report.lost and report.status != "grader-error",
                        check=first.title if first else "",
                        message=first.message if first else "",
                        mistakes=mistakes,
                    )
                )
        return notes
