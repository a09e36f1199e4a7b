"""Shared pieces of the teaching-harness tests: chapter 4's material, one checker, the submission corpora.

Chapter 4 is named here, not taken as a default: the tests of the harness's machinery (the sandbox,
grading, the step-through) run on it, and each other chapter's tests name theirs the same way
(``test_chapterN_teaching.py``; what every chapter must satisfy is ``test_every_chapter.py``).
"""

from functools import cache
from pathlib import Path

SUBMISSIONS = Path(__file__).resolve().parent / "submissions"
#: Chapter 4's corpus of submissions written as students write them (each chapter has its folder).
CHAPTER4 = SUBMISSIONS / "chapter4"


def _contract():
    from cgfs.chapters import find_chapter
    from cgfs.teaching.material.contract import load_contract

    return load_contract(find_chapter(4))


#: Chapter 4's graded functions, in chapter order.
CONTRACT = _contract().names
RIGHT_ANSWERS = sorted(CHAPTER4.glob("right_*.py"))


@cache
def chapter():
    from cgfs.teaching.material.chapter import load_chapter

    return load_chapter(4)


#: How long a task may run in the checker of tests that only need one that never ends.
SHORT_TASK_SECONDS = 0.5


@cache
def checker(task_seconds: float | None = None):
    """One checker for the whole test run, so the trusted answers are computed once.

    ``task_seconds`` (e.g. :data:`SHORT_TASK_SECONDS`) gives a second checker whose child stops
    each task sooner, for tests of code that never finishes.
    """
    from cgfs.teaching.checking.checker import Checker

    return Checker(chapter()) if task_seconds is None else Checker(chapter(), task_seconds=task_seconds)


def check_text(
    source: str,
    *exercise_ids: str,
    integrated: bool = False,
    task_seconds: float | None = None,
    file: str | None = None,
):
    return checker(task_seconds).check(
        source, chapter().select(list(exercise_ids)), name="test", file=file, integrated=integrated
    )


def run_walkthrough(exercises_dir: Path, where: Path) -> list[str]:
    """Run a chapter's walkthrough notebook from top to bottom in ``where``; the text each code cell printed.

    The notebook must ship without outputs and run without an error.
    """
    import shutil

    import nbformat
    from nbclient import NotebookClient

    path = where / "walkthrough.ipynb"
    shutil.copy(exercises_dir / "walkthrough.ipynb", path)
    notebook = nbformat.read(path, as_version=4)
    code = [c for c in notebook.cells if c.cell_type == "code"]
    assert all(not c.get("outputs") for c in code), "the notebook is shipped with outputs"
    NotebookClient(notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(where)}}).execute()
    assert [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"] == []
    return ["".join(_printed(o) for o in c.get("outputs", [])) for c in code]


def _printed(output) -> str:
    data = output.get("data", {})
    return output.get("text", "") + data.get("text/plain", "") + data.get("text/html", "")


def assert_named_exactly(report, chapter, wrong: set[str], named: list[str]) -> list:
    """The diagnosis rule every chapter's corpus is held to; returns the failed results.

    Exactly ``named`` is named (in the report and on its checks, each with its hint), the
    ``wrong`` functions lose points in their own columns, every other function keeps full
    marks, and no message is a traceback.
    """
    assert sorted(report.mistakes) == sorted(named)
    assert {m for r in report.results for m in r.mistakes} == set(named)
    points, maxima = report.points_by_function(), {}
    for r in report.results:
        maxima[r.function] = maxima.get(r.function, 0.0) + r.max_points
    for function, most in maxima.items():
        if function in wrong:
            assert points[function] < most, function
        else:
            assert points[function] == most, (function, [r.message for r in report.results if not r.passed])
    failed = [r for r in report.results if not r.passed]
    assert {r.function for r in failed} == set(wrong)
    for r in failed:
        assert "Traceback" not in r.message
        assert all(chapter.mistake(m).hint in r.hint for m in r.mistakes)
    return failed


#: The system's interpreter: a job's uid can run it where this process's own lives under a root-only home.
SYSTEM_PYTHON = "/usr/bin/python3"


def rlimits_level_env() -> dict | None:
    """The environment that grades at ``rlimits+uid`` (no mount namespace) with the system's Python; None if not here.

    It needs root, and a system Python of this one's minor version (numpy is staged from this process).
    """
    import os
    import subprocess
    import sys

    from cgfs.teaching.isolation import sandbox

    if os.geteuid() != 0 or not os.path.exists(SYSTEM_PYTHON):
        return None
    version = subprocess.run([SYSTEM_PYTHON, "-c", "import sys; print(sys.version_info[:2])"], capture_output=True,
                             text=True).stdout.strip()  # fmt: skip
    if version != str(sys.version_info[:2]) or sandbox.check("rlimits+uid", SYSTEM_PYTHON) is not None:
        return None
    return {"CGFS_SANDBOX": "rlimits+uid", "CGFS_CHILD_PYTHON": SYSTEM_PYTHON}


def grading_levels() -> list:
    """pytest params: grading at the level probed here, and at ``rlimits+uid`` where :func:`rlimits_level_env` works."""
    import pytest

    env = rlimits_level_env()
    skip = pytest.mark.skip(reason="rlimits+uid with the system's Python does not work here (needs root and "
                                   f"{SYSTEM_PYTHON} of this Python's minor version)")  # fmt: skip
    return [pytest.param({}, id="probed"), pytest.param(env or {}, id="rlimits+uid", marks=() if env else skip)]
