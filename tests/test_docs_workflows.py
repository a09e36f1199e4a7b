"""The docs' long commands, run as a reader runs them: each doc's shell lines in order, in a folder of its own.

``test_docs_commands.py`` parses every ``cgfs`` line and runs the quick ones; here every line of
a doc's shell blocks that names something a reader has (a shipped scene, the starter it wrote a
line before, a folder of hand-ins) is run for real: the renders, ``exercise start`` then ``check``
and ``trace`` of what it wrote, the grading batches and the autograder builds.  The placeholders a
doc writes (``SCENE``, ``X,Y``) get a value of their kind, and a doc's hand-in folders
(``submissions/``, ``export/``, ``week2/``) are made from the corpora of hand-written files first.
Each command must end as the doc says it does: 0, or 1 for a check of the untouched starter, whose
functions are not written yet; never a traceback.
"""

import os
import shutil
import subprocess
import sys

import pytest

from .paths import ROOT
from .teaching import SUBMISSIONS
from .test_docs_commands import COMMANDS

pytestmark = pytest.mark.slow

#: A value of its kind for each placeholder the docs write.
PLACEHOLDERS = {"SCENE": "chapters/04-shadows-and-reflections/scenes/official-shadows-demo.toml", "X,Y": "8,8"}
#: Hand-in folders the docs grade, and the chapter corpus each is made from (a right answer and a wrong one).
HAND_INS = {"submissions": 4, "export": 4, "week2": 2}
#: The LMS sheets the docs give cgfs grade, as the LMSs export them (tests/test_lms_round_trip.py has fuller ones).
SHEETS = {
    "gradebook.csv": "\ufeffStudent,ID,SIS User ID,SIS Login ID,Section,Chapter 4 (4322)\r\n"
    "    Points Possible,,,,,10.00\r\n\"Doe, Jane\",777,s004,jdoe,A,\r\n",
    "worksheet.csv": "Identifier,Full name,Email address,Status,Grade,Maximum Grade,Feedback comments\n"
    "Participant 4410001,Jane Doe,jane@example.edu,Submitted for grading,,100.00,\n",
}
#: A flag of cgfs grade -> the file of --out it writes.
SHEETS_WRITTEN = {"--canvas-gradebook": "canvas-import.csv", "--moodle-worksheet": "moodle-worksheet.csv"}


def _doc_lines(doc: str) -> list[list[str]]:
    """The cgfs command lines of ``doc`` (a path relative to the checkout), as parsed, in order."""
    return [args for where, args in COMMANDS if where.split(": ", 1)[0] == doc]


def _runnable(args: list[str]) -> list[str] | None:
    """``args`` with its placeholders filled, or None where the line is a usage summary (``[-o OUT.png]``)."""
    filled = [PLACEHOLDERS.get(word, word) for word in args]
    if any(word.isupper() and len(word) > 1 for word in filled if not word.startswith("-")):
        return None  # a placeholder with no single value (OUT.png, FILE): the line shows syntax, not a run
    return filled


def _hand_ins(where, name: str, chapter: int) -> None:
    folder = where / name
    corpus = SUBMISSIONS / f"chapter{chapter}"
    starter = f"chapter{chapter}.py"
    for k, source in enumerate(sorted(corpus.glob("right_*.py"))[:1]):
        (folder / f"student{k}").mkdir(parents=True)
        shutil.copy(source, folder / f"student{k}" / starter)
    wrong = sorted(corpus.glob("wrong_*.py"))[0]
    (folder / "student9").mkdir()
    right = sorted(corpus.glob("right_*.py"))[0].read_text()
    (folder / "student9" / starter).write_text(right + "\n\n" + wrong.read_text())


def _run(args: list[str], cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "CGFS_CACHE_DIR": str(cwd / ".cache")}
    return subprocess.run([sys.executable, "-m", "cgfs", *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)  # fmt: skip


def _expected_code(args: list[str], cwd) -> int:
    """What the doc says a line ends with: a check of the untouched starter fails (1), anything else succeeds."""
    if args[0] == "check":
        submitted = (cwd / args[1]).read_text()
        if "raise NotImplementedError" in submitted:
            return 1
    return 0


def _wrote_what_it_says(args: list[str], cwd) -> None:
    """The files a line names as its output are there: a render's PNG, a batch's gradebook, an autograder zip."""
    if "-o" in args:
        assert (cwd / args[args.index("-o") + 1]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", args
    if args[0] == "grade":
        rows = (cwd / args[args.index("--out") + 1] / "grades.csv").read_text(encoding="utf-8-sig").splitlines()
        assert len(rows) == 1 + len(list((cwd / args[1]).iterdir())), args  # a header, and a row per student
        for flag, written in SHEETS_WRITTEN.items():
            if flag in args:
                assert (cwd / args[args.index("--out") + 1] / written).is_file(), args
    if args[:2] == ["autograder", "build"]:
        assert (cwd / args[2]).stat().st_size > 0, args


DOCS = ["README.md", "docs/teaching.md", "docs/grading.md",
        *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "chapters").glob("*/exercises/README.md"))]  # fmt: skip


@pytest.mark.parametrize("doc", DOCS)
def test_every_command_a_doc_shows_runs_as_written_in_order(doc, tmp_path):
    (tmp_path / "chapters").symlink_to(ROOT / "chapters")  # the shipped scenes, at the paths the README gives
    for name, chapter in HAND_INS.items():
        _hand_ins(tmp_path, name, chapter)
    for name, text in SHEETS.items():
        (tmp_path / name).write_bytes(text.encode())
    if "/exercises/" in doc:  # an exercise README is read beside the starter that `cgfs exercise start` wrote
        chapter = doc.split("/")[1]
        done = _run(["exercise", "start", "--chapter", chapter, "."], tmp_path)
        assert done.returncode == 0, done.stderr
    ran = 0
    for args in _doc_lines(doc):
        filled = _runnable(args)
        if filled is None or filled[0] in ("--help", "studio"):  # cgfs studio serves until stopped: test_studio.py
            continue
        done = _run(filled, tmp_path)
        assert "Traceback" not in done.stderr, (doc, filled, done.stderr)
        assert done.returncode == _expected_code(filled, tmp_path), (doc, filled, done.stdout[-2000:], done.stderr)
        _wrote_what_it_says(filled, tmp_path)
        ran += 1
    assert ran >= 2, f"{doc}: only {ran} of its commands could be run as written"
