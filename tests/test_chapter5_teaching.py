"""Chapter 5's teaching material: the camera of listing 5-1, as a student meets it.

Hand-written wrong functions lose points only in their own column and are named only when a
catalogued mistake (or two) explains every answer; no two pairs of chapter 5's mistakes answer
alike (a claim stronger than every chapter's, ``test_every_chapter.py``); the commands and the
walkthrough work for chapter 5.  One checker serves the module, so the trusted answers are
computed once.
"""

import itertools
import re
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

from .teaching import SUBMISSIONS, assert_named_exactly, run_walkthrough

pytestmark = pytest.mark.xdist_group("chapter5")

CHAPTER5 = SUBMISSIONS / "chapter5"
RIGHT = sorted(CHAPTER5.glob("right_*.py"))
SCENE = "official-camera-demo"

#: file -> (the function that must lose points, mistakes named (exactly))
CORPUS = {
    # not in the catalogue
    "wrong_normalized_d": ("camera_ray", []),
    "wrong_towards_point": ("camera_ray", []),
    "wrong_distance_one": ("camera_ray", []),
    "wrong_rotate_canvas_xy": ("camera_ray", []),
    "wrong_reversed_components": ("multiply_mv", []),
    "wrong_two_columns": ("multiply_mv", []),
    "wrong_ray_swapped": ("camera_ray", []),
    # catalogued mistakes, written in a student's own words
    "wrong_columns": ("multiply_mv", ["mmv-transposed"]),
    "wrong_diagonal": ("multiply_mv", ["mmv-diagonal-only"]),
    "wrong_not_turned": ("camera_ray", ["cr-no-rotation"]),
    "wrong_origin_rotated": ("camera_ray", ["cr-rotates-origin"]),
    "wrong_point_plus_position": ("camera_ray", ["cr-position-added"]),
    # two catalogued mistakes in one function: chapter 2's ray, unchanged
    "wrong_chapter2_ray": ("camera_ray", ["cr-no-rotation", "cr-origin-at-zero"]),
}
BASES = [p.stem for p in RIGHT]


@cache
def chapter():
    from cgfs.teaching.material.chapter import load_chapter

    return load_chapter(5)


@cache
def checker():
    from cgfs.teaching.checking.checker import Checker

    return Checker(chapter())


@cache
def check_file(text: str):
    return checker().check(text, chapter().select([]), name="test")


def graded() -> list[str]:
    """The functions the chapter's exercises grade."""
    return [f for f in chapter().functions if any(f in e.functions for e in chapter().exercises)]


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


# ---- the material ----


def test_the_chapter_declares_its_listings_functions_and_image():
    ch = chapter()
    assert ch.number == 5 and ch.title == "Extending the Raytracer"
    assert ch.contract.listings == ("cgfs.basic_raytracing", "cgfs.light", "cgfs.listing", "cgfs.camera")
    assert ch.contract.kinds == {"multiply_mv": "vector", "camera_ray": "ray"}
    assert graded() == ["multiply_mv", "camera_ray"]
    assert [e.id for e in ch.exercises] == ["5.1", "5.2"]
    integrated = ch.contract.integrated
    assert (integrated.scene, integrated.size, integrated.recursion_depth) == (SCENE, 64, 3)
    images = [c.image for e in ch.exercises for c in e.checks if c.image is not None]
    assert len(images) == 2 and all((i.scene, i.size, i.recursion_depth) == (SCENE, 64, 3) for i in images)
    assert {"canvas_to_viewport", "trace_ray", "compute_lighting"} <= set(ch.contract.contract.recorded)


def test_the_demo_matrix_is_used_as_written():
    from cgfs.scenefile import load_scene

    scene = load_scene(chapter().scenes_dir / f"{SCENE}.toml")
    assert scene.camera_position == (3.0, 0.0, 1.0)
    assert scene.camera_rotation == ((0.7071, 0.0, -0.7071), (0.0, 1.0, 0.0), (0.7071, 0.0, 0.7071))


# ---- the probes tell every mistake apart ----


def _answers(listings, function):
    from cgfs.teaching.checking.answers import evaluate

    contract = chapter().contract.contract
    tasks = [t for t in checker().tasks(chapter().select([function]), integrated=False) if t.kind == "call"]
    return tasks, [evaluate(listings, t, contract) for t in tasks]


def _same(kind, a, b) -> bool:
    from cgfs.teaching.checking.answers import results_match

    return all(results_match(kind, x, y) for x, y in zip(a, b))


@pytest.mark.parametrize("function", ["multiply_mv", "camera_ray"])
def test_every_mistake_changes_a_probe_answer_and_no_two_explanations_are_alike(function):
    from cgfs.teaching.material.mistakes import made
    from cgfs.teaching.material.student_file import reference_listings

    kind = chapter().contract.kinds[function]
    _, expected = _answers(reference_listings(chapter().contract), function)
    mistakes = chapter().mistakes_of(function)
    assert len(mistakes) >= 5
    answers = {}
    for combo in [(m,) for m in mistakes] + list(itertools.combinations(mistakes, 2)):
        listings = made(list(combo))
        if listings is not None:
            answers[tuple(m.id for m in combo)] = _answers(listings, function)[1]
    for ids, got in answers.items():
        assert not _same(kind, expected, got), ids
    assert all((m.id,) in answers for m in mistakes)
    for (a, got_a), (b, got_b) in itertools.combinations(answers.items(), 2):
        assert not _same(kind, got_a, got_b), (a, b)


def test_the_catalogue_asks_for_the_probes_the_brief_names():
    ids = {m.id for m in chapter().mistakes}
    assert {
        "mmv-transposed",
        "mmv-rows-swapped",
        "cr-no-rotation",
        "cr-transposed-rotation",
        "cr-origin-at-zero",
        "cr-rotates-origin",
        "cr-position-added",
        "cr-rotate-then-scale",
    } <= ids
    # no probe matrix is symmetric, and the cameras of the probes sit away from the origin
    for function, name in chapter().probes.names():
        for case in chapter().probes.cases(function, name):
            matrices = [a for a in case.args if isinstance(a, tuple) and len(a) == 3 and isinstance(a[0], tuple)]
            matrices += [case.scene.camera_rotation] if function == "camera_ray" else []
            for M in matrices:
                if M != ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
                    assert any(M[i][j] != M[j][i] for i in range(3) for j in range(3)), (name, M)


# ---- submissions as students write them ----


def test_the_corpus_is_complete_and_half_outside_the_catalogue():
    assert {p.stem for p in CHAPTER5.glob("wrong_*.py")} == set(CORPUS)
    outside = [name for name, (_, named) in CORPUS.items() if not named]
    assert len(CORPUS) >= 8 and len(outside) >= len(CORPUS) / 2
    assert len(RIGHT) >= 2


def _submission(name: str) -> str:
    base = BASES[sorted(CORPUS).index(name) % len(BASES)]
    return (CHAPTER5 / f"{base}.py").read_text() + "\n\n" + (CHAPTER5 / f"{name}.py").read_text()


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_a_hand_written_mistake_is_named_only_if_it_explains_every_answer(name):
    wrong, named = CORPUS[name]
    report = check_file(_submission(name))
    assert report.mistakes == named  # in the order the catalogue has them
    failed = assert_named_exactly(report, chapter(), {wrong}, named)
    assert set(report.points_by_function()) == set(graded())
    for r in failed:
        if not named:  # nothing is claimed: a probe's message shows the case and what was expected
            assert "mistake" not in r.message.lower()
            assert r.image is not None or "expected" in r.message


# ---- the commands ----


def test_exercise_list_and_start_know_chapter_5(tmp_path):
    listed = run("exercise", "list")
    assert listed.returncode == 0
    assert "chapter 5: Extending the Raytracer (chapter5.py)" in listed.stdout
    assert re.search(r"^\s+5\.1\s+10\s+multiply_mv\s", listed.stdout, re.MULTILINE)
    assert re.search(r"^\s+5\.2\s+\d+\s+camera_ray\s", listed.stdout, re.MULTILINE)
    folder = tmp_path / "work"
    started = run("exercise", "start", folder, "--chapter", "5")
    assert started.returncode == 0, started.stderr
    assert (folder / "chapter5.py").read_text() == chapter().starter.read_text()
    assert (folder / "walkthrough.ipynb").is_file()
    assert len(list(folder.glob("exercises/*/README.md"))) == 2
    checked = run("check", folder / "chapter5.py", "--chapter", "5", "--out", tmp_path / "images", cwd=tmp_path)
    assert checked.returncode == 1
    lines = [line for line in checked.stdout.splitlines() if line.startswith(("✓", "✗"))]
    assert len(lines) == 12 and all(line.startswith("✗") for line in lines)
    assert all(line.endswith("(not written yet)") for line in lines)
    assert checked.stdout.count("is not written yet (it is missing, or still raises NotImplementedError)") == 2
    assert "score 0/23" in checked.stdout


def test_trace_tells_the_camera_ray_and_ends_with_the_rendered_colour(tmp_path):
    from cgfs.canvas import read_png

    scene = chapter().scenes_dir / f"{SCENE}.toml"
    rendered = run("render", scene, "--size", "64x64", "-o", tmp_path / "demo.png", "-q")
    assert rendered.returncode == 0, rendered.stderr
    pixels = read_png(tmp_path / "demo.png")
    for column, row in ((32, 40), (12, 45)):
        traced = run("trace", scene, "--pixel", f"{column},{row}", "--size", "64x64")
        assert traced.returncode == 0, traced.stderr
        out = traced.stdout
        assert "camera ray: O = (3, 0, 1) (the camera's position)" in out
        assert "multiply_mv(M = ((0.7071, 0, -0.7071), (0, 1, 0), (0.7071, 0, 0.7071))" in out
        assert "D = camera rotation x the viewport point" in out
        assert "TraceRay  O = (3, 0, 1)" in out and "ComputeLighting" in out
        rgb = re.search(r"^rgb \[(\d+), (\d+), (\d+)\]", out, re.MULTILINE)
        assert [int(c) for c in rgb.groups()] == [int(c) for c in pixels[row, column]], (column, row)


def test_trace_with_a_submission_names_the_first_divergence(tmp_path):
    mine = tmp_path / "chapter5.py"
    mine.write_text(_submission("wrong_origin_rotated"))
    traced = run("trace", SCENE, "--pixel", "32,40", "--size", "64x64", "--submission", mine)
    assert traced.returncode == 0, traced.stderr
    assert "first divergence in pixel > camera_ray: camera_ray returned ((1.4142, 0, 2.8284)" in traced.stdout


# ---- the walkthrough ----


def test_the_walkthrough_runs_and_finds_then_clears_the_transposed_matrix(tmp_path):
    text = run_walkthrough(chapter().exercises_dir, tmp_path)
    assert "camera at (3.0, 0.0, 1.0)" in text[0]
    assert "of the pixels change when the camera is not turned" in text[1]
    assert "pixel (" in text[2] and "camera ray" in text[2] and "ClosestIntersection" in text[2]
    assert "mistakes found: ['mmv-transposed']" in text[4]
    assert "multiply_mv returned" in text[5]
    assert "all passed: True" in text[6]
    assert Path(tmp_path / "my_camera.py").is_file()
