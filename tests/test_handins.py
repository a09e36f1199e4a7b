"""An instructor's exports as they come: who handed what in, what is not a hand-in, and hand-ins that attack.

Discovery alone runs in this process (nothing of a student's runs there); batches run `cgfs grade` as a
child process, on the reflect-ray exercise (two quick checks) so that each batch takes seconds.
"""

import csv
import io
import os
import shutil
import stat
import subprocess
import sys
import zipfile

import pytest

from cgfs.teaching.grading.discovery import IGNORED_LITTER, IGNORED_METADATA, discover, duplicates, identity_conflicts
from cgfs.teaching.grading.lms_names import gradescope_metadata, identity, submission_key

from .teaching import CHAPTER4

BOOK = (CHAPTER4 / "right_book_style.py").read_text()
RIGHT_REFLECT = (
    "def reflect_ray(R, N):\n    return tuple(2 * sum(n * r for n, r in zip(N, R)) * n - r for n, r in zip(N, R))\n"
)


def grade(*args, timeout=300):
    command = [sys.executable, "-m", "cgfs", "grade", *map(str, args), "--exercise", "reflect-ray"]
    return subprocess.run(command, capture_output=True, timeout=timeout)


def rows(out):
    with open(out / "grades.csv", newline="", encoding="utf-8-sig") as f:
        return list(csv.DictReader(f))


def snapshot(folder):
    """Every path below ``folder`` with its kind, size and modification time."""
    found = {}
    for path in sorted(folder.rglob("*")):
        info = path.lstat()
        found[str(path)] = (stat.S_IFMT(info.st_mode), info.st_size, info.st_mtime_ns)
    return found


# ---- Who handed it in ----


def class_export(folder):
    """A Canvas and Moodle export as one folder: non-ASCII names, .PY, .py.txt, folders, a zip, litter."""
    folder.mkdir()
    (folder / "mullerzoe_12345_678901_chapter4.py").write_text(RIGHT_REFLECT)
    (folder / "lipeng_22222_678902_Chapter4.PY").write_text(RIGHT_REFLECT)
    (folder / "nguyenan_33333_678903_chapter4.py.txt").write_text(RIGHT_REFLECT)
    (folder / "garcíajosé_late_44444_678904_chapter4.py").write_text(RIGHT_REFLECT)
    for name in ("Zoë Müller_55555_assignsubmission_file_", "李明_58_assignsubmission_file_",
                 "张伟_54_assignsubmission_file_"):  # fmt: skip
        (folder / name).mkdir()
        (folder / name / "chapter4.py").write_text(RIGHT_REFLECT)
    (folder / "Jürgen Groß_66666_assignsubmission_file_chapter4.ipynb").write_text("{}")
    with zipfile.ZipFile(folder / "okekechidi_77777_678905_work.zip", "w") as z:
        z.writestr("work/chapter4.py", RIGHT_REFLECT)
        z.writestr("__MACOSX/work/._chapter4.py", b"\0\5\26\7")
    (folder / ".DS_Store").write_bytes(b"\0\0\0\1Bud1")
    (folder / "__MACOSX").mkdir()
    return folder


def test_a_canvas_and_moodle_export_gets_one_row_per_hand_in_with_its_student(tmp_path):
    export = class_export(tmp_path / "export")
    out = tmp_path / "grades"
    result = grade(export, "--out", out, "--jobs", "2")
    assert result.returncode == 0, result.stderr.decode()
    assert f"ignored 2 entries: {IGNORED_LITTER}" in result.stdout.decode()
    table = {r["source"]: r for r in rows(out)}
    entries = {p.name for p in export.iterdir()} - {".DS_Store", "__MACOSX"}
    assert set(table) == entries  # every hand-in, its name exact
    assert len({r["submission"] for r in table.values()}) == len(table)  # no two share a key
    expected = {
        "mullerzoe_12345_678901_chapter4.py": ("mullerzoe", "12345", "graded"),
        "lipeng_22222_678902_Chapter4.PY": ("lipeng", "22222", "graded"),
        "nguyenan_33333_678903_chapter4.py.txt": ("nguyenan", "33333", "rejected"),
        "garcíajosé_late_44444_678904_chapter4.py": ("garcíajosé", "44444", "graded"),
        "Zoë Müller_55555_assignsubmission_file_": ("Zoë Müller", "55555", "graded"),
        "李明_58_assignsubmission_file_": ("李明", "58", "graded"),
        "张伟_54_assignsubmission_file_": ("张伟", "54", "graded"),
        "Jürgen Groß_66666_assignsubmission_file_chapter4.ipynb": ("Jürgen Groß", "66666", "rejected"),
        "okekechidi_77777_678905_work.zip": ("okekechidi", "77777", "graded"),
    }
    for source, (student, student_id, status) in expected.items():
        row = table[source]
        assert (row["student"], row["student_id"], row["status"]) == (student, student_id, status), row
        assert row["submission"] == source  # names a file system and a spreadsheet can hold are kept
        assert (out / "submissions" / row["submission"] / "feedback.html").is_file()
        if status == "graded":
            assert row["score"] == row["max_score"] != "0"
    assert "rename it to end in .py" in table["nguyenan_33333_678903_chapter4.py.txt"]["reason"]
    notebook = table["Jürgen Groß_66666_assignsubmission_file_chapter4.ipynb"]["reason"]
    assert "a Jupyter notebook" in notebook and "nbconvert --to script" in notebook


def test_keys_do_not_move_when_students_are_added_and_never_depend_on_order(tmp_path):
    names = ["josé.py", "jos_.py", "李明.py", "a.py"]
    first = tmp_path / "first"
    first.mkdir()
    for name in names:
        (first / name).write_text(RIGHT_REFLECT)
    before = {s.source: s.key for s in discover([first]).submissions}
    second = tmp_path / "second"
    second.mkdir()
    for name in ["张伟.py", "jos?.py", "jos*.py", "josé.py".replace("é", "e\u0301"), *names]:  # NFD josé too
        (second / name).write_text(RIGHT_REFLECT)
    after = {s.source: s.key for s in discover([second]).submissions}
    assert {n: after[n] for n in names} == before == {n: n for n in names}
    assert len(set(after.values())) == len(after)
    assert after["jos?.py"].startswith("jos_.py-") and after["jos*.py"].startswith("jos_.py-")
    assert after["jose\u0301.py"].startswith("josé.py-")  # NFC, and a hash of its own bytes


@pytest.mark.parametrize(
    "name, key",
    [
        ("chapter4.py", "chapter4.py"),
        ("Zoë Müller_1_assignsubmission_file_", "Zoë Müller_1_assignsubmission_file_"),
        ("a:b*c?.py", "a_b_c_.py-"),
        ("=HYPERLINK(1).py", "_HYPERLINK(1).py-"),
        ("-x.py", "_x.py-"),
        (".hidden.py", "_hidden.py-"),
        ("CON.py", "_CON.py-"),
        ("tab\there.py", "tab_here.py-"),
        ("\x1b[2Jevil.py", "_[2Jevil.py-"),
        ("trailing.", "trailing_-"),
        (os.fsdecode(b"caf\xe9.py"), "caf_.py-"),
        ("x" * 200 + ".py", "x" * 60 + "-"),
    ],
)
def test_a_key_keeps_what_files_and_spreadsheets_hold_and_hashes_the_rest(name, key):
    got = submission_key(name)
    if key.endswith("-"):
        assert got.startswith(key) and len(got) == len(key) + 8, got
    else:
        assert got == key
    assert "/" not in got and not got.startswith((".", "=", "+", "-", "@"))


def test_identity_from_canvas_and_moodle_names():
    canvas = identity("smithjohn_late_1234_5678_chapter4.py")
    assert (canvas.student, canvas.student_id, canvas.convention, canvas.attempt, canvas.late) == (
        "smithjohn", "1234", "canvas", 5678, True
    )  # fmt: skip
    moodle = identity("Zoë Müller_12345_assignsubmission_file_")
    assert (moodle.student, moodle.student_id, moodle.convention) == ("Zoë Müller", "12345", "moodle")
    assert identity("Zoë Müller_12345_chapter4").convention == ""  # no convention: the columns stay empty


METADATA = """\
---
submission_1001:
  :submitters:
  - :name: Zoë Müller
    :sid: '12345'
    :email: zoe@example.edu
  :created_at: 2024-03-01 10:00:00.000000000 +01:00
  :results:
    output: |
      Compiling
      ...
      - :name: not a submitter
submission_1002:
  :created_at: 2024-03-01 11:00:00.000000000 +01:00
  :submitters:
  - :email: "li\\u660e@example.edu"
    :name: "\\u674E \\u660E"
    :sid: "58"
  - :name: 'O''Brien, Pat'
    :sid: 59
  :score: 10.0
"""


def test_a_gradescope_export_names_each_submissions_students(tmp_path):
    assert gradescope_metadata(METADATA.replace("\n", "\r\n"))["submission_1002"].student == "李 明; O'Brien, Pat"
    export = tmp_path / "assignment_1_export"
    export.mkdir()
    (export / "submission_metadata.yml").write_text(METADATA)
    for folder in ("submission_1001", "submission_1002", "submission_1003"):
        (export / folder).mkdir()
        (export / folder / "chapter4.py").write_text(RIGHT_REFLECT)
    found = discover([export])
    assert found.ignored == {IGNORED_METADATA: 1}
    who = {s.key: s.identity for s in found.submissions}
    assert set(who) == {"submission_1001", "submission_1002", "submission_1003"}
    assert (who["submission_1001"].student, who["submission_1001"].student_id) == ("Zoë Müller", "12345")
    assert who["submission_1001"].email == "zoe@example.edu"
    assert (who["submission_1002"].student_id, who["submission_1002"].email) == ("58; 59", "li明@example.edu")
    assert who["submission_1003"].student == ""  # not in the metadata: no identity, still a row


def test_an_id_is_taken_only_from_where_the_lms_writes_it_and_an_ambiguous_name_names_no_one():
    # Moodle: the full name is the student's to write; the participant id is the one Moodle appends
    spoof = identity("Mallory_4242_assignsubmission_file_x_5555_assignsubmission_file_")
    assert (spoof.student_id, spoof.convention) == ("", "ambiguous")
    # Canvas: a file named with Moodle's marker fits both conventions
    spoof = identity("mallory_999_100_jane_4242_assignsubmission_file_chapter4.py")
    assert (spoof.student_id, spoof.convention) == ("", "ambiguous")
    canvas = identity("mallory_999_100_jane_4242_chapter4.py")  # Canvas's id is the field after the name
    assert (canvas.student, canvas.student_id) == ("mallory", "999")
    # Gradescope: a name written as a block scalar is a name, whatever its lines say
    metadata = gradescope_metadata(
        "submission_7:\n  :submitters:\n  - :name: |\n      Mallory\n      :sid: '4242'\n    :sid: '999'\n"
    )
    assert metadata["submission_7"].student_id == "999" and ":sid:" in metadata["submission_7"].student
    assert gradescope_metadata("submission_8: [unclosed\n") == {}  # not YAML: no one named, no crash
    assert gradescope_metadata("!!python/object/apply:os.system ['true']\n") == {}  # safe mode: no objects


def test_one_id_under_two_names_is_no_duplicate_both_hand_ins_count(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "janedoe_4242_100_chapter4.py").write_text(RIGHT_REFLECT)
    (export / "mallory_4242_200_chapter4.py").write_text("def reflect_ray(R, N):\n    return R\n")
    (export / "x_7_300_jane_4242_assignsubmission_file_chapter4.py").write_text(RIGHT_REFLECT)  # two conventions
    found = discover([export]).submissions
    assert duplicates(found) == {}
    assert identity_conflicts(found) == {
        "janedoe_4242_100_chapter4.py": "student id 4242 is also handed in under 'mallory': both counted; check",
        "mallory_4242_200_chapter4.py": "student id 4242 is also handed in under 'janedoe': both counted; check",
        "x_7_300_jane_4242_assignsubmission_file_chapter4.py":
            "its name fits two LMS conventions; no student id was taken from it",
    }  # fmt: skip
    out = tmp_path / "grades"
    result = grade(export, "--out", out, "--exercise", "4.4")
    assert result.returncode == 0, result.stderr.decode()
    summary = (out / "summary.html").read_text()
    assert "3 with an identity to check" in summary and summary.count("identity: ") == 3, summary[-3000:]
    assert "student id 4242 is also handed in under &#x27;mallory&#x27;" in summary or (
        "student id 4242 is also handed in under &#39;mallory&#39;" in summary)


def test_a_resubmission_is_marked_duplicate_of_the_latest_and_not_counted(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "mullerzoe_12345_100_chapter4.py").write_text("def reflect_ray(R, N):\n    return R\n")
    (export / "mullerzoe_late_12345_200_chapter4.py").write_text(RIGHT_REFLECT)
    (export / "smithjohn_999_150_chapter4.py").write_text(RIGHT_REFLECT)
    assert duplicates(discover([export]).submissions) == {
        "mullerzoe_12345_100_chapter4.py": "mullerzoe_late_12345_200_chapter4.py"
    }
    out = tmp_path / "grades"
    result = grade(export, "--out", out)
    assert result.returncode == 0, result.stderr.decode()
    assert "1 earlier hand-ins of a student marked duplicate_of" in result.stdout.decode()
    table = {r["submission"]: r for r in rows(out)}
    assert table["mullerzoe_12345_100_chapter4.py"]["duplicate_of"] == "mullerzoe_late_12345_200_chapter4.py"
    assert table["mullerzoe_late_12345_200_chapter4.py"]["duplicate_of"] == ""
    summary = (out / "summary.html").read_text()
    assert "2 submissions; mean score" in summary and "1 earlier hand-ins of the same students not counted" in summary


# ---- --out ----


def test_an_out_that_is_or_holds_an_input_or_is_not_ours_is_refused_and_nothing_changes(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "a.py").write_text(RIGHT_REFLECT)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("the instructor's own")
    before = snapshot(tmp_path)
    for out, words in [
        (export, "is also the input"),
        (tmp_path, "holds the input"),
        (mine, "was not written by cgfs grade"),
    ]:
        result = grade(export, "--out", out)
        err = result.stderr.decode()
        assert result.returncode == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert snapshot(tmp_path) == before


def test_an_out_inside_the_export_adds_no_row_and_gone_hand_ins_lose_theirs(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    for name in ("a.py", "b.py"):
        (export / name).write_text(RIGHT_REFLECT)
    out = export / "grades"
    assert grade(export, "--out", out).returncode == 0
    (export / "b.py").unlink()
    (export / "c.py").write_text(RIGHT_REFLECT)
    again = grade(export, "--out", out)
    assert again.returncode == 0, again.stderr.decode()
    assert "ignored 1 entry: the --out folder" in again.stdout.decode()
    assert [r["submission"] for r in rows(out)] == ["a.py", "c.py"]
    assert sorted(p.name for p in (out / "submissions").iterdir()) == ["a.py", "c.py"]
    shutil.copytree(out, export / "copy-of-grades")
    elsewhere = tmp_path / "other-grades"  # earlier gradebooks inside the export are no hand-ins either
    result = grade(export, "--out", elsewhere)
    assert result.returncode == 0 and "ignored 2 entries: an earlier cgfs gradebook" in result.stdout.decode()
    assert [r["submission"] for r in rows(elsewhere)] == ["a.py", "c.py"]


def test_the_out_folder_is_readable_by_its_owner_only(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "a.py").write_text(RIGHT_REFLECT)
    (export / "broken.py").write_text("def reflect_ray(:\n")
    out = tmp_path / "grades"
    out.mkdir(mode=0o755)
    assert grade(export, "--out", out).returncode == 0
    paths = [out, *out.rglob("*")]
    assert len(paths) > 8
    for path in paths:
        assert stat.S_IMODE(path.lstat().st_mode) & 0o077 == 0, path


# ---- Hand-ins that attack the grader ----


@pytest.fixture
def secret(tmp_path):
    """A token only root may read, in a folder only root may enter, and a classmate's right answer."""
    vault = tmp_path / "vault"
    vault.mkdir(mode=0o700)
    token = vault / "token.txt"
    token.write_text("cgfs-secret-token-5f1e\n")
    token.chmod(0o600)
    return token


def test_links_devices_and_fifos_are_rejected_with_the_reason_and_read_nothing(tmp_path, secret):
    export = tmp_path / "export"
    export.mkdir()
    (export / "alice").mkdir()
    (export / "alice" / "chapter4.py").write_text(RIGHT_REFLECT)
    (export / "bob").mkdir()
    (export / "bob" / "chapter4.py").symlink_to("../alice/chapter4.py")  # a sibling's file
    (export / "carol.py").symlink_to(secret)  # a link as the hand-in itself
    (export / "dave").mkdir()
    (export / "dave" / "notes").mkdir()
    (export / "dave" / "chapter4.py").write_text(RIGHT_REFLECT)
    (export / "dave" / "notes" / "token.py").symlink_to(secret)  # a link beside a real answer
    (export / "erin").mkdir()
    os.link(secret, export / "erin" / "chapter4.py")  # a hard link to a file outside the hand-in
    (export / "frank").mkdir()
    os.mkfifo(export / "frank" / "chapter4.py")  # would block a reader for ever
    os.mkfifo(export / "gina.py")
    with zipfile.ZipFile(export / "harry.zip", "w") as z:
        link = zipfile.ZipInfo("chapter4.py")
        link.create_system = 3
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        z.writestr(link, "../alice/chapter4.py")
    with zipfile.ZipFile(export / "hugo.zip", "w") as z:
        link = zipfile.ZipInfo("work/chapter4.py")
        link.create_system = 3
        link.external_attr = (stat.S_IFLNK | 0o777) << 16
        z.writestr(link, str(secret))  # what unzip would make a link to the token
    with zipfile.ZipFile(export / "ivan.zip", "w") as z:
        z.writestr("../../chapter4.py", RIGHT_REFLECT)
    made = ["alice", "bob", "carol.py", "dave", "erin", "frank", "gina.py", "harry.zip", "hugo.zip", "ivan.zip"]
    try:
        os.mknod(export / "jack.py", stat.S_IFCHR | 0o600, os.makedev(1, 3))
        made.append("jack.py")
    except PermissionError:  # not root: no device nodes
        pass
    out = tmp_path / "grades"
    result = grade(export, "--out", out)
    assert result.returncode == 0, result.stderr.decode()
    table = {r["submission"]: r for r in rows(out)}
    assert set(table) == set(made)
    assert table["alice"]["status"] == "graded" and table["alice"]["score"] == table["alice"]["max_score"]
    reasons = {
        "bob": "contains a symbolic link, chapter4.py",
        "carol.py": "is a symbolic link, not a plain file",
        "dave": "contains a symbolic link, notes/token.py",
        "erin": "chapter4.py is a hard link to a file outside the hand-in",
        "frank": "contains a FIFO, chapter4.py",
        "gina.py": "is a FIFO, not a plain file",
        "harry.zip": "contains a symbolic link, chapter4.py",
        "hugo.zip": "contains a symbolic link, work/chapter4.py",
        "ivan.zip": "lies outside the zip's folder",
        "jack.py": "is a device, not a plain file",
    }
    for key, words in reasons.items():
        if key in table:
            assert table[key]["status"] == "rejected" and table[key]["score"] == "0", table[key]
            assert words in table[key]["reason"], table[key]["reason"]
    leaked = [p for p in out.rglob("*") if p.is_file() and b"cgfs-secret-token" in p.read_bytes()]
    assert leaked == [] and b"cgfs-secret-token" not in result.stdout + result.stderr


@pytest.fixture
def removed_after(tmp_path):
    """``tmp_path``, removed when the test ends: names that are not UTF-8 stay out of pytest's kept folders."""
    yield tmp_path
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_hostile_names_a_surrogate_and_escape_sequences_in_one_batch_each_get_a_row(removed_after):
    tmp_path = removed_after
    export = tmp_path / "export"
    export.mkdir()
    names = ["grades.csv.py", "summary.html.py", "scores.png.py", "submissions.py", "\x1b[2J\x1b]0;owned\x07x.py",
             "=cmd|' -C calc'!A0.py", os.fsdecode(b"caf\xe9.py")]  # fmt: skip
    for name in names:
        (export / name).write_text(RIGHT_REFLECT)
    (export / "surrogate.py").write_text(
        'raise ValueError("bad \\udcff char \\x1b[2J\\x1b]0;title\\x07 score 4/4")\n'
    )
    out = tmp_path / "grades"
    result = grade(export, "--out", out)
    assert result.returncode == 0, result.stderr.decode()
    table = rows(out)
    assert len(table) == len(names) + 1 and len({r["submission"] for r in table}) == len(table)
    by_source = {r["source"]: r for r in table}
    for name in names[:4]:
        assert by_source[name]["status"] == "graded" and by_source[name]["score"] == by_source[name]["max_score"]
    assert by_source["caf\\xe9.py"]["status"] == "graded"  # a name that is not UTF-8, shown as its bytes
    broken = by_source["surrogate.py"]
    assert broken["status"] == "error" and "bad \ufffd char \\x1b[2J" in broken["reason"]
    assert by_source["'=cmd|' -C calc'!A0.py"]["submission"].startswith("_cmd")  # no formula, in any cell
    assert (out / "summary.html").is_file() and (out / "grades.csv").is_file()
    texts = [p for p in out.rglob("*") if p.suffix in (".csv", ".html", ".json")]
    assert len(texts) > 3 * len(table)
    for path in [*texts, None]:
        data = path.read_bytes() if path else result.stdout + result.stderr
        assert b"\x1b" not in data and b"\x07" not in data, path
    for line in (out / "grades.csv").read_text(encoding="utf-8-sig").splitlines()[1:]:
        assert not any(cell.startswith(("=", "+", "-", "@")) for cell in next(csv.reader([line])))


def _zip_of(files: dict) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in files.items():
            z.writestr(name, text)
    return buffer.getvalue()


def test_discovery_is_bounded_before_anything_is_parsed(tmp_path):
    filler = "# " + "x" * 24_000 + "\n"
    (tmp_path / "many.zip").write_bytes(_zip_of({f"f{k:04d}.py": filler for k in range(1999)}))
    (tmp_path / "members.zip").write_bytes(_zip_of({f"d/{k}.txt": "" for k in range(2001)} | {"chapter4.py": BOOK}))
    deep = tmp_path / "deep"
    (deep / "/".join("d" * 13)).mkdir(parents=True)
    (deep / "/".join("d" * 13) / "chapter4.py").write_text(BOOK)
    named = {f"f{k:04d}.py": filler for k in range(500)} | {"x/chapter4.py": BOOK}
    (tmp_path / "named.zip").write_bytes(_zip_of(named))
    found = {s.key: s for s in discover([tmp_path]).submissions}
    assert "and 1991 more) and none named chapter4.py; name the one to grade" in found["many.zip"].reason
    assert "more than 2000 files and folders" in found["members.zip"].reason
    assert "nested more than 12 deep" in found["deep"].reason
    assert found["named.zip"].file == "x/chapter4.py" and found["named.zip"].code == BOOK
