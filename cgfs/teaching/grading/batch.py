"""Batch grading: many submissions, one checker, a gradebook that survives being killed.

:func:`grade_batch` runs the exercises' checks (:mod:`cgfs.teaching.checking.checker`)
on every submission, ``jobs`` at a time, each in its own sandboxed child.
The ``--out`` folder ``DIR`` holds:

- ``DIR/.cgfs-grade``, the marker that says ``cgfs grade`` wrote the folder
  (a non-empty folder without it is never written into);
- ``DIR/grades.csv``, rewritten from the records after every submission;
- ``DIR/summary.html`` and its plots, at the end (also after Ctrl-C);
- ``DIR/submissions/<key>/``, one folder per submission, where no hand-in's
  name can reach the grader's own files: ``results.json`` (Gradescope's
  format), ``feedback.html`` and its images, then ``grade.json`` (the record
  the gradebook is made from) last.

Every file is written atomically, readable by the grader's user only (folders
0700, files 0600), so no sandboxed child, which runs as another uid, can read
the gradebook or another student's results.

Resuming: a record holds the SHA-256 of the graded source (and the modules it
imports) together with the grading setup (cgfs's version, the material, the
exercises).  A batch started again with the same ``--out`` keeps every record
whose hash still matches, but never one of status ``grader-error`` (a fault of
the grading machine, not of the submission), and grades only what is missing,
changed or lost; since the gradebook is made from the records, no row is ever
written twice.  Rows and folders of hand-ins that are no longer given are
removed.  The limits live in the folder's marker (:mod:`.out_folder`): a
change of limit regrades the rows it can change (``redo``), and ``only``
regrades named hand-ins and keeps the rest as they are.

Stopping: when ``stop`` is set (the command sets it on Ctrl-C, together with
:func:`cgfs.teaching.isolation.sandbox.interrupt`), no further submission starts, the
ones running end without a record, and the gradebook and summary of what is
done are written.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

from ... import __version__
from ...files import write_atomically
from ...safetext import csv_cell, visible
from ..checking.checker import Checker, CheckReport
from ..checking.report_views import dumps, write_images
from ..isolation import sandbox
from ..isolation.sandbox import Limits
from ..material.chapter import Chapter, Exercise
from ..material.student_file import SOURCE_NAME
from .discovery import Submission, duplicates, identity_conflicts
from .lms_names import handed_in_name
from .out_folder import EVERY_ROW, SUBMISSIONS, Setup, check_out_folder, prepare_out_folder, private_files, remove_stale
from .pages import HELP_BELOW

#: The gradebook's status values.  ``grader-error``: the grader could not run some checks (a kill it did
#: not send, a failed set-up, a machine too busy) after trying again; the row's points are not counted,
#: its score cell is empty, and the next run of the same command grades it again.
STATUSES = ("graded", "error", "timeout", "memory", "rejected", "grader-error")
#: The status whose rows a resumed batch never keeps.
GRADER_ERROR = "grader-error"
RECORD = "grade.json"
#: A submission's step-through page (``cgfs grade --step-through``), beside its feedback.
STEP_THROUGH = "step-through.html"
#: The gradebook file, and the byte-order mark it starts with: Excel then reads it as UTF-8 (``müllerzoë``, not
#: ``mÃ¼llerzoÃ«``); Python's ``utf-8-sig``, LibreOffice and the LMSs read it either way.
GRADEBOOK = "grades.csv"
CSV_BOM = "\ufeff"
#: The identity columns of grades.csv, before the scores.
IDENTITY = ("submission", "source", "student", "student_id", "email")


@dataclass
class Record:
    """One submission's line in the gradebook, plus what is needed to resume."""

    submission: str  #: the key: the row's and its folder's name
    digest: str  #: SHA-256 of the graded source and the setup: unchanged means nothing to regrade
    status: str
    score: float
    max_score: float
    points: dict = field(default_factory=dict)  #: function -> points earned
    mistakes: list = field(default_factory=list)
    seconds: float = 0.0
    sandbox: str = ""
    confinement: str = ""  #: the mechanisms that held its children (uid lease, cgroup, rlimits, namespaces)
    source: str = ""  #: the hand-in's name on disk
    student: str = ""
    student_id: str = ""
    email: str = ""
    convention: str = ""  #: the export's: canvas, moodle, gradescope (whose ids student_id holds), or ""
    late: bool = False  #: the export marks it late (Canvas)
    origin: str = ""
    file: str = ""  #: the file graded inside a folder or zip
    reason: str = ""  #: why it is rejected, did not load, or was stopped
    troubles: dict = field(default_factory=dict)  #: function -> timeout, memory or crash, where some task had it

    @classmethod
    def read(cls, path: Path) -> Record | None:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            return cls(**{k: data[k] for k in cls.__dataclass_fields__ if k in data})
        except (OSError, ValueError, TypeError, KeyError):
            return None

    def identified(self, s: Submission) -> Record:
        """This record with the identity ``s`` has now (an export's metadata may have changed)."""
        who = s.identity
        return replace(self, source=s.source, student=who.student, student_id=who.student_id, email=who.email,
                       convention=who.convention, late=who.late)  # fmt: skip


@dataclass
class BatchResult:
    records: list[Record]
    graded: int  #: submissions graded in this run (the rest were kept from an earlier one)
    kept: int
    seconds: float
    sandbox: str
    duplicates: dict = field(default_factory=dict)  #: key -> the key of the same student's counted hand-in
    interrupted: bool = False  #: stopped before every submission was graded


def functions_of(exercises: list[Exercise], chapter: Chapter) -> list[str]:
    """The graded functions, in chapter order: the gradebook's per-function columns."""
    graded = {f for e in exercises for f in e.functions}
    return [f for f in chapter.functions if f in graded]


def setup_key(chapter: Chapter, exercises: list[Exercise]) -> str:
    """A hash of everything besides the source and the limits that decides a grade.

    The limits are not in it: a change of limits regrades only the rows it can
    change (:func:`cgfs.teaching.grading.out_folder.limit_change`, ``redo``).
    """
    digest = hashlib.sha256(f"cgfs {__version__}\n{sorted(e.id for e in exercises)}".encode())
    for path in sorted(chapter.folder.rglob("*")):
        if path.is_file() and path.suffix in (".toml", ".py"):
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


# ---- Grading ----


def grade_batch(
    submissions: list[Submission],
    out: Path,
    exercises: list[Exercise],
    *,
    checker: Checker,
    jobs: int = 2,
    progress: Callable[[int, int], None] | None = None,
    stop: threading.Event | None = None,
    setup: Setup | None = None,
    only: set[str] | None = None,
    redo: frozenset[str] = frozenset(),
    help_below: float = HELP_BELOW,
    step_through: bool = False,
) -> BatchResult:
    """Grade ``submissions`` into ``out``; returns every record (kept and new).

    ``out`` should have passed :func:`check_out_folder`.  Setting ``stop``
    (and calling :func:`cgfs.teaching.isolation.sandbox.interrupt`) ends the batch
    early; see the module docstring.  ``setup`` is kept in the folder's
    marker; ``only`` (keys) grades those submissions again and keeps every
    other row and folder as it is; ``redo`` names statuses whose rows are
    graded again (:data:`~.out_folder.EVERY_ROW`: all), after a change of limits.  The summary's "needs
    help" list holds the counted hand-ins below ``help_below`` of the points, and those not graded as they are.
    ``step_through`` writes each graded submission's step-through page beside its feedback.
    """
    start = time.perf_counter()
    out = Path(out)
    stop = stop or threading.Event()
    with private_files():
        prepare_out_folder(out, setup)
        key = setup_key(checker.chapter, exercises)
        functions = functions_of(exercises, checker.chapter)
        doubles = duplicates(submissions, checker.chapter.contract.starter)
        if only is None:
            remove_stale(out, {s.key for s in submissions})
        records: dict[str, Record] = {}
        todo = []
        for s in submissions:
            digest = hashlib.sha256(f"{s.digest}\n{key}".encode()).hexdigest()
            old = Record.read(out / SUBMISSIONS / s.key / RECORD)
            if only is not None:
                if s.key in only:
                    todo.append((s, digest))
                elif old is not None:
                    records[s.key] = old.identified(s)  # kept as it is, changed or not
                continue
            again = old is not None and (old.status in redo or EVERY_ROW <= redo)
            if old is not None and old.digest == digest and old.status != GRADER_ERROR and not again:
                records[s.key] = old.identified(s)
            else:
                todo.append((s, digest))
        if only is not None:
            submissions = [s for s in submissions if s.key in records or s.key in only]
        order = [s.key for s in submissions]
        lock = threading.Lock()
        done = len(records)
        if progress:
            progress(done, len(submissions))

        def write_gradebook() -> None:
            _write_gradebook(out, [records[k] for k in order if k in records], functions, doubles)

        write_gradebook()

        def one(item) -> None:
            nonlocal done
            s, digest = item
            if stop.is_set():
                return
            try:
                record = grade_one(s, digest, out / SUBMISSIONS / s.key, exercises, checker, step_through)
            except sandbox.Interrupted:
                return  # stopped midway: no record, so the next run grades it
            except BaseException:
                stop.set()  # the batch fails: start nothing more
                raise
            with lock:
                records[s.key] = record
                done += 1
                write_gradebook()
                if progress:
                    progress(done, len(submissions))

        pool = ThreadPoolExecutor(max_workers=max(1, jobs))
        try:
            for future in [pool.submit(one, item) for item in todo]:
                future.result()
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        final = [records[k] for k in order if k in records]
        from .pages import write_similar, write_summary

        interrupted = len(final) < len(order)
        pairs = write_similar(out, submissions, checker.chapter)
        write_summary(out, final, functions, checker.chapter, doubles, missing=len(order) - len(final),
                      conflicts=identity_conflicts(submissions), help_below=help_below, similar=pairs)
    graded = len(final) - (len(submissions) - len(todo))
    sandbox_level = next((r.sandbox for r in final if r.sandbox), "")
    return BatchResult(
        final,
        graded,
        len(submissions) - len(todo),
        time.perf_counter() - start,
        sandbox_level,
        doubles,
        interrupted,
    )


def grade_one(s: Submission, digest: str, folder: Path, exercises: list[Exercise], checker: Checker,
              step_through: bool = False) -> Record:  # fmt: skip
    """Grade one submission into ``folder``: images, feedback, results.json, then the record.

    ``step_through`` adds ``step-through.html`` (:mod:`cgfs.teaching.stepthrough.view`), which the feedback
    links, for a file that loaded.
    """
    from .pages import write_feedback

    max_score = sum(e.max_points for e in exercises)
    functions = functions_of(exercises, checker.chapter)
    who = s.identity
    identity = dict(source=s.source, student=who.student, student_id=who.student_id, email=who.email,
                    convention=who.convention, late=who.late)  # fmt: skip
    if s.code is None:
        folder.mkdir(exist_ok=True)
        record = Record(
            s.key, digest, "rejected", 0.0, max_score, {f: 0.0 for f in functions}, [], 0.0, "",
            **identity, origin=s.origin, file=s.file, reason=s.reason,
        )  # fmt: skip
        report = None
    else:
        graded_file = visible(handed_in_name(s.source, s.file), 200, newlines=False)  # what messages name
        report = checker.check(s.code, exercises, name=s.key, file=graded_file, modules=dict(s.modules))
        folder.mkdir(exist_ok=True)
        status = _status(report)
        points = report.points_by_function() if status != GRADER_ERROR else {}  # not counted: graded again
        record = Record(
            s.key, digest, status, sum(points.values()), report.max_score, {f: points.get(f, 0.0) for f in functions},
            list(report.mistakes), round(report.seconds, 3), report.sandbox, report.confinement,
            **identity, origin=s.origin, file=s.file, reason=_reason(status, report, s.file, checker.limits),
            troubles=dict(report.troubles),
        )  # fmt: skip
        (folder / "images").mkdir(exist_ok=True)
        write_images(report, folder / "images")
        if step_through and report.loaded and status != GRADER_ERROR:
            from ..stepthrough.view import view_document, view_page

            document = view_document(checker, report, s.code, exercises, file=graded_file, modules=dict(s.modules))
            write_atomically(folder / STEP_THROUGH, view_page(document).encode("utf-8"))
    write_atomically(
        folder / "results.json", (json.dumps(gradescope_results(record, report), indent=2) + "\n").encode()
    )
    write_feedback(folder / "feedback.html", record, report, checker.chapter)
    write_atomically(folder / RECORD, (dumps(asdict(record)) + "\n").encode())  # last: the submission is done
    return record


def _status(report: CheckReport) -> str:
    if report.status in ("timeout", "memory", GRADER_ERROR):
        return report.status
    return "graded" if report.loaded else "error"


def _reason(status: str, report: CheckReport, file: str, limits: Limits) -> str:
    """Why a submission that ran is not simply graded, in one line (the child's words escaped)."""
    if status == "error":
        error = report.load_error or "it did not load"
        for name in (Path(file).name, SOURCE_NAME):  # the child's message begins with the file's name
            if name and error.startswith(name):
                error = error[len(name) :].lstrip(",: ")
                break
        return visible(f"{Path(file).name or 'the file'} did not load: {error}", 500, newlines=False)
    if status == GRADER_ERROR:
        return visible(f"the grader could not run {report.lost} of its checks ({report.grader_error}); not counted: "
                       "run the same command again to grade it", 500, newlines=False)  # fmt: skip
    if status == "timeout":
        return (f"its process ran out of time ({limits.cpu_s:g} s of CPU time in all, or {limits.timeout_s:g} s of "
                "wall clock while it waited); the checks that finished count")
    if status == "memory":
        return f"its process ran out of memory ({limits.memory_mb} MB); the checks that finished count"
    return ""


def gradescope_results(record: Record, report: CheckReport | None) -> dict:
    """Gradescope's autograder results (``results.json``) for one submission; every string made safe."""
    if report is None:
        return {"score": 0.0, "execution_time": 0, "output": f"Not graded: {visible(record.reason)}", "tests": []}
    loaded = report.loaded
    tests = []
    numbers: dict[str, int] = {}
    for r in report.results:
        numbers[r.exercise] = numbers.get(r.exercise, 0) + 1
        if not loaded:
            output = "Not run: your file did not load (see the message at the top)."
        else:
            hinted = f"{r.message}\n{r.hint_label.capitalize()}{r.hint}"
            output = hinted if r.hint and not r.passed else r.message
        tests.append(
            {
                "name": visible(r.title),
                "number": f"{r.exercise}.{numbers[r.exercise]}",
                "score": r.points,
                "max_score": r.max_points,
                "status": "passed" if r.passed else "failed",
                "output": visible(output),
                "tags": [r.function, f"listing {r.listing}"],
                "visibility": r.visibility,
            }
        )
    lines = [record.reason] if not loaded else []  # the load error, once, at the top
    lines.append(f"Score {record.score:g} of {record.max_score:g}.")
    if record.mistakes:
        lines.append("Mistakes found: " + ", ".join(record.mistakes) + " (see each failed test's hint).")
    lines += [f"Note: {h.line}." for h in report.own_helpers]
    if record.status != "graded":
        why = f": {record.reason}" if loaded and record.reason else ""
        lines.append(f"Status: {record.status}{why}.")
    lines.append(
        f"Your code ran in a separate process ({record.sandbox} sandbox); only the values your functions "
        "returned were scored."
    )
    return {
        "score": record.score,
        "execution_time": math.ceil(record.seconds),
        "output": visible("\n".join(lines)),
        "tests": tests,
    }


def _write_gradebook(out: Path, records: list[Record], functions: list[str], doubles: dict[str, str]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*IDENTITY, "late", "score", "max_score", "status", *functions, "mistakes", "duplicate_of",
                     "reason"])  # fmt: skip
    for r in records:
        writer.writerow(
            [
                *(csv_cell(getattr(r, column)) for column in IDENTITY),
                "late" if r.late else "",
                "" if r.status == GRADER_ERROR else f"{r.score:g}",  # no grade rather than a wrong one
                f"{r.max_score:g}",
                r.status,
                *("" if r.status == GRADER_ERROR else f"{r.points.get(f, 0.0):g}" for f in functions),
                ";".join(r.mistakes),
                csv_cell(doubles.get(r.submission, "")),
                csv_cell(r.reason),
            ]
        )
    write_atomically(out / GRADEBOOK, (CSV_BOM + buffer.getvalue()).encode())


__all__ = [
    "BatchResult",
    "Record",
    "STATUSES",
    "SUBMISSIONS",
    "check_out_folder",
    "grade_batch",
    "grade_one",
    "gradescope_results",
    "prepare_out_folder",
]
