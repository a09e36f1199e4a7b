"""Batch grading: what counts as a submission, the gradebook, Gradescope's results, resuming, reuse."""

import csv
import json
import signal
import subprocess
import sys
import time
import zipfile

import pytest

from cgfs import report as html
from cgfs.teaching.grade import STATUSES
from cgfs.teaching.reuse import static_reuse
from cgfs.teaching.submissions import discover

from .teaching import SUBMISSIONS, chapter

BOOK = (SUBMISSIONS / "right_book_style.py").read_text()
COLUMNS = [
    "submission",
    "score",
    "max_score",
    "status",
    "intersect_ray_sphere",
    "closest_intersection",
    "compute_lighting",
    "reflect_ray",
    "trace_ray",
    "mistakes",
]


def grade(*args, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", "grade", *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


def rows(out):
    with open(out / "grades.csv", newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture
def batch(tmp_path):
    """A folder as an LMS exports it: loose files, students' folders, a zip, and some that are not right."""
    folder = tmp_path / "export"
    folder.mkdir()
    (folder / "right.py").write_text(BOOK)
    (folder / "acne").mkdir()
    (folder / "acne" / "chapter4.py").write_text(chapter().mistake("cl-shadow-t-min-zero").submission_text())
    (folder / "acne" / "scratch.py").write_text("print('notes')\n")
    with zipfile.ZipFile(folder / "zipped.zip", "w") as z:
        z.writestr("work/chapter4.py", (SUBMISSIONS / "right_own_helpers.py").read_text())
    (folder / "broken.py").write_text("def trace_ray(:\n")
    (folder / "empty").mkdir()
    (folder / "cheat.py").write_text("from cgfs.listing import compute_lighting\n")
    return folder


def test_a_batch_gives_a_gradebook_results_and_pages(batch, tmp_path):
    out = tmp_path / "grades"
    result = grade(batch, "--out", out, "--jobs", "2")
    assert result.returncode == 0, result.stderr
    with open(out / "grades.csv", newline="") as f:
        assert next(csv.reader(f)) == COLUMNS
    table = {r["submission"]: r for r in rows(out)}
    assert set(table) == {"right", "acne", "zipped", "broken", "empty", "cheat"}
    assert table["right"]["score"] == table["right"]["max_score"] == "64" and table["right"]["status"] == "graded"
    assert table["zipped"]["score"] == "64"
    assert table["acne"]["status"] == "graded" and table["acne"]["mistakes"] == "cl-shadow-t-min-zero"
    assert table["acne"]["compute_lighting"] != "0" and table["acne"]["trace_ray"] == "0"
    assert table["broken"]["status"] == "error" and table["broken"]["score"] == "0"
    assert table["empty"]["status"] == "rejected"
    assert table["cheat"]["compute_lighting"] == "0"
    assert {r["status"] for r in table.values()} <= set(STATUSES)

    results = json.loads((out / "acne" / "results.json").read_text())
    assert {"score", "execution_time", "output", "tests"} <= set(results)
    for test in results["tests"]:
        assert {"name", "number", "score", "max_score", "status", "output", "tags", "visibility"} <= set(test)
        assert test["visibility"] in ("visible", "hidden", "after_due_date", "after_published")
        assert len(test["tags"]) == 2 and test["tags"][1].startswith("listing ")
    assert results["score"] == float(table["acne"]["score"])
    acne = next(t for t in results["tests"] if t["name"] == "4.3 compute_lighting: no shadow acne")
    assert acne["status"] == "failed" and "options.shadow_epsilon" in acne["output"]
    cheat = json.loads((out / "cheat" / "results.json").read_text())
    assert any("cgfs's own" in t["output"] for t in cheat["tests"] if "compute_lighting" in t["tags"])

    for page in [out / "summary.html", out / "acne" / "feedback.html", out / "empty" / "feedback.html"]:
        text = page.read_text()
        for address in html.referenced_files(text):
            assert not html.is_external(address), address
            if not address.startswith(("#", "data:")):
                assert (page.parent / address).exists(), address
    summary = (out / "summary.html").read_text()
    assert "cl-shadow-t-min-zero" in summary and 'href="acne/feedback.html"' in summary
    assert "Shadow rays start at t = 0" in (out / "acne" / "feedback.html").read_text()


def test_a_second_run_keeps_what_is_graded_and_regrades_only_what_changed(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for k in range(3):
        (folder / f"s{k}.py").write_text(BOOK)
    out = tmp_path / "out"
    assert grade(folder, "--out", out, "--exercise", "reflect-ray").returncode == 0
    stamps = {k: (out / f"s{k}" / "grade.json").stat().st_mtime_ns for k in range(3)}
    (folder / "s1.py").write_text(BOOK.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)"))
    again = grade(folder, "--out", out, "--exercise", "reflect-ray")
    assert again.returncode == 0 and "1 graded now, 2 kept" in again.stdout
    assert (out / "s0" / "grade.json").stat().st_mtime_ns == stamps[0]
    assert (out / "s1" / "grade.json").stat().st_mtime_ns != stamps[1]
    table = rows(out)
    assert [r["submission"] for r in table] == ["s0", "s1", "s2"]
    assert table[1]["mistakes"] == "rr-missing-two"


def test_a_batch_killed_midway_resumes_without_losing_or_repeating_rows(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    slow = (
        "import time\ndef reflect_ray(R, N):\n    time.sleep(0.4)\n"
        "    return tuple(2 * N[1] * R[1] * n - r for n, r in zip(N, R))\n"
    )
    for k in range(6):
        (folder / f"s{k}.py").write_text(slow if k % 2 else BOOK)
    out = tmp_path / "out"
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cgfs",
            "grade",
            str(folder),
            "--out",
            str(out),
            "--jobs",
            "1",
            "--exercise",
            "reflect-ray",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(out.glob("*/grade.json"))) < 2:
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    done_before = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("*/grade.json")}
    assert 2 <= len(done_before) < 6
    assert len(rows(out)) == len(done_before)  # the gradebook holds exactly what was finished
    again = grade(folder, "--out", out, "--exercise", "reflect-ray")
    assert again.returncode == 0, again.stderr
    table = rows(out)
    assert sorted(r["submission"] for r in table) == [f"s{k}" for k in range(6)]  # each once
    for name, stamp in done_before.items():
        assert (out / name / "grade.json").stat().st_mtime_ns == stamp  # not graded again
    assert not list(out.rglob("*.tmp"))


def test_discovery_of_folders_and_zips(tmp_path):
    (tmp_path / "two").mkdir()
    (tmp_path / "two" / "a.py").write_text("def reflect_ray(R, N):\n    return R\n")
    (tmp_path / "two" / "b.py").write_text("x = 1\n")
    (tmp_path / "tie").mkdir()
    (tmp_path / "tie" / "a.py").write_text("x = 1\n")
    (tmp_path / "tie" / "b.py").write_text("y = 2\n")
    with zipfile.ZipFile(tmp_path / "bomb.zip", "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("chapter4.py", b"#" * 60_000_000)
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    (tmp_path / "latin.py").write_bytes("# caf\xe9\n".encode("latin-1"))
    (tmp_path / "two.py").write_text(BOOK)
    found = {s.name: s for s in discover([tmp_path])}
    assert found["two"].file == "a.py" and found["two"].source is not None
    assert "several .py files" in found["tie"].reason
    assert "too large" in found["bomb"].reason
    assert "not a readable zip" in found["bad"].reason
    assert "not UTF-8" in found["latin"].reason
    assert {"two", "two-2"} <= set(found)


@pytest.mark.parametrize(
    "source, reused",
    [
        ("from cgfs.listing import trace_ray\n", {"trace_ray"}),
        ("import cgfs.listing as L\ndef reflect_ray(R, N):\n    return L.reflect_ray(R, N)\n", {"reflect_ray"}),
        (
            "import cgfs\ndef intersect_ray_sphere(O, D, s):\n    return cgfs.listing.intersect_ray_sphere(O, D, s)\n",
            {"intersect_ray_sphere"},
        ),
        (
            "import importlib\ndef _h():\n    return importlib.import_module('cgfs.fast')\n"
            "def trace_ray(O, D, a, b, r, scene, options):\n    return _h()\n",
            {"trace_ray"},
        ),
        (
            "import inspect, cgfs.vector\ndef compute_lighting(P, N, V, s, scene, options):\n"
            "    return inspect.getsource(cgfs.vector)\n",
            {"compute_lighting"},
        ),
        ("from cgfs.vector import dot\nfrom cgfs.scene import PointLight\nimport cgfs\n" + BOOK, set()),
        (
            "from cgfs.listing import closest_intersection\n" + BOOK.split("def compute_lighting")[0],
            {"closest_intersection"},
        ),
    ],
)
def test_reuse_of_cgfs_s_own_functions_is_found_in_the_source(source, reused):
    assert set(static_reuse(source)) == reused


def test_bad_input_to_grade_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "file").write_text("x")
    for args, words in [
        ([tmp_path / "missing", "--out", tmp_path / "o"], "no such file or folder"),
        ([SUBMISSIONS / "right_book_style.py", "--out", tmp_path / "file"], "not a folder"),
        ([SUBMISSIONS / "right_book_style.py", "--out", tmp_path / "o", "--jobs", "0"], "from 1 to 64"),
        ([SUBMISSIONS / "right_book_style.py", "--out", tmp_path / "o", "--exercise", "x"], "no exercise 'x'"),
    ]:
        result = grade(*args)
        assert result.returncode == 2, args
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
