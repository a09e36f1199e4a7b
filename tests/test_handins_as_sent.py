"""Every hand-in graded as sent: a zip inside a student's folder, the LMS's own export zip as the input, and a
hand-in's other modules imported by the graded file (served from the hand-in only, never from outside it)."""

import csv
import io
import zipfile

import pytest

from .test_grade import BOOK, grade

pytestmark = pytest.mark.xdist_group("handins-as-sent")

MYVEC = """
def d(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def s(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def m(k, v):
    return (k * v[0], k * v[1], k * v[2])
"""
USES_MYVEC = "from myvec import d, m, s\n\n\ndef reflect_ray(R, N):\n    return s(m(2 * d(N, R), N), R)\n"


def _zip(path, members: dict):
    with zipfile.ZipFile(path, "w") as archive:
        for name, text in members.items():
            archive.writestr(name, text)


def _rows(out):
    return {r["submission"]: r for r in csv.DictReader(io.StringIO((out / "grades.csv").read_text("utf-8-sig")))}


def test_a_zip_in_a_student_s_folder_and_a_module_beside_the_graded_file_are_graded_as_sent(tmp_path):
    export = tmp_path / "export"
    zipped = export / "Zoë Müller_4410001_assignsubmission_file_"
    zipped.mkdir(parents=True)
    _zip(zipped / "chapter4.zip", {"chapter4/chapter4.py": BOOK})
    helper = export / "Olga Ivanova_4410002_assignsubmission_file_"
    helper.mkdir()
    (helper / "chapter4.py").write_text(USES_MYVEC)
    (helper / "myvec.py").write_text(MYVEC)
    (helper / "notes.py").write_text("raise SystemExit('never imported, never run')\n")
    done = grade(export, "--out", tmp_path / "out", "--exercise", "reflect-ray")
    assert done.returncode == 0, done.stderr
    rows = _rows(tmp_path / "out")
    assert {k: (r["status"], r["score"]) for k, r in rows.items()} == {
        "Zoë Müller_4410001_assignsubmission_file_": ("graded", "4"),
        "Olga Ivanova_4410002_assignsubmission_file_": ("graded", "4"),
    }


def test_a_module_is_served_only_from_the_hand_in_and_never_in_place_of_the_standard_library(tmp_path):
    export = tmp_path / "export"
    (export / "ann").mkdir(parents=True)
    (export / "secret.py").write_text("ANSWER = 42\n")  # another hand-in of the export: not Ann's
    (export / "ann" / "chapter4.py").write_text("import secret\n" + BOOK)
    (export / "bob").mkdir()
    (export / "bob" / "chapter4.py").write_text("import math\nassert math.pi > 3\n" + BOOK)
    (export / "bob" / "math.py").write_text("pi = 0\n")  # would fail Bob's own assert if it replaced math
    done = grade(export, "--out", tmp_path / "out", "--exercise", "reflect-ray")
    assert done.returncode == 0, done.stderr
    rows = _rows(tmp_path / "out")
    assert rows["ann"]["status"] == "error" and "No module named 'secret'" in rows["ann"]["reason"]
    assert (rows["bob"]["status"], rows["bob"]["score"]) == ("graded", "4")


def test_the_lms_s_export_zip_as_the_input_gives_a_row_per_student(tmp_path):
    _zip(tmp_path / "submissions.zip", {
        "mullerzoe_12345_678901_chapter4.py": BOOK,
        "ivanovaolga_101012_9001012_chapter4.py": USES_MYVEC,  # its myvec is not beside it: it does not load
        "doejane_777_700002_chapter4.ipynb": "{}",
        "smithjo_555_700003_chapter4.zip": _zip_bytes({"chapter4.py": USES_MYVEC, "myvec.py": MYVEC}),
    })  # fmt: skip
    done = grade(tmp_path / "submissions.zip", "--out", tmp_path / "out", "--exercise", "reflect-ray")
    assert done.returncode == 0, done.stderr
    rows = _rows(tmp_path / "out")
    assert {k: (r["student_id"], r["status"]) for k, r in rows.items()} == {
        "mullerzoe_12345_678901_chapter4.py": ("12345", "graded"),
        "ivanovaolga_101012_9001012_chapter4.py": ("101012", "error"),
        "doejane_777_700002_chapter4.ipynb": ("777", "rejected"),
        "smithjo_555_700003_chapter4.zip": ("555", "graded"),
    }
    assert rows["smithjo_555_700003_chapter4.zip"]["score"] == "4"


def _zip_bytes(members: dict) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, text in members.items():
            archive.writestr(name, text)
    return buffer.getvalue()


def test_a_zip_in_a_zip_in_a_folder_and_an_unchoosable_file_say_what_was_found(tmp_path):
    export = tmp_path / "export"
    (export / "deep").mkdir(parents=True)
    (export / "deep" / "outer.zip").write_bytes(_zip_bytes({"inner.zip": _zip_bytes({"chapter4.py": BOOK})}))
    (export / "many").mkdir()
    for name in ("a.py", "b.py"):
        (export / "many" / name).write_text("x = 1\n")
    done = grade(export, "--out", tmp_path / "out", "--exercise", "reflect-ray")
    assert done.returncode == 0, done.stderr
    rows = _rows(tmp_path / "out")
    assert rows["deep"]["status"] == "rejected" and "no .py file in it (it holds inner.zip)" in rows["deep"]["reason"]
    assert rows["many"]["status"] == "rejected"
    assert "2 .py files (a.py, b.py) and none named chapter4.py" in rows["many"]["reason"]
    assert "name the one to grade chapter4.py" in rows["many"]["reason"]


def test_cgfs_check_serves_the_modules_beside_the_file_that_it_imports(tmp_path):
    import subprocess
    import sys

    (tmp_path / "chapter4.py").write_text(USES_MYVEC)
    (tmp_path / "myvec.py").write_text(MYVEC)
    done = subprocess.run([sys.executable, "-m", "cgfs", "check", "chapter4.py", "--exercise", "reflect-ray"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    assert "score 4/4" in done.stdout
    traced = subprocess.run([sys.executable, "-m", "cgfs", "trace", "official-reflections-demo", "--pixel", "30,30",
                             "--size", "64x64", "--recursion-depth", "1", "--submission", "chapter4.py"],
                            cwd=tmp_path, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert traced.returncode == 0 and "your functions follow the reference" in traced.stdout, traced.stdout


def test_an_export_zip_of_a_large_class_is_read_with_a_class_s_bounds(tmp_path):
    from cgfs.teaching.grading.discovery import discover

    _zip(tmp_path / "class.zip", {f"student{k}_{1000 + k}_{5000 + k}_chapter4.py": "x = 1\n" for k in range(2500)})
    found = discover([tmp_path / "class.zip"]).submissions
    assert len(found) == 2500  # a hand-in may hold 2,000 files; a class's export more
    assert {s.identity.convention for s in found} == {"canvas"} and all(s.code == "x = 1\n" for s in found)


def test_a_zip_made_without_the_utf8_flag_keeps_its_accented_names(tmp_path):
    """Info-ZIP and macOS write UTF-8 names without the flag that says so; Python would read them as cp437."""
    from cgfs.teaching.grading.discovery import discover

    placeholder = "Zoxx Mxxller_4410001_assignsubmission_file_"  # the same length in bytes as the real name
    real = "Zoë Müller_4410001_assignsubmission_file_"
    assert len(placeholder.encode()) == len(real.encode())
    data = _zip_bytes({f"{placeholder}/chapter4.py": BOOK, "Olga Ivanova_4410002_assignsubmission_file_/c.py": BOOK})
    assert data.count(placeholder.encode()) == 2  # its local header and its central directory entry
    (tmp_path / "export.zip").write_bytes(data.replace(placeholder.encode(), real.encode()))
    keys = sorted(s.key for s in discover([tmp_path / "export.zip"]).submissions)
    assert keys == ["Olga Ivanova_4410002_assignsubmission_file_", real]
