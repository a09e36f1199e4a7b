"""Grades back into the LMS from its own files: a Canvas and a Moodle week, from export to import, no hand work.

The sheets are shaped as the LMSs export them: Canvas's gradebook with its byte-order mark, quoted names, a
"Points Possible" row and several assignments; Moodle's grading worksheet without a mark, with comma decimals.
"""

import csv
import io
import zipfile

import pytest

from .test_grade import BOOK, grade

pytestmark = pytest.mark.xdist_group("lms-round-trip")

WRONG = BOOK.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")  # rr-missing-two: 0 of 4

CANVAS_GRADEBOOK = (
    "\ufeffStudent,ID,SIS User ID,SIS Login ID,Section,Chapter 3 (4321),Chapter 4 (4322),Current Score\r\n"
    "    Points Possible,,,,,20.00,10.00,(read only)\r\n"
    '"Müller, Zoë",12345,s001,zmuller,"CS 101, A",18.00,,\r\n'
    '"Ivanova, Olga",101012,s002,oivanova,"CS 101, A",20.00,,\r\n'
    '"Smith, Jo",555,s003,jsmith,"CS 101, B",,,\r\n'
    '"Doe, Jane",777,s004,jdoe,"CS 101, B",,,\r\n'
    '"Nobody, Ann",888,s005,anobody,"CS 101, B",,,\r\n'
    '"Student, Test",999,,,"CS 101, A",,,\r\n'
)


def _canvas_export(folder):
    folder.mkdir()
    (folder / "mullerzoe_12345_678800_chapter4.py").write_text(WRONG)  # an earlier attempt: superseded
    (folder / "mullerzoe_12345_678901_chapter4.py").write_text(BOOK)
    (folder / "ivanovaolga_101012_9001012_chapter4.py").write_text(WRONG)
    (folder / "smithjo_late_555_700001_chapter4.py").write_text(BOOK)
    (folder / "doejane_777_700002_chapter4.ipynb").write_text("{}")  # rejected: a notebook
    return folder


def _read(path, encoding="utf-8-sig"):
    return list(csv.reader(io.StringIO(path.read_text(encoding=encoding), newline="")))


def test_a_canvas_week_goes_from_export_to_import_with_no_hand_work(tmp_path):
    export = _canvas_export(tmp_path / "export")
    (tmp_path / "gradebook.csv").write_bytes(CANVAS_GRADEBOOK.encode())
    out = tmp_path / "out"
    run = grade(export, "--out", out, "--exercise", "reflect-ray", "--canvas-gradebook", tmp_path / "gradebook.csv",
                "--assignment", "chapter 4")  # fmt: skip
    assert run.returncode == 0, run.stderr
    raw = (out / "canvas-import.csv").read_bytes()
    assert raw.startswith(b"\xef\xbb\xbf") and b"\r\n" in raw  # written back as exported: its mark, its line ends
    assert _read(out / "canvas-import.csv") == [
        ["Student", "ID", "SIS User ID", "SIS Login ID", "Section", "Chapter 4 (4322)"],
        ["    Points Possible", "", "", "", "", "10.00"],
        ["Müller, Zoë", "12345", "s001", "zmuller", "CS 101, A", "10.00"],  # the latest attempt counts
        ["Ivanova, Olga", "101012", "s002", "oivanova", "CS 101, A", "0.00"],
        ["Smith, Jo", "555", "s003", "jsmith", "CS 101, B", "10.00"],
        ["Doe, Jane", "777", "s004", "jdoe", "CS 101, B", ""],  # rejected: Canvas changes nothing
        ["Nobody, Ann", "888", "s005", "anobody", "CS 101, B", ""],  # handed nothing in
        ["Student, Test", "999", "", "", "CS 101, A", ""],
    ]
    line = next(x for x in run.stdout.splitlines() if "canvas-import.csv" in x)
    assert "3 grades; 1 left empty (rejected); 2 with no hand-in" in line and "'Chapter 4 (4322)'" in line
    # grades.csv says who was late, and opens in Excel with its accents
    table = {r["submission"]: r for r in csv.DictReader(io.StringIO((out / "grades.csv").read_text("utf-8-sig")))}
    assert table["smithjo_late_555_700001_chapter4.py"]["late"] == "late"
    assert table["mullerzoe_12345_678901_chapter4.py"]["late"] == ""
    assert (out / "grades.csv").read_bytes().startswith(b"\xef\xbb\xbf")


def test_a_gradebook_with_several_assignments_needs_one_chosen_and_a_bad_sheet_is_one_line(tmp_path):
    export = _canvas_export(tmp_path / "export")
    (tmp_path / "gradebook.csv").write_bytes(CANVAS_GRADEBOOK.encode())
    unchosen = grade(export, "--out", tmp_path / "out", "--canvas-gradebook", tmp_path / "gradebook.csv")
    assert unchosen.returncode == 2 and not (tmp_path / "out").exists()
    (line,) = unchosen.stderr.strip().splitlines()
    assert "2 assignments; choose one with --assignment NAME: 'Chapter 3 (4321)'; 'Chapter 4 (4322)'" in line
    (tmp_path / "latin1.csv").write_bytes("Student,ID\nM\xfcller,1\n".encode("latin-1"))
    (tmp_path / "no_points.csv").write_text("Student,ID,Section,Chapter 4 (4322)\nA,1,x,\n")
    for sheet, words in (("latin1.csv", "not UTF-8 text"), ("no_points.csv", "no Points Possible row"),
                         ("missing.csv", "cannot be read")):  # fmt: skip
        bad = grade(export, "--out", tmp_path / "out", "--canvas-gradebook", tmp_path / sheet)
        assert bad.returncode == 2 and words in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()  # checked before any grading


MOODLE_WORKSHEET = (
    "Identifier,Full name,Email address,Status,Grade,Maximum Grade,Grade can be changed,"
    "Last modified (submission),Last modified (grade),Feedback comments\n"
    'Participant 4410001,Zoë Müller,zoe@example.edu,"Submitted for grading",,"100,00",Yes,'
    '"Monday, 2 December 2026",-,\n'
    "Participant 4410002,Olga Ivanova,olga@example.edu,Submitted for grading,,\"100,00\",Yes,-,-,\n"
    "Participant 4410003,Ann Nobody,ann@example.edu,No submission,,\"100,00\",Yes,-,-,old words\n"
)


def test_a_moodle_week_fills_its_worksheet_and_zips_the_feedback_moodle_s_way(tmp_path):
    export = tmp_path / "export"
    for name, text in (("Zoë Müller_4410001_assignsubmission_file_", BOOK),
                       ("Olga Ivanova_4410002_assignsubmission_file_", WRONG)):  # fmt: skip
        (export / name).mkdir(parents=True)
        (export / name / "chapter4.py").write_text(text)
    (tmp_path / "worksheet.csv").write_text(MOODLE_WORKSHEET)
    out = tmp_path / "out"
    run = grade(export, "--out", out, "--exercise", "reflect-ray", "--moodle-worksheet", tmp_path / "worksheet.csv")
    assert run.returncode == 0, run.stderr
    raw = (out / "moodle-worksheet.csv").read_bytes()
    assert not raw.startswith(b"\xef\xbb\xbf")
    rows = _read(out / "moodle-worksheet.csv", "utf-8")
    exported = _read(tmp_path / "worksheet.csv", "utf-8")
    assert rows[0] == exported[0]
    grade_at, comments_at = rows[0].index("Grade"), rows[0].index("Feedback comments")
    assert [r[grade_at] for r in rows[1:]] == ["100,00", "0,00", ""]
    for row, before in zip(rows[1:], exported[1:]):  # every other cell as exported
        assert [c for k, c in enumerate(row) if k not in (grade_at, comments_at)] == \
            [c for k, c in enumerate(before) if k not in (grade_at, comments_at)]  # fmt: skip
    assert rows[1][comments_at].startswith("cgfs, chapter 4: score 4 of 4.")
    assert "Mistakes your answers match: rr-missing-two." in rows[2][comments_at]
    assert rows[3][comments_at] == "old words"  # no hand-in: the row as exported
    with zipfile.ZipFile(out / "moodle-feedback.zip") as archive:
        names = sorted(archive.namelist())
        assert names == ["Olga Ivanova_4410002_assignfeedback_file_/feedback.html",
                         "Zoë Müller_4410001_assignfeedback_file_/feedback.html"]  # fmt: skip
        page = archive.read(names[1]).decode()
    assert "Zoë Müller" in page and 'src="images/' not in page and "data:image/png;base64," in page
