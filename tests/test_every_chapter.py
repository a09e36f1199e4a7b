"""What every chapter must satisfy, shipped or a course's own: each rule once, run for every chapter.

The chapters are every shipped teaching folder (chapters 2 to 5) and the fake chapter of
``tests/fake_chapter`` (a course's own, with a listing module of its own).  A per-chapter test file
(``test_chapterN_teaching.py``, and chapter 4's ``test_teaching_*.py``) holds only what is that
chapter's own: the exercises it declares, its corpus of hand-written submissions, its commands and
its notebook.
"""

import ast
import itertools
import sys
from functools import cache
from pathlib import Path

import pytest

from cgfs.chapters import CHAPTERS_DIR, teaching_folders
from cgfs.teaching.isolation.child_runtime import STUDENT_API

from .teaching import SUBMISSIONS

FAKE = Path(__file__).resolve().parent / "fake_chapter"
FOLDERS = {name: CHAPTERS_DIR / name for name in teaching_folders()} | {"07-fog": FAKE / "07-fog"}


def _grouped(values):
    """pytest params of ``(folder name, value)``, each chapter's in one xdist group so its checker is built once."""
    return [pytest.param(name, value, id=f"{name}-{getattr(value, 'id', getattr(value, 'stem', value))}",
                         marks=pytest.mark.xdist_group(f"every-{name}")) for name, value in values]  # fmt: skip


@cache
def chapter(name: str):
    from cgfs.teaching.material.chapter import load_chapter

    if str(FAKE) not in sys.path:  # the fake chapter's listings (toylistings) import from beside it
        sys.path.insert(0, str(FAKE))
    return load_chapter(FOLDERS[name])


@cache
def checker(name: str):
    from cgfs.teaching.checking.checker import Checker

    return Checker(chapter(name))


def _mistakes():
    return [(name, m) for name in FOLDERS for m in chapter(name).mistakes]


def _right_answers():
    """Each chapter's right answers written as students write them (``tests/submissions/chapterN/right_*.py``)."""
    found = []
    for name in FOLDERS:
        number = chapter(name).number
        found += [(name, p) for p in sorted((SUBMISSIONS / f"chapter{number}").glob("right_*.py"))]
    return found


CHAPTERS = sorted(FOLDERS)


# ---- The material ----


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_graded_function_has_an_exercise_and_every_exercise_checks_its_functions_with_an_image(name):
    ch = chapter(name)
    assert {f for e in ch.exercises for f in e.functions} == set(ch.functions)
    for e in ch.exercises:
        assert {c.function for c in e.checks} == set(e.functions), e.id
        assert any(c.image for c in e.checks), f"{e.id} has no image check"
    titles = [(c.function, c.title) for e in ch.exercises for c in e.checks]
    assert len(titles) == len(set(titles))  # each check of a function is its own line in a report


@pytest.mark.parametrize("name", CHAPTERS)
def test_every_mistake_is_described_in_the_readme_of_an_exercise_of_its_function(name):
    ch = chapter(name)
    for mistake in ch.mistakes:
        readmes = [e.readme.read_text() for e in ch.exercises if mistake.function in e.functions]
        assert any(f"`{mistake.id}`" in text for text in readmes), mistake.id


@pytest.mark.parametrize("name", CHAPTERS)
def test_the_starter_defines_each_graded_function_with_its_parameters_raising_not_implemented(name):
    ch = chapter(name)
    tree = ast.parse(ch.starter.read_text())
    functions = {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert set(functions) == set(ch.functions)  # the rest is the reference's, called by name
    for function, node in functions.items():
        assert tuple(a.arg for a in node.args.args) == ch.contract.contract.function(function).parameters
        assert ast.get_docstring(node), function
        assert isinstance(node.body[-1], ast.Raise) and "NotImplementedError" in ast.unparse(node.body[-1])
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert imported <= {f"cgfs.{m}" for m in STUDENT_API} | {"math"}, "a starter imports only the student API"


def _probe_answers(name: str, listings, function: str) -> list:
    from cgfs.teaching.checking.answers import evaluate

    ch = chapter(name)
    answers = []
    for task in checker(name).tasks(ch.select([function]), integrated=False):
        if task.kind != "call":
            continue
        try:
            answers.append(evaluate(listings, task, ch.contract.contract))
        except Exception as exc:  # a mistake may raise (a math domain error): that is its answer
            answers.append(type(exc).__name__)
    return answers


def _alike(kind: str, xs: list, ys: list) -> bool:
    from cgfs.teaching.checking.answers import results_match

    return len(xs) == len(ys) and all(
        x == y if isinstance(x, str) or isinstance(y, str) else results_match(kind, x, y) for x, y in zip(xs, ys)
    )


@pytest.mark.parametrize("name", CHAPTERS)
def test_the_probes_tell_every_mistake_and_every_pair_from_the_reference_and_every_other_mistake(name):
    """A diagnosis can only name what the probes tell apart: each mistake (and each pair of a function's mistakes,
    made together) changes some probe answer, no two mistakes answer alike, and no pair answers like a third.

    Two pairs may answer alike: one mistake can hide another (without shadows, how the shadow ray is cast
    changes nothing), and a chapter that claims more says so in its own tests (chapter 5's).
    """
    from cgfs.teaching.material.mistakes import made
    from cgfs.teaching.material.student_file import reference_listings

    ch = chapter(name)
    for function in ch.functions:
        kind = ch.contract.kinds[function]
        reference = _probe_answers(name, reference_listings(ch.contract), function)
        mistakes = ch.mistakes_of(function)
        singles = {m.id: _probe_answers(name, made([m]), function) for m in mistakes}
        for m in mistakes:
            assert not _alike(kind, singles[m.id], reference), f"{m.id} changes no probe answer"
        for a, b in itertools.combinations(mistakes, 2):
            assert not _alike(kind, singles[a.id], singles[b.id]), f"{a.id} and {b.id} give the same answers"
            pair = made([a, b])
            if pair is None:  # they edit the same words: contradictory mistakes
                continue
            both = _probe_answers(name, pair, function)
            assert not _alike(kind, both, reference), f"{a.id} + {b.id} change no probe answer"
            for m in mistakes:
                if m not in (a, b):
                    assert not _alike(kind, both, singles[m.id]), f"{a.id} + {b.id} give the answers of {m.id}"


# ---- Checked in the sandbox ----


@pytest.mark.slow
@pytest.mark.parametrize(("name", "mistake"), _grouped(_mistakes()))
def test_each_catalogued_mistake_is_named_by_its_function_s_checks_and_costs_points_there_only(name, mistake):
    ch = chapter(name)
    report = checker(name).check(mistake.submission_text(), ch.select([mistake.function]), integrated=False)
    assert report.mistakes == [mistake.id]
    failed = [r for r in report.results if not r.passed and not r.not_implemented]  # it defines its function only
    assert failed and {r.function for r in failed} == {mistake.function}
    hinted = [r for r in failed if mistake.id in r.mistakes]
    assert hinted and all(mistake.hint in r.hint for r in hinted)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "path"), _grouped(_right_answers()))
def test_a_right_answer_written_as_students_write_it_gets_full_marks_and_the_whole_pipeline_image(name, path):
    ch = chapter(name)
    report = checker(name).check(path.read_text(), list(ch.exercises), integrated=True)
    assert [(r.title, r.message) for r in report.results if not r.passed] == []
    assert report.score == report.max_score == sum(e.max_points for e in ch.exercises) > 0
    assert report.mistakes == [] and [r.relation for r in report.results if r.relation] == []
    if ch.contract.integrated is not None:
        assert report.integrated is not None and report.integrated.share <= 0.005


def test_every_chapter_with_a_catalogue_has_right_answers_written_as_students_write_them():
    with_corpus = {name for name, _ in _right_answers()}
    assert with_corpus == {name for name in FOLDERS if name in teaching_folders()}  # the fake chapter has none
    assert all(sum(n == name for n, _ in _right_answers()) >= 2 for name in with_corpus)
