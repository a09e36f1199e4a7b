"""Regrading into an existing gradebook: one hand-in with --only, other inputs refused, limits remembered and a
change of limit regrading only the rows it can change."""

import json

import pytest

from .test_grade import BOOK, grade, pin_records, rows

pytestmark = pytest.mark.xdist_group("regrade")

#: A reflect_ray that never returns: its hand-in runs out of CPU time.
LOOPS = BOOK + "\n\ndef reflect_ray(R, N):\n    while True:\n        pass\n"
WRONG = BOOK.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")


def _export(tmp_path, sources):
    folder = tmp_path / "export"
    folder.mkdir()
    for name, text in sources.items():
        (folder / name).write_text(text)
    return folder


def test_one_student_is_regraded_with_only_and_every_other_row_and_folder_is_kept(tmp_path):
    folder = _export(tmp_path, {"ann.py": BOOK, "bob.py": BOOK, "cy.py": BOOK})
    out = tmp_path / "out"
    assert grade(folder, "--out", out, "--exercise", "reflect-ray").returncode == 0
    kept = pin_records(out, ["ann.py", "bob.py", "cy.py"], tmp_path / "before")
    (folder / "ann.py").write_text(WRONG)  # changed, but not named: kept as it was
    (folder / "bob.py").write_text(WRONG)
    again = grade(folder, "--out", out, "--exercise", "reflect-ray", "--only", "BOB.PY")
    assert again.returncode == 0, again.stderr
    assert "1 graded now, 2 kept" in again.stdout
    assert kept("ann.py") and kept("cy.py") and not kept("bob.py")
    table = {r["submission"]: r for r in rows(out)}
    assert sorted(table) == ["ann.py", "bob.py", "cy.py"]
    scores = (table["ann.py"]["score"], table["bob.py"]["mistakes"], table["cy.py"]["score"])
    assert scores == ("4", "rr-missing-two", "4")
    assert sorted(p.name for p in (out / "submissions").iterdir()) == ["ann.py", "bob.py", "cy.py"]


def test_one_file_of_the_export_or_another_export_is_refused_and_nothing_changes(tmp_path):
    folder = _export(tmp_path, {"ann.py": BOOK, "bob.py": BOOK})
    out = tmp_path / "out"
    assert grade(folder, "--out", out, "--exercise", "reflect-ray").returncode == 0
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    other = tmp_path / "other"
    other.mkdir()
    (other / "dee.py").write_text(BOOK)
    for given in (folder / "bob.py", other):
        refused = grade(given, "--out", out, "--exercise", "reflect-ray")
        assert refused.returncode == 2 and refused.stdout == ""
        (line,) = refused.stderr.strip().splitlines()
        assert "--only NAME" in line and "would drop its other rows" in line
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    unknown = grade(folder, "--out", out, "--exercise", "reflect-ray", "--only", "zed")
    assert unknown.returncode == 2 and "--only zed: no hand-in" in unknown.stderr


def test_limits_are_remembered_and_a_longer_timeout_regrades_only_the_rows_that_ran_out_of_time(tmp_path):
    folder = _export(tmp_path, {"ann.py": BOOK, "loops.py": LOOPS})
    out = tmp_path / "out"
    first = grade(folder, "--out", out, "--exercise", "reflect-ray", "--timeout", "1")
    assert first.returncode == 0, first.stderr
    assert {r["submission"]: r["status"] for r in rows(out)} == {"ann.py": "graded", "loops.py": "timeout"}
    # the function that ran out of time says so where its points are, not only the row's status
    record = json.loads((out / "submissions" / "loops.py" / "grade.json").read_text())
    assert record["troubles"] == {"reflect_ray": "timeout"}
    assert "ran out of time" in (out / "submissions" / "loops.py" / "feedback.html").read_text()
    assert "ran out of time" not in (out / "submissions" / "ann.py" / "feedback.html").read_text()
    setup = json.loads((out / ".cgfs-grade").read_text())["setup"]
    assert (setup["timeout"], setup["memory"]) == (1.0, 768)
    same = grade(folder, "--out", out, "--exercise", "reflect-ray")  # no flags: the gradebook's limits
    assert same.returncode == 0 and "0 graded now, 2 kept" in same.stdout
    longer = grade(folder, "--out", out, "--exercise", "reflect-ray", "--timeout", "1.5")
    assert longer.returncode == 0, longer.stderr
    assert "--timeout 1 s -> 1.5 s: the rows that ran out of time are graded again" in longer.stdout
    assert "1 graded now, 1 kept" in longer.stdout
    shorter = grade(folder, "--out", out, "--exercise", "reflect-ray", "--timeout", "1")
    assert "every row is graded again" in shorter.stdout and "2 graded now, 0 kept" in shorter.stdout
