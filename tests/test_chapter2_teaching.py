"""Chapter 2's teaching material: its checks, its catalogue, its commands and its notebook.

Only what is chapter 2's own; what every chapter must satisfy (the starter, the READMEs, probes
that tell the mistakes apart, each mistake named, right answers at full marks) is in
``test_every_chapter.py``.  One checker serves the module, so the trusted answers are computed
once. Hand-written submissions live in ``tests/submissions/chapter2/``: each wrong file defines one
wrong function, put on top of a right answer for the others, and the test states exactly which
catalogued mistakes are named (none for a mistake outside the catalogue).
"""

import re
import subprocess
import sys
from functools import cache

import pytest

from .teaching import SUBMISSIONS, assert_named_exactly, run_walkthrough

pytestmark = pytest.mark.xdist_group("chapter2")

HERE = SUBMISSIONS / "chapter2"
#: The right answers the wrong functions are put on top of (varied, so no style is assumed).
BASES = ["right_book_style", "right_own_helpers", "right_open_loops"]
#: file -> (the function that loses points, the mistakes named, exactly)
CORPUS = {
    # catalogued mistakes, written in a student's own words
    "wrong_y_down": ("canvas_to_viewport", ["ctv-y-down"]),
    "wrong_integer_division": ("canvas_to_viewport", ["ctv-integer-division"]),
    "wrong_no_distance": ("canvas_to_viewport", ["ctv-no-distance"]),
    "wrong_scene_canvas_size": ("canvas_to_viewport", ["ctv-scene-canvas-size"]),
    "wrong_center_minus_origin": ("intersect_ray_sphere", ["irs-center-minus-origin"]),
    "wrong_discriminant_plus": ("intersect_ray_sphere", ["irs-discriminant-plus"]),
    "wrong_first_hit": ("trace_ray", ["tr2-first-hit"]),
    # two catalogued mistakes in one function: chapter 1's screen formulas applied to canvas coordinates
    "wrong_screen_coords": ("canvas_to_viewport", ["ctv-y-down", "ctv-recentred"]),
    # not in the catalogue
    "wrong_half_canvas": ("canvas_to_viewport", []),
    "wrong_normalized_direction": ("canvas_to_viewport", []),
    "wrong_one_ratio": ("canvas_to_viewport", []),
    "wrong_z_towards_camera": ("canvas_to_viewport", []),  # the wide canvas's probes now have non-square pixels too
    "wrong_precedence": ("intersect_ray_sphere", []),
    "wrong_nearer_root_twice": ("intersect_ray_sphere", []),
    "wrong_inf_counts": ("trace_ray", []),
    "wrong_last_hit": ("trace_ray", []),
    "wrong_returns_none": ("trace_ray", []),
}


@cache
def chapter():
    from cgfs.teaching.material.chapter import load_chapter

    return load_chapter(2)


@cache
def checker():
    from cgfs.teaching.checking.checker import Checker

    return Checker(chapter())


def check_text(source: str, *exercise_ids: str, integrated: bool = False):
    return checker().check(source, chapter().select(list(exercise_ids)), name="test", integrated=integrated)


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


# ---- The material ----


def test_the_chapter_declares_its_three_functions_and_exercises_in_the_book_s_order():
    ch = chapter()
    assert (ch.number, ch.title, ch.contract.starter) == (2, "Basic Raytracing", "chapter2.py")
    assert ch.functions == ("canvas_to_viewport", "intersect_ray_sphere", "trace_ray")
    assert [(e.id, e.listing, e.functions) for e in ch.exercises] == [
        ("2.1", "2-3", ("canvas_to_viewport",)),
        ("2.2", "2-5", ("intersect_ray_sphere",)),
        ("2.3", "2-4", ("trace_ray",)),
    ]
    for e in ch.exercises:
        assert sum(1 for c in e.checks if c.image) == 1 and len(e.checks) >= 5, e.id
    assert ch.contract.integrated.scene == "official-basic-demo"


# ---- Right and wrong submissions ----


def test_the_corpus_is_complete_and_half_of_it_outside_the_catalogue():
    assert {p.stem for p in HERE.glob("wrong_*.py")} == set(CORPUS)
    outside = [name for name, (_, named) in CORPUS.items() if not named]
    assert len(CORPUS) >= 8 and len(outside) >= len(CORPUS) / 2 - 1


def _on_a_right_answer(name: str) -> str:
    base = BASES[sorted(CORPUS).index(name) % len(BASES)]
    return (HERE / f"{base}.py").read_text() + "\n\n" + (HERE / f"{name}.py").read_text()


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_a_hand_written_mistake_is_named_only_if_it_explains_every_answer(name):
    wrong, named = CORPUS[name]
    report = check_text(_on_a_right_answer(name))
    assert report.mistakes == named  # in the order the catalogue has them
    failed = assert_named_exactly(report, chapter(), {wrong}, named)
    assert set(report.points_by_function()) == set(chapter().functions)
    for r in failed:
        assert "expected" in r.message or r.image is not None


def test_a_miss_that_counts_at_infinity_is_shown_as_the_background_expected():
    report = check_text(_on_a_right_answer("wrong_inf_counts"), "2.3")
    background = next(r for r in report.results if r.name == "background")
    assert not background.passed and background.mistakes == ()
    assert "misses the only sphere" in background.message and "expected (40, 80, 120), got (255, 0, 0)" in (
        background.message
    )


# ---- The commands ----


def test_exercise_list_shows_chapter_2_s_exercises():
    result = run("exercise", "list", "--chapter", "2")
    assert result.returncode == 0, result.stderr
    assert "chapter 2: Basic Raytracing (chapter2.py)" in result.stdout
    for e in chapter().exercises:
        assert e.id in result.stdout and e.title in result.stdout


def test_exercise_start_writes_chapter2_and_checking_the_starter_fails_every_check(tmp_path):
    result = run("exercise", "start", "work", "--chapter", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    starter = tmp_path / "work" / "chapter2.py"
    assert starter.read_text() == chapter().starter.read_text()
    assert len(list((tmp_path / "work").glob("exercises/*/README.md"))) == 3
    check = run("check", starter, "--chapter", "2", "--out", tmp_path / "img", cwd=tmp_path)
    assert check.returncode == 1, check.stdout + check.stderr
    checks = [line for line in check.stdout.splitlines() if line.startswith(("\u2713", "\u2717"))]
    assert len(checks) == sum(len(e.checks) for e in chapter().exercises)
    assert all(line.startswith("\u2717") for line in checks)
    assert all(line.endswith("(not written yet)") for line in checks)  # each check one line: said once above
    assert [line for line in check.stdout.splitlines() if "is not written yet" in line] == [
        f"{f} is not written yet (it is missing, or still raises NotImplementedError): write "
        f"{f}{signature}; see the exercise's README."
        for f, signature in [("canvas_to_viewport", "(x, y, scene, options)"),
                             ("intersect_ray_sphere", "(O, D, sphere)"),
                             ("trace_ray", "(O, D, t_min, t_max, scene, options)")]
    ]  # fmt: skip


def test_check_names_a_mistake_with_its_hint_and_trace_steps_through_the_pixel(tmp_path):
    wrong = tmp_path / "chapter2.py"
    wrong.write_text(_on_a_right_answer("wrong_y_down"))
    result = run("check", wrong, "--exercise", "2.1", "--out", tmp_path / "img")
    assert result.returncode == 1
    assert "mistakes: ctv-y-down" in result.stdout and "Canvas y already points up" in result.stdout
    commands = re.findall(r"cgfs trace [^\n]*?--submission \S+", result.stdout)
    assert commands and not [c for c in commands if "--recursion-depth" in c or "epsilon" in c]  # chapter 2's flags
    trace = run("trace", "official-basic-demo", "--pixel", "32,50", "--size", "64x64", "--submission", wrong)
    assert trace.returncode == 0, trace.stderr
    assert "CanvasToViewport -> D = (0, -0.296875, 1)" in trace.stdout
    assert "sphere 0 (red, r = 1)" in trace.stdout and "colour (255, 0, 0)" in trace.stdout
    assert "first divergence in pixel > canvas_to_viewport" in trace.stdout


# ---- The notebook ----


def test_the_walkthrough_runs_and_finds_then_clears_the_y_mistake(tmp_path):
    text = run_walkthrough(chapter().exercises_dir, tmp_path)
    assert "pixel (32, 50): rgb [255, 0, 0]" in text[1] and "CanvasToViewport" in text[1]
    assert "mistakes found: ['ctv-y-down']" in text[3]
    assert "canvas_to_viewport returned (0, 0.296875, 1); expected (0, -0.296875, 1)" in text[4]
    assert "all passed: True" in text[5]
    assert (tmp_path / "my_viewport.py").is_file()
