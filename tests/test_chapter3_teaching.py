"""Chapter 3's teaching material: hand-written mistakes named only when they explain every answer, relations,
the commands, the walkthrough.  What every chapter must satisfy is in ``test_every_chapter.py``."""

import os
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from .teaching import SUBMISSIONS, assert_named_exactly, run_walkthrough

pytestmark = pytest.mark.xdist_group("chapter3")

CHAPTER3 = SUBMISSIONS / "chapter3"


@cache
def chapter():
    from cgfs.teaching.material.chapter import load_chapter

    return load_chapter(3)


@cache
def checker():
    """One checker for the module, so the trusted answers are computed once."""
    from cgfs.teaching.checking.checker import Checker

    return Checker(chapter())


@cache
def whole_chapter(source: str):
    return checker().check(source, list(chapter().exercises), name="test", integrated=False)


# ---- The material ----


def test_the_chapter_declares_its_functions_exercises_and_integrated_image():
    ch = chapter()
    assert (ch.number, ch.title, ch.functions) == (3, "Light", ("compute_lighting", "trace_ray"))
    assert [e.id for e in ch.exercises] == ["3.1", "3.2", "3.3"]
    assert [e.functions for e in ch.exercises] == [("compute_lighting",)] * 2 + [("trace_ray",)]
    assert ch.contract.integrated.scene == "official-specular-demo"
    for e in ch.exercises:
        assert sum(1 for c in e.checks if c.image) == 1, e.id
    # 3.1's probes are all matte, so a function without the specular term passes them
    for spec in ch.exercises[0].checks:
        if spec.probe:
            assert all(case.args[3] == -1 for case in ch.probes.cases(spec.function, spec.probe)), spec.name
    # two exercises share compute_lighting: each check is still its own task and title
    titles = [c.title for e in ch.exercises for c in e.checks]
    assert len(titles) == len(set(titles))


def test_forgetting_the_ambient_light_is_stated_as_the_relation_without_it():
    """The relations written for chapter 4 read chapter 3's terms too (no light is ever blocked)."""
    from cgfs.chapters.raytracer import relations
    from cgfs.teaching.checking.answers import evaluate
    from cgfs.teaching.material.chapter_helpers import Failure
    from cgfs.teaching.material.student_file import reference_listings

    ref = reference_listings(chapter().contract)
    tasks = [
        t
        for t in checker().tasks(chapter().select(["3.1"]), integrated=False)
        if t.kind == "call" and "diffuse demo" in t.id
    ]
    contract = chapter().contract
    expected = [evaluate(ref, t, contract.contract) for t in tasks]
    failures = [Failure(t, e, e - 0.2) for t, e in zip(tasks, expected, strict=True)]
    found = relations.find_relation(contract, "compute_lighting", failures)
    assert found.name == "without the ambient light"
    assert found.sentences[0] == "your result equals the reference's without the ambient light's 0.2"
    terms = relations.parts_of(contract, tasks[0])
    assert [t.kind for t in terms] == ["ambient", "point", "directional"] and not any(t.blocked for t in terms)


# ---- Right answers and hand-written mistakes, checked as a whole chapter ----

RIGHT = ["right_book_style", "right_own_helpers"]

#: file -> (the right answer it goes on top of, mistakes named (exactly); none: outside the catalogue)
CORPUS = {
    # catalogued mistakes, written in a student's own words
    "wrong_point_l_reversed": ("right_own_helpers", ["cl-point-l-reversed"]),
    "wrong_specular_times_s": ("right_book_style", ["cl-specular-times-s"]),
    "wrong_no_rv_test": ("right_own_helpers", ["cl-specular-facing-away"]),
    "wrong_two_in_lighting": ("right_book_style", ["cl-negative-diffuse", "cl-no-ambient"]),
    "wrong_v_is_d": ("right_book_style", ["tr-view-along-ray"]),
    "wrong_only_t1": ("right_book_style", ["tr-far-root"]),
    # not in the catalogue
    "wrong_v_not_normalized": ("right_own_helpers", []),
    "wrong_directional_as_point": ("right_book_style", []),
    "wrong_blinn_phong": ("right_own_helpers", []),
    "wrong_clamps_colour": ("right_book_style", []),
    "wrong_normal_over_r2": ("right_book_style", []),
    "wrong_trace_ignores_t_min": ("right_book_style", []),
    # slips no probe caught once (each got full marks): the ambient light set with = (every probe listed it
    # first), the highlight only where n.l > 0 (no probe had n.l <= 0 with r.v > 0), P = t D without O
    # (every TraceRay probe started at the camera)
    "wrong_ambient_assigned": ("right_own_helpers", []),
    "wrong_specular_only_when_lit": ("right_book_style", []),
    "wrong_point_from_the_camera": ("right_own_helpers", []),
    "wrong_rounded_colour": ("right_book_style", []),
    "wrong_matte_everywhere": ("right_own_helpers", []),
    # found by mutation testing: no probe had a sphere whose near root is below t_min and far root above it
    "wrong_smaller_root": ("right_own_helpers", []),
}


def test_the_corpus_is_complete_and_half_outside_the_catalogue():
    assert {p.stem for p in CHAPTER3.glob("wrong_*.py")} == set(CORPUS)
    assert {p.stem for p in CHAPTER3.glob("right_*.py")} == set(RIGHT)
    outside = [name for name, (_, named) in CORPUS.items() if not named]
    assert len(CORPUS) >= 8 and len(outside) >= len(CORPUS) / 2


def _wrong_function(source: str) -> str:
    return "trace_ray" if "def trace_ray" in source else "compute_lighting"


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_a_hand_written_mistake_is_named_only_if_it_explains_every_answer(name):
    base, named = CORPUS[name]
    wrong = (CHAPTER3 / f"{name}.py").read_text()
    report = whole_chapter((CHAPTER3 / f"{base}.py").read_text() + "\n\n" + wrong)
    failed = assert_named_exactly(report, chapter(), {_wrong_function(wrong)}, named)
    assert set(report.points_by_function()) == set(chapter().functions)
    if not named:  # nothing false is claimed: no mistake, and the hint says what the check tests
        assert all(r.hint.startswith("What this checks:") for r in failed)


def test_a_mistake_of_3_2_is_invisible_to_3_1_alone():
    wrong = (
        (CHAPTER3 / "right_book_style.py").read_text() + "\n\n" + (CHAPTER3 / "wrong_specular_times_s.py").read_text()
    )
    report = checker().check(wrong, chapter().select(["3.1"]), name="test", integrated=False)
    assert report.passed and report.mistakes == []


# ---- The commands ----


def _cgfs(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *args], capture_output=True, text=True, timeout=300, cwd=cwd, env=env
    )


def test_exercise_list_start_check_and_trace(tmp_path):
    listed = _cgfs("exercise", "list", "--chapter", "3")
    assert listed.returncode == 0, listed.stderr
    assert all(e in listed.stdout for e in ("3.1", "3.2", "3.3")), listed.stdout
    started = _cgfs("exercise", "start", str(tmp_path / "work"), "--chapter", "3")
    assert started.returncode == 0, started.stdout + started.stderr
    starter = tmp_path / "work" / "chapter3.py"
    assert starter.is_file()
    check = _cgfs("check", str(starter), "--chapter", "3", cwd=tmp_path)
    assert check.returncode == 1, check.stdout + check.stderr
    failures = [line for line in check.stdout.splitlines() if line.startswith("✗")]
    assert len(failures) == sum(len(e.checks) for e in chapter().exercises)
    assert all(line.endswith("(not written yet)") for line in failures)
    assert check.stdout.count("is not written yet") == 2  # compute_lighting and trace_ray, each said once
    trace = _cgfs(
        "trace", str(chapter().scenes_dir / "official-specular-demo.toml"), "--pixel", "300,400", cwd=tmp_path
    )
    assert trace.returncode == 0, trace.stderr
    out = trace.stdout
    assert "sphere 0 (red, r = 1): roots" in out and "nearest in the interval: sphere 0" in out
    assert "ambient 0.2: +0.2" in out and "point light 0.6 at (2, 1, 0)" in out and "diffuse +" in out
    assert "shadow ray" not in out and "ClosestIntersection" not in out
    assert "colour = " in out and "rgb [172, 0, 0]" in out


def test_the_step_through_names_a_submission_s_first_divergence(tmp_path):
    wrong = tmp_path / "chapter3.py"
    wrong.write_text(
        (CHAPTER3 / "right_book_style.py").read_text() + "\n\n" + (CHAPTER3 / "wrong_v_is_d.py").read_text()
    )
    trace = _cgfs("trace", "official-specular-demo", "--pixel", "0,15", "--size", "64x64", "--submission", str(wrong))
    assert trace.returncode == 0, trace.stderr
    assert "trace_ray called compute_lighting with V = (-0.5, 0.25, 1)" in trace.stdout
    assert "yours is negated" in trace.stdout


def test_an_image_check_s_trace_command_runs_as_printed_with_only_the_flags_it_needs(tmp_path, monkeypatch, capsys):
    import shlex

    from cgfs.cli import main

    # not in the catalogue: the specular term divides by |R| + |V| instead of |R| |V|
    source = (CHAPTER3 / "right_book_style.py").read_text()
    assert "(length(R) * length(V))" in source
    (tmp_path / "chapter3.py").write_text(source.replace("(length(R) * length(V))", "(length(R) + length(V))"))
    report = checker().check((tmp_path / "chapter3.py").read_text(), chapter().select(["3.2"]), name="chapter3.py",
                             integrated=False)  # fmt: skip
    (image,) = [r for r in report.results if r.name == "image"]
    assert not image.passed and report.mistakes == []
    command = image.message.split("Step through that pixel: ", 1)[1].split()
    # the scene file's own depth, epsilons and interval are what the check used: no flag repeats them
    assert command == shlex.split("cgfs trace official-specular-demo --pixel 0,15 --size 64x64 "
                                  "--submission chapter3.py")  # fmt: skip
    monkeypatch.chdir(tmp_path)
    capsys.readouterr()
    assert main(command[1:]) == 0
    out = capsys.readouterr().out
    assert "first divergence in pixel > trace_ray > compute_lighting" in out
    assert "(what cgfs render writes at this pixel with these options)" in out
    # asked for chapter 4's shadows, the chapter 3 submission is still traced with chapter 3's listings
    assert main([*command[1:], "--shadows"]) == 0
    out = capsys.readouterr().out
    assert "what cgfs render writes" not in out
    assert "with chapter 3's listings; cgfs render draws this scene with these options in chapter 4's model" in out


# ---- The walkthrough ----


def test_the_walkthrough_runs_and_finds_then_clears_the_length_mistake(tmp_path):
    text = run_walkthrough(chapter().exercises_dir, tmp_path)
    assert "lighting changes" in text[0]
    assert "pixel (100, 140): rgb [172, 0, 0]" in text[1] and "ComputeLighting" in text[1]
    assert "mistakes found: ['cl-diffuse-over-l-only']" in text[3]
    assert "all passed: True" in text[4]
    assert (tmp_path / "my_lighting.py").is_file()
