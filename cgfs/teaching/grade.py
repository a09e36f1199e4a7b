"""Batch grading: many submissions, one checker, a gradebook that survives being killed.

:func:`grade_batch` runs the exercises' checks (:mod:`cgfs.teaching.checks`)
on every submission, ``jobs`` at a time, each in its own sandboxed child, and
writes for each one ``DIR/<name>/results.json`` (Gradescope's format),
``DIR/<name>/feedback.html`` and its images, then ``DIR/<name>/grade.json``
(the record the gradebook is made from) last.  ``DIR/grades.csv`` is
rewritten from the records after every submission, and ``DIR/summary.html``
at the end.  Every file is written atomically.

Resuming: a record holds the SHA-256 of the graded source together with the
grading setup (cgfs's version, the material, the exercises, the limits).  A
batch started again with the same ``--out`` keeps every record whose hash
still matches and grades only what is missing or changed; since the
gradebook is made from the records, no row is ever written twice.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .. import __version__
from ..errors import CgfsError
from ..files import write_atomically
from .checks import Checker, CheckReport
from .material import Chapter, Exercise
from .sandbox import Limits
from .submission import CONTRACT
from .submissions import Submission
from .views import dumps, write_images

#: The gradebook's status values.
STATUSES = ("graded", "error", "timeout", "memory", "rejected")
RECORD = "grade.json"


@dataclass
class Record:
    """One submission's line in the gradebook, plus what is needed to resume."""

    submission: str
    key: str
    status: str
    score: float
    max_score: float
    points: dict = field(default_factory=dict)  #: function -> points earned
    mistakes: list = field(default_factory=list)
    seconds: float = 0.0
    sandbox: str = ""
    origin: str = ""
    file: str = ""
    reason: str = ""

    @classmethod
    def read(cls, path: Path) -> Record | None:
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            return cls(**{k: data[k] for k in cls.__dataclass_fields__ if k in data})
        except (OSError, ValueError, TypeError, KeyError):
            return None


@dataclass
class BatchResult:
    records: list[Record]
    graded: int  #: submissions graded in this run (the rest were kept from an earlier one)
    kept: int
    seconds: float
    sandbox: str


def functions_of(exercises: list[Exercise]) -> list[str]:
    """The graded functions, in chapter order: the gradebook's per-function columns."""
    graded = {f for e in exercises for f in e.functions}
    return [f for f in CONTRACT if f in graded]


def setup_key(chapter: Chapter, exercises: list[Exercise], limits: Limits) -> str:
    """A hash of everything besides the source that decides a grade."""
    digest = hashlib.sha256(f"cgfs {__version__}\n{sorted(e.id for e in exercises)}\n{asdict(limits)}".encode())
    for path in sorted(chapter.folder.rglob("*")):
        if path.is_file() and path.suffix in (".toml", ".py"):
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def grade_batch(
    submissions: list[Submission],
    out: Path,
    exercises: list[Exercise],
    *,
    checker: Checker,
    jobs: int = 2,
    progress: Callable[[int, int], None] | None = None,
) -> BatchResult:
    """Grade ``submissions`` into ``out``; returns every record (kept and new)."""
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(exist_ok=True)
    setup = setup_key(checker.chapter, exercises, checker.limits)
    functions = functions_of(exercises)
    records: dict[str, Record] = {}
    todo = []
    for s in submissions:
        key = hashlib.sha256(f"{s.digest}\n{setup}".encode()).hexdigest()
        old = Record.read(out / s.name / RECORD)
        if old is not None and old.key == key:
            records[s.name] = old
        else:
            todo.append((s, key))
    order = [s.name for s in submissions]
    lock = threading.Lock()
    slots: queue.Queue = queue.Queue()
    for slot in range(max(1, jobs)):
        slots.put(slot)
    done = len(records)
    if progress:
        progress(done, len(submissions))
    _write_gradebook(out, [records[n] for n in order if n in records], functions)

    def one(item):
        nonlocal done
        s, key = item
        slot = slots.get()
        try:
            record = grade_one(s, key, out / s.name, exercises, checker, slot=slot)
        finally:
            slots.put(slot)
        with lock:
            records[s.name] = record
            done += 1
            _write_gradebook(out, [records[n] for n in order if n in records], functions)
            if progress:
                progress(done, len(submissions))

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        for future in [pool.submit(one, item) for item in todo]:
            future.result()
    final = [records[n] for n in order]
    from .summary import write_summary

    write_summary(out, final, functions, checker.chapter)
    sandbox = next((r.sandbox for r in final if r.sandbox), "")
    return BatchResult(final, len(todo), len(submissions) - len(todo), time.perf_counter() - start, sandbox)


def grade_one(
    s: Submission, key: str, folder: Path, exercises: list[Exercise], checker: Checker, slot: int = 0
) -> Record:
    """Grade one submission into ``folder``: images, feedback, results.json, then the record."""
    from .summary import write_feedback

    folder.mkdir(exist_ok=True)
    max_score = sum(e.max_points for e in exercises)
    functions = functions_of(exercises)
    if s.source is None:
        record = Record(
            s.name,
            key,
            "rejected",
            0.0,
            max_score,
            {f: 0.0 for f in functions},
            [],
            0.0,
            "",
            s.origin,
            s.file,
            s.reason,
        )
        report = None
    else:
        report = checker.check(s.source, exercises, name=s.name, file=s.file or s.name, slot=slot)
        points = report.points_by_function()
        record = Record(
            s.name,
            key,
            _status(report),
            report.score,
            report.max_score,
            {f: points.get(f, 0.0) for f in functions},
            list(report.mistakes),
            round(report.seconds, 3),
            report.sandbox,
            s.origin,
            s.file,
        )
        (folder / "images").mkdir(exist_ok=True)
        write_images(report, folder / "images")
    write_atomically(
        folder / "results.json", (json.dumps(gradescope_results(record, report), indent=2) + "\n").encode()
    )
    write_feedback(folder / "feedback.html", record, report, checker.chapter)
    write_atomically(folder / RECORD, (dumps(asdict(record)) + "\n").encode())  # last: the submission is done
    return record


def _status(report: CheckReport) -> str:
    if report.status in ("timeout", "memory"):
        return report.status
    return "graded" if report.loaded else "error"


def gradescope_results(record: Record, report: CheckReport | None) -> dict:
    """Gradescope's autograder results (``results.json``) for one submission."""
    if report is None:
        return {"score": 0.0, "execution_time": 0, "output": f"Not graded: {record.reason}", "tests": []}
    tests = []
    numbers: dict[str, int] = {}
    for r in report.results:
        numbers[r.exercise] = numbers.get(r.exercise, 0) + 1
        output = r.message if r.passed else f"{r.message}\nHint: {r.hint}" if r.hint else r.message
        tests.append(
            {
                "name": r.title,
                "number": f"{r.exercise}.{numbers[r.exercise]}",
                "score": r.points,
                "max_score": r.max_points,
                "status": "passed" if r.passed else "failed",
                "output": output,
                "tags": [r.function, f"listing {r.listing}"],
                "visibility": r.visibility,
            }
        )
    lines = [f"Score {record.score:g} of {record.max_score:g}."]
    if record.mistakes:
        lines.append("Mistakes found: " + ", ".join(record.mistakes) + " (see each failed test's hint).")
    if record.status != "graded":
        lines.append(f"Status: {record.status}.")
    lines.append(
        f"Your code ran in a separate process ({record.sandbox} sandbox); only the values your functions "
        "returned were scored."
    )
    return {
        "score": record.score,
        "execution_time": math.ceil(record.seconds),
        "output": "\n".join(lines),
        "tests": tests,
    }


def _write_gradebook(out: Path, records: list[Record], functions: list[str]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["submission", "score", "max_score", "status", *functions, "mistakes"])
    for r in records:
        writer.writerow(
            [
                r.submission,
                f"{r.score:g}",
                f"{r.max_score:g}",
                r.status,
                *(f"{r.points.get(f, 0.0):g}" for f in functions),
                ";".join(r.mistakes),
            ]
        )
    write_atomically(out / "grades.csv", buffer.getvalue().encode())


def check_out_folder(out: Path) -> Path:
    """``--out``: a folder that exists or can be made in an existing parent."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CgfsError(f"{out}: exists and is not a folder")
    if not out.exists() and str(out.parent) and not out.parent.is_dir():
        raise CgfsError(f"{out}: its parent folder does not exist")
    return out


__all__ = ["BatchResult", "Record", "STATUSES", "check_out_folder", "grade_batch", "grade_one", "gradescope_results"]
