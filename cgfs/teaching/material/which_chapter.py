"""Which chapter a command means, and why: the one named, the one its exercise ids name, or the one its files are for.

``cgfs check`` and ``cgfs grade`` (and ``cgfs.check``) say which chapter they
use on their first line, and why (:meth:`ChapterChoice.line`).  In order:

1. ``--chapter N`` (the ``chapter`` argument), as asked;
2. the chapter an exercise id names (``2.1`` is chapter 2's);
3. the chapter whose contract the files match best: the most of its graded
   functions defined with its number of parameters (read from the files'
   syntax, never run), summed over a batch's hand-ins; a tie goes to the
   chapter more of the files define completely (a chapter 3 file that
   writes its own IntersectRaySphere defines two functions of chapter 2's
   three, and both of chapter 3's), then to the one more of the files are
   named after (its starter, ``chapter3.py``);
4. the default chapter, when no file defines a function of any chapter and
   none is named after a starter (a file with a syntax error, say).

A tie that the files' names do not break is bad input: one line that names
the ``--chapter`` to give.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from ...child.syntax import parse
from ...errors import CgfsError
from .chapter import Chapter, load_chapter
from .contract import ChapterContract, load_contract

#: A file of a submission as the choice reads it: its name, and its text (None where it could not be read).
File = tuple[str, "str | None"]


class ChapterChoiceError(CgfsError):
    """The chapter cannot be told: ids of two chapters, an id of no chapter, or files that fit two alike."""


@dataclass(frozen=True)
class ChapterChoice:
    """The chapter a command uses, and why, in words."""

    chapter: Chapter
    why: str

    def line(self) -> str:
        """``chapter 2 (Basic Raytracing): the file defines canvas_to_viewport, intersect_ray_sphere, trace_ray``."""
        return f"chapter {self.chapter.number} ({self.chapter.title}): {self.why}"

    def as_dict(self) -> dict:
        return {"number": self.chapter.number, "title": self.chapter.title, "why": self.why}


def choose(
    chapter: str | int | Path | None = None,
    exercise_ids: Iterable[str] = (),
    files: Iterable[File] | Callable[[ChapterContract], Iterable[File]] = (),
) -> ChapterChoice:
    """The chapter a command means (see the module's docstring), with the reason.

    ``files`` are the submission's files, or a function that gives them as a
    chapter's contract picks them (a batch's hand-ins: which file of a folder
    is graded depends on the chapter's starter name).
    """
    exercise_ids = list(exercise_ids)
    numbers = {int(e.split(".", 1)[0]) for e in exercise_ids if re.fullmatch(r"\d+\.\w+", e)}
    if len(numbers) > 1:
        raise ChapterChoiceError(f"--exercise: ids of chapters {', '.join(map(str, sorted(numbers)))} at once; "
                                 "check one chapter at a time")  # fmt: skip
    if chapter is not None:
        choice = ChapterChoice(load_chapter(chapter), f"as asked (--chapter {chapter})")
    elif numbers:
        choice = _named_by_ids(numbers, exercise_ids)
    else:
        choice = _fitted(files)
    other = numbers - {choice.chapter.number}
    if other:
        raise ChapterChoiceError(
            f"--exercise {min(other)}.*: not an exercise of chapter {choice.chapter.number} ({choice.chapter.title})"
        )
    return choice


def _named_by_ids(numbers: set[int], exercise_ids: list[str]) -> ChapterChoice:
    from ...chapters import teaching_folders

    shipped = {int(name[:2]): name for name in teaching_folders()}
    given = next(e for e in exercise_ids if re.fullmatch(r"\d+\.\w+", e))
    (number,) = numbers
    if number not in shipped:
        known = ", ".join(map(str, sorted(shipped)))
        raise ChapterChoiceError(f"no exercise {given!r}: there is no chapter {number} (chapters: {known})")
    return ChapterChoice(load_chapter(shipped[number]), f"exercise {given} is chapter {number}'s")


def defined_functions(source: str | None) -> dict[str, int]:
    """The top-level functions ``source`` defines, with their number of parameters (none where it does not parse)."""
    if not source:
        return {}
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return {}
    return {node.name: len(node.args.posonlyargs) + len(node.args.args)
            for node in tree.body if isinstance(node, ast.FunctionDef)}  # fmt: skip


@dataclass
class _Fit:
    folder: str  # the chapter's folder
    contract: ChapterContract
    functions: dict  # graded function -> how many files define it
    files: int = 0  # files that define at least one of its functions
    complete: int = 0  # files that define every one of them
    named: int = 0  # files named after its starter

    @property
    def score(self) -> tuple[int, int, int]:
        return sum(self.functions.values()), self.complete, self.named


def _fitted(files) -> ChapterChoice:
    from ...chapters import chapter_dir, teaching_folders

    fits = []
    for folder in teaching_folders():
        contract = load_contract(chapter_dir(folder))
        given = list(files(contract) if callable(files) else files)
        fit = _Fit(folder, contract, {})
        for name, source in given:
            defined = defined_functions(source)
            matched = [f for f in contract.names if defined.get(f) == len(contract.contract.function(f).parameters)]
            for f in matched:
                fit.functions[f] = fit.functions.get(f, 0) + 1
            fit.files += bool(matched)
            fit.complete += len(matched) == len(contract.names)
            fit.named += Path(name).name.lower() == contract.starter.lower()
        fits.append((fit, len(given)))
    best = max(fit.score for fit, _ in fits)
    one = max((count for _, count in fits), default=0) <= 1
    if best == (0, 0, 0):
        none = ("the file defines no function a chapter grades and is not named after a chapter's starter" if one
                else "no file defines a function a chapter grades or is named after a chapter's starter")
        return ChapterChoice(load_chapter(), f"the default chapter: {none}; give --chapter N for another")
    top = [(fit, count) for fit, count in fits if fit.score == best]
    if len(top) > 1:
        numbers = [fit.contract.number for fit, _ in top]
        shared = ", ".join(sorted(top[0][0].functions)) or "no graded function"
        flags = " or ".join(f"--chapter {n}" for n in numbers)
        raise ChapterChoiceError(
            f"{'the file fits' if one else 'the files fit'} chapters {_listed(numbers)} alike "
            f"({'it defines' if one else 'they define'} {shared}); give {flags}"
        )
    fit, count = top[0]
    names = ", ".join(f for f in fit.contract.names if f in fit.functions)
    if not fit.functions:
        files_named = "the file is" if count == 1 else f"{fit.named} of the {count} files are"
        why = f"{files_named} named {fit.contract.starter}"
    elif count == 1:
        why = f"the file defines {names}"
    else:
        why = f"{fit.files} of the {count} hand-ins define its functions ({names})"
    return ChapterChoice(load_chapter(fit.folder), why)


def _listed(numbers: list[int]) -> str:
    """``2 and 3``, ``2, 3 and 4``."""
    words = [str(n) for n in numbers]
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]
