"""Shared pieces of the teaching-harness tests: the chapter, one checker, the submission corpus."""

from functools import cache
from pathlib import Path

SUBMISSIONS = Path(__file__).resolve().parent / "submissions"
RIGHT_ANSWERS = sorted(SUBMISSIONS.glob("right_*.py"))


@cache
def chapter():
    from cgfs.teaching.material import load_chapter

    return load_chapter()


@cache
def checker():
    """One checker for the whole test run, so the trusted answers are computed once."""
    from cgfs.teaching.checks import Checker

    return Checker(chapter())


def check_text(source: str, *exercise_ids: str, integrated: bool = False, file: str | None = None):
    return checker().check(
        source, chapter().select(list(exercise_ids)), name="test", file=file, integrated=integrated
    )
