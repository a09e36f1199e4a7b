"""Every command takes a chapter: named with --chapter, implied by an exercise id or by the file's name.

An instructor grades a week-2 export with ``--chapter 2``; a student checks ``chapter3.py``; the default
stays chapter 4, so what worked before still does.
"""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SUBMISSIONS = Path(__file__).resolve().parent / "submissions"
RIGHT2 = SUBMISSIONS / "chapter2" / "right_book_style.py"
RIGHT3 = SUBMISSIONS / "chapter3" / "right_book_style.py"

pytestmark = pytest.mark.xdist_group("chapters-commands")


def cgfs(*args, cwd=None, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=timeout
    )


def test_exercise_list_shows_every_chapter_in_order():
    done = cgfs("exercise", "list")
    assert done.returncode == 0, done.stderr
    heads = [line for line in done.stdout.splitlines() if line.startswith("chapter ")]
    assert heads == [
        "chapter 2: Basic Raytracing (chapter2.py)",
        "chapter 3: Light (chapter3.py)",
        "chapter 4: Shadows and Reflections (chapter4.py)",
        "chapter 5: Extending the Raytracer (chapter5.py)",
    ]
    ids = [line.split()[0] for line in done.stdout.splitlines() if line.startswith("  ") and line.split()[0] != "id"]
    assert ids[:3] == ["2.1", "2.2", "2.3"] and "3.1" in ids and "4.3" in ids and ids[-2:] == ["5.1", "5.2"]


def test_a_file_named_after_a_chapter_s_starter_is_checked_as_that_chapter(tmp_path):
    mine = tmp_path / "chapter3.py"
    shutil.copy(RIGHT3, mine)
    done = cgfs("check", mine, "--json", "--out", tmp_path / "images")
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads(done.stdout)
    assert {r["exercise"] for r in report["checks"]} == {"3.1", "3.2", "3.3"}
    assert report["score"] == report["max_score"] > 0


@pytest.mark.parametrize(
    "args, words",
    [
        (["--chapter", "3", "--exercise", "2.1"], "--exercise 2.*: not an exercise of chapter 3 (Light)"),
        (["--exercise", "2.1", "--exercise", "4.3"], "--exercise: ids of chapters 2, 4 at once"),
        (["--chapter", "9"], "--chapter 9: no such chapter; the chapters are 2 (02-basic-raytracing)"),
        (["--exercise", "3.9"], "no exercise '3.9' in chapter 3"),
    ],
)
def test_a_chapter_that_does_not_fit_is_one_line_and_exit_2(tmp_path, args, words):
    mine = tmp_path / "mine.py"
    shutil.copy(RIGHT2, mine)
    done = cgfs("check", mine, *args, "--out", tmp_path / "images")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert words in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "images").exists()


def test_grade_takes_a_chapter_and_its_starter_name_chooses_the_file(tmp_path):
    export = tmp_path / "week2"
    export.mkdir()
    shutil.copy(RIGHT2, export / "ana.py")
    wrong = RIGHT2.read_text() + "\n\n" + (SUBMISSIONS / "chapter2" / "wrong_y_down.py").read_text()
    (export / "ben.py").write_text(wrong)
    folder = export / "cleo"  # two .py files: the one named after the chapter's starter is graded
    folder.mkdir()
    shutil.copy(RIGHT2, folder / "chapter2.py")
    (folder / "scratch.py").write_text("print('notes')\n")
    out = tmp_path / "grades"
    done = cgfs("grade", export, "--out", out, "--chapter", "2", "--jobs", "2")
    assert done.returncode == 0, done.stderr
    with open(out / "grades.csv", newline="", encoding="utf-8-sig") as f:
        table = {row["submission"]: row for row in csv.DictReader(f)}
    assert set(table) == {"ana.py", "ben.py", "cleo"}
    full = table["ana.py"]["max_score"]
    assert table["ana.py"]["score"] == table["cleo"]["score"] == full
    assert float(table["ben.py"]["score"]) < float(full) and table["ben.py"]["mistakes"] == "ctv-y-down"
    assert {"canvas_to_viewport", "intersect_ray_sphere", "trace_ray"} <= set(table["ana.py"])  # chapter 2's columns
    assert "compute_lighting" not in table["ana.py"]
    # the pages name the chapter graded
    assert "<title>Chapter 2 (Basic Raytracing): the class at a glance</title>" in (out / "summary.html").read_text()
    feedback = (out / "submissions" / "ben.py" / "feedback.html").read_text()
    assert "<title>Chapter 2 feedback: ben.py</title>" in feedback
    assert "Your whole pipeline (all your functions together), official-basic-demo at 64 x 64:" in feedback


def test_the_autograder_grades_the_chapter_it_was_built_for(tmp_path):
    from cgfs.teaching.gradescope import autograder

    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    shutil.copy(RIGHT2, root / "submission" / "chapter2.py")
    assert autograder.main(["--root", str(root), "--chapter", "02-basic-raytracing"]) == 0
    results = json.loads((root / "results" / "results.json").read_text())
    names = [t["name"] for t in results["tests"]]
    assert names and all(n.startswith("2.") for n in names)
    assert results["score"] == sum(t["max_score"] for t in results["tests"]) > 0
    assert "--chapter {chapter}" in autograder.RUN_AUTOGRADER  # what the zip's run_autograder passes on
