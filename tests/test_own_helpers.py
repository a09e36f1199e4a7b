"""A file's own version of a function an earlier chapter grades: this chapter grades with the reference's in its
place, the file's own is checked on its own chapter's checks as a note, and the step-through shows it."""

import json
import subprocess
import sys
from functools import cache

import pytest

from .teaching import SUBMISSIONS, assert_named_exactly

pytestmark = pytest.mark.xdist_group("own-helpers")

#: Chapter 3 as the book writes it, with chapter 2's IntersectRaySphere written out (not graded in chapter 3).
BOOK3 = (SUBMISSIONS / "chapter3" / "right_book_style.py").read_text()
#: The slip a student makes in chapter 2's code: C - O for O - C (chapter 2's catalogue names it).
CENTER_MINUS_ORIGIN = BOOK3.replace("CO = subtract(O, sphere.center)", "CO = subtract(sphere.center, O)")
#: Chapter 5 as the book writes it, plus its own CanvasToViewport from chapter 2 with one axis's ratio for both.
OWN_VIEWPORT = (
    (SUBMISSIONS / "chapter5" / "right_book_style.py").read_text()
    + '''

def canvas_to_viewport(x, y, scene, options):
    return (x * scene.viewport_width / options.width, y * scene.viewport_width / options.width,
            scene.projection_plane_d)
'''
)


@cache
def checker(number: int):
    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapter

    return Checker(load_chapter(number))


@cache
def check(number: int, source: str):
    c = checker(number)
    return c.check(source, list(c.chapter.exercises), name="test", integrated=False)


def test_each_chapter_knows_the_earlier_functions_its_listings_use_and_do_not_grade():
    from cgfs.teaching.material.contract import contract_of

    earlier = {n: {f: folder.name[:2] for f, folder in contract_of(n).earlier.items()} for n in (2, 3, 4, 5)}
    assert earlier[2] == {}
    assert earlier[3] == {"canvas_to_viewport": "02", "intersect_ray_sphere": "02"}
    assert earlier[4] == {"canvas_to_viewport": "02"}  # chapter 4 grades IntersectRaySphere itself
    assert earlier[5] == {"canvas_to_viewport": "02", "intersect_ray_sphere": "04", "closest_intersection": "04",
                          "compute_lighting": "04", "reflect_ray": "04", "trace_ray": "04"}  # fmt: skip
    assert contract_of(3).contract.earlier == tuple(contract_of(3).earlier)


def test_a_slip_in_chapter_2_code_costs_chapter_3_nothing_and_is_named_in_a_note():
    from cgfs.teaching.material.chapter import load_chapter

    report = check(3, CENTER_MINUS_ORIGIN)
    assert_named_exactly(report, load_chapter(3), set(), [])  # trace_ray keeps every point
    (note,) = report.own_helpers
    assert (note.function, note.chapter, note.passed, note.checked) == ("intersect_ray_sphere", 2, False, True)
    assert note.mistakes == ("irs-center-minus-origin",)
    assert note.line.startswith("your own intersect_ray_sphere (chapter 2) differs: 2.")
    assert "expected (6, 4), got (-4, -6)" in note.line
    assert note.line.endswith("chapter 3's checks used the reference's, at no cost")
    assert report.as_dict()["own_helpers"][0]["mistakes"] == ["irs-center-minus-origin"]


def test_a_right_own_helper_is_said_to_pass_and_one_in_chapter_5_is_not_blamed_on_camera_ray():
    from cgfs.teaching.material.chapter import load_chapter

    (note,) = check(3, BOOK3).own_helpers
    assert note.passed and note.line == ("your own intersect_ray_sphere (chapter 2) passes chapter 2's checks; "
                                         "chapter 3's checks used the reference's")  # fmt: skip
    report = check(5, OWN_VIEWPORT)
    assert_named_exactly(report, load_chapter(5), set(), [])
    (note,) = report.own_helpers
    assert (note.function, note.chapter, note.passed) == ("canvas_to_viewport", 2, False)


def test_a_file_without_earlier_functions_gets_no_note_and_a_stub_of_one_is_not_checked():
    assert check(3, (SUBMISSIONS / "chapter3" / "right_own_helpers.py").read_text()).own_helpers == []
    stubbed = BOOK3.replace("def intersect_ray_sphere(O, D, sphere):\n",
                            "def intersect_ray_sphere(O, D, sphere):\n    raise NotImplementedError\n\n\n"
                            "def _unused(O, D, sphere):\n", 1)  # fmt: skip
    report = check(3, stubbed)
    assert report.own_helpers == [] and report.passed


def test_graded_children_hold_the_reference_s_helper_and_the_whole_file_its_own():
    """The binding itself: a function graded alone calls the reference's helper; the whole file calls its own."""
    from cgfs.teaching.material.student_file import bind_source

    graded = bind_source(CENTER_MINUS_ORIGIN, only=["trace_ray"], chapter=3)
    whole = bind_source(CENTER_MINUS_ORIGIN, chapter=3)
    assert graded.own_earlier == whole.own_earlier == ("intersect_ray_sphere",)
    ray = ((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    from cgfs.scene import Sphere

    ball = Sphere((0.0, 0.0, 5.0), 1.0, (255.0, 0.0, 0.0))
    assert graded.module_globals["intersect_ray_sphere"](*ray, ball) == (6.0, 4.0)
    assert whole.module_globals["intersect_ray_sphere"](*ray, ball) == (-4.0, -6.0)
    assert whole.namespace["intersect_ray_sphere"] is whole.module_globals["intersect_ray_sphere"]


def _cgfs(*args, cwd):
    return subprocess.run([sys.executable, "-m", "cgfs", *args], capture_output=True, text=True, cwd=cwd, timeout=180)


def test_check_says_the_note_once_at_the_top_and_the_step_through_shows_the_student_s_helper(tmp_path):
    (tmp_path / "chapter3.py").write_text(CENTER_MINUS_ORIGIN)
    checked = _cgfs("check", "chapter3.py", cwd=tmp_path)
    assert checked.returncode == 0, checked.stderr
    lines = checked.stdout.splitlines()
    assert lines[0].startswith("chapter 3 (Light)")
    assert lines[1].startswith("note: your own intersect_ray_sphere (chapter 2) differs")
    assert sum("your own" in line for line in lines) == 1
    traced = _cgfs("trace", "official-specular-demo", "--chapter", "3", "--submission", "chapter3.py",
                   "--pixel", "32,32", "--size", "64x64", "--json", cwd=tmp_path)  # fmt: skip
    assert traced.returncode == 0, traced.stderr
    data = json.loads(traced.stdout)
    assert data["first_divergence"]["function"] == "intersect_ray_sphere"
