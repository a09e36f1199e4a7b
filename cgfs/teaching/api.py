"""The teaching harness from Python (a notebook or a script): ``cgfs.check``."""

from __future__ import annotations

from pathlib import Path


def check(submission: str | Path, exercises: list[str] | str | None = None, chapter: str | int | None = None):
    """Run the checks of ``exercises`` (ids or function names; default all) on a submission file.

    ``chapter`` (a number, or a chapter folder) says whose functions these
    are; without it, the chapter an exercise id names (``"2.1"``), else the
    one whose starter the file is named after (``chapter2.py``), else the
    default chapter.

    The file runs in a separate process, as with ``cgfs check``.  Returns a
    :class:`~cgfs.teaching.checking.checker.CheckReport`, which shows itself as a table
    in Jupyter; ``report.passed``, ``report.score`` and ``report.results``
    hold the details.
    """
    from .checking.checker import Checker
    from .material.student_file import read_source
    from .material.which_chapter import choose

    source = read_source(submission)
    ids = [exercises] if isinstance(exercises, str) else list(exercises or [])
    material = choose(chapter, ids, [(Path(submission).name, source)]).chapter
    return Checker(material).check(source, material.select(ids), name=str(submission))
