"""The instructor's ``cgfs grade``: a batch of hand-ins into a gradebook (:mod:`.batch`).

Its exit statuses are the batch's (``GRADE_EPILOG``); a bad input is one line, exit 2.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from pathlib import Path

from ...errors import CgfsError
from ...safetext import visible
from ...words import plural
from ..cli import chapter_flag, chosen_chapter

GRADE_EPILOG = """\
Every entry of an export folder gets a row: graded, or rejected with the reason.
Without --chapter (or an exercise id such as 2.1), the chapter is the one the hand-ins,
taken together, define most of the graded functions of; the first line says which.
--out must be a new or empty folder, or one that cgfs grade wrote; it may not be or
hold an input. Exit status 0: every submission got a row (whatever its score); 1: the
batch could not finish; 2: bad input; 3: some rows are grader-error (the grading
machine lost their checks: a kill it did not send, or too much load), to be run
again; 130: stopped with Ctrl-C (the gradebook and summary hold what was done). Run
it again with the same --out to resume: what is already graded and unchanged is
kept, and grader-error rows are graded again.

--timeout is CPU time, so a busy machine does not make a submission slow; the wall
clock only stops one that sleeps or blocks, at 6 times that.

examples:
  cgfs grade submissions/ --out grades/
  cgfs grade lms-export/ --out grades/ --exercise 4.3 --jobs 2 --timeout 30
  cgfs grade week2/ --out grades-week2/ --chapter 2"""


def register(commands) -> None:
    """Add ``grade`` to an ``add_subparsers()`` result."""
    from ...cliargs import limited
    from ...options import Limit

    p = commands.add_parser(
        "grade",
        help="grade a batch of submissions into a gradebook",
        description="Grade submissions (each .py file, or each .py file, folder and .zip inside a "
        "folder) into DIR: grades.csv, a Gradescope results.json and feedback.html per "
        "submission, and summary.html.",
        epilog=GRADE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "submissions", metavar="SUBMISSION", type=Path, nargs="+", help="a .py file, a .zip, or a folder of submissions"
    )
    p.add_argument("--out", metavar="DIR", type=Path, required=True, help="where the gradebook goes (resumable)")
    p.add_argument("--exercise", metavar="ID", action="append", default=[], help="grade only this exercise; repeatable")
    chapter_flag(p)
    p.add_argument(
        "--jobs",
        metavar="N",
        type=limited(Limit(1, 64, whole=True)),
        default=2,
        help="submissions graded at once (default 2)",
    )
    p.add_argument(
        "--timeout",
        metavar="S",
        type=limited(Limit(1, 3600)),
        default=None,
        help="CPU seconds one submission may use in all (default: the gradebook's, or 60)",
    )
    p.add_argument(
        "--memory",
        metavar="MB",
        type=limited(Limit(64, 65536, whole=True)),
        default=None,
        help="memory limit of a submission's process, MB (default: the gradebook's, or 768, Gradescope's)",
    )
    p.add_argument(
        "--only",
        metavar="NAME",
        action="append",
        default=None,
        help="grade again only this hand-in (its name, key, student or student id), keeping every other row; "
        "repeatable",
    )
    p.add_argument(
        "--canvas-gradebook",
        metavar="CSV",
        type=Path,
        help="Canvas's gradebook export: write DIR/canvas-import.csv, its assignment column filled in, to import back",
    )
    p.add_argument("--assignment", metavar="NAME", help="the --canvas-gradebook column to fill, where it has several")
    p.add_argument(
        "--moodle-worksheet",
        metavar="CSV",
        type=Path,
        help="Moodle's grading worksheet: write DIR/moodle-worksheet.csv with Grade and Feedback comments filled in",
    )
    p.add_argument(
        "--needs-help-below",
        metavar="SHARE",
        type=limited(Limit(0, 1)),
        default=0.5,
        help="summary.html lists the students below this share of the points as needing help (default 0.5)",
    )
    p.add_argument(
        "--step-through",
        action="store_true",
        help="also write each submission's step-through page (submissions/KEY/step-through.html, linked from its "
        "feedback): its images and the call trees of the pixels where they differ; about 1 s more a submission",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=run_grade)


def run_grade(args) -> int:
    from ...progress import ProgressBar
    from ..checking.checker import Checker
    from ..isolation import sandbox
    from ..isolation.sandbox import Limits
    from .batch import GRADER_ERROR, check_out_folder, grade_batch
    from .discovery import discover
    from .lms_sheets import CanvasGradebook, MoodleWorksheet
    from .out_folder import (
        DEFAULT_MEMORY,
        DEFAULT_TIMEOUT,
        Setup,
        check_same_inputs,
        limit_change,
        read_setup,
    )

    out = check_out_folder(args.out, args.submissions)
    stored = read_setup(out)
    setup = Setup.of(
        args.submissions,
        args.timeout if args.timeout is not None else stored.timeout if stored else DEFAULT_TIMEOUT,
        args.memory if args.memory is not None else stored.memory if stored else DEFAULT_MEMORY,
    )
    check_same_inputs(out, stored, setup)
    redo, changed = limit_change(stored, setup)
    if args.assignment is not None and args.canvas_gradebook is None:
        raise CgfsError("--assignment chooses a column of --canvas-gradebook; give the gradebook too")
    canvas = None if args.canvas_gradebook is None else CanvasGradebook(args.canvas_gradebook, args.assignment)
    moodle = None if args.moodle_worksheet is None else MoodleWorksheet(args.moodle_worksheet)
    found_for = {}

    def hand_ins(contract):  # which file of a hand-in is graded depends on the chapter's starter name
        found_for[contract] = discover(args.submissions, exclude=[out], chapter=contract)
        return [(s.file or s.source, s.code) for s in found_for[contract].submissions]

    choice = chosen_chapter(args, hand_ins)
    chapter = choice.chapter
    found = found_for.get(chapter.contract) or discover(args.submissions, exclude=[out], chapter=chapter.contract)
    submissions = found.submissions
    if not submissions:
        raise CgfsError("no submissions found (.py files, folders or .zip files)")
    _refuse_readable_inputs(args.submissions)
    exercises = chapter.select(args.exercise)
    only = None if args.only is None else chosen(submissions, args.only)
    limits = Limits.for_cpu(setup.timeout, memory_mb=setup.memory)
    checker = Checker(chapter, limits)
    if not args.quiet:
        print(visible(choice.line()))
        for kind, n in sorted(found.ignored.items()):
            print(f"ignored {plural(n, 'entry', 'entries')}: {kind}")
        if changed:
            print(visible(changed))
    todo = len(submissions) if only is None else len(only)
    bar = None if args.quiet else ProgressBar(f"grading {plural(todo, 'submission')}")
    stop = threading.Event()

    def on_interrupt(signum, frame):
        if stop.is_set():
            os.write(2, b"\ncgfs: stopped at once; grades.csv holds every submission that was finished\n")
            os._exit(130)
        stop.set()
        sandbox.interrupt()
        os.write(2, b"\ncgfs: stopping: no new submission starts; writing the gradebook and summary of what is "
                    b"done (Ctrl-C again to quit at once)\n")

    previous = signal.signal(signal.SIGINT, on_interrupt)
    try:
        result = grade_batch(submissions, out, exercises, checker=checker, jobs=args.jobs, progress=bar, stop=stop,
                             setup=setup, only=only, redo=redo, help_below=args.needs_help_below,
                             step_through=args.step_through)  # fmt: skip
    except CgfsError:
        raise
    except Exception as exc:  # the batch itself failed: what is graded so far is kept
        print(
            f"cgfs: the batch could not finish ({exc.__class__.__name__}: {visible(exc, 300)}); graded "
            f"submissions are kept in {visible(out)}/ and a new run resumes there",
            file=sys.stderr,
        )
        return 1
    finally:
        signal.signal(signal.SIGINT, previous)
        if bar is not None:
            bar.close()
    shown = visible(out)
    if result.interrupted:
        print(
            f"cgfs: interrupted: {len(result.records)} of {plural(len(submissions), 'submission')} are in "
            f"{shown}/grades.csv and {shown}/summary.html; run the same command again to grade the rest",
            file=sys.stderr,
        )
        return 130
    if not args.quiet:
        counts = {}
        for r in result.records:
            counts[r.status] = counts.get(r.status, 0) + 1
        doubles = len(result.duplicates)
        doubles = f"; {doubles} earlier hand-ins of a student marked duplicate_of" if doubles else ""
        print(
            f"wrote {shown}/grades.csv ({plural(len(result.records), 'submission')}: "
            + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
            + f"{doubles}; {result.graded} graded now, {result.kept} kept; {result.seconds:.1f} s; sandbox "
            f"{result.sandbox or 'none'}) and {shown}/summary.html"
        )
    _back_to_the_lms(out, result, chapter, canvas, moodle, args.quiet)
    unrowed = len(submissions) - len(result.records)
    if only is not None and unrowed and not args.quiet:
        print(f"{plural(unrowed, 'hand-in')} of these inputs {'has' if unrowed == 1 else 'have'} no row yet: run "
              "without --only to grade them")  # fmt: skip
    lost = sum(r.status == GRADER_ERROR for r in result.records)
    if lost:
        print(
            f"cgfs: {lost} {'submission needs' if lost == 1 else 'submissions need'} a rerun: the grading machine "
            f"could not run some of their checks (status {GRADER_ERROR}, reason in grades.csv; not counted); run "
            "the same command again to grade them",
            file=sys.stderr,
        )
        return 3
    return 0


def _back_to_the_lms(out: Path, result, chapter, canvas, moodle, quiet: bool) -> None:
    """The LMS's own sheets filled in, and Moodle's feedback zip where the class came from Moodle."""
    from .lms_sheets import moodle_feedback_zip
    from .out_folder import SUBMISSIONS

    lines = []
    if canvas is not None:
        lines.append(canvas.fill(out, result.records, result.duplicates).line() + f" (column {canvas.assignment!r})")
    if moodle is not None:
        lines.append(moodle.fill(out, result.records, result.duplicates, chapter).line())
    if any(r.convention == "moodle" for r in result.records):
        path, count = moodle_feedback_zip(out, result.records, result.duplicates,
                                          lambda r: out / SUBMISSIONS / r.submission / "feedback.html")  # fmt: skip
        lines.append(f"wrote {visible(path)}: {plural(count, 'feedback page')}, for Moodle's Upload multiple feedback "
                     "files in a zip")  # fmt: skip
    if not quiet:
        for line in lines:
            print(visible(line))


def chosen(submissions, names: list[str]) -> set[str]:
    """The keys of the hand-ins ``--only`` names: by key, name on disk, student or student id (any case).

    A name that matches no hand-in is bad input (one line, exit 2), naming it.
    """
    keys = set()
    for name in names:
        wanted = name.casefold()
        found = {s.key for s in submissions
                 if wanted in (s.key.casefold(), s.source.casefold(), s.identity.student.casefold(),
                               s.identity.student_id.casefold()) and wanted}  # fmt: skip
        if not found:
            raise CgfsError(f"--only {visible(name, newlines=False)}: no hand-in of these inputs has that name, key, "
                            "student or student id (grades.csv lists them)")  # fmt: skip
        keys |= found
    return keys


def _refuse_readable_inputs(paths: list[Path]) -> None:
    """Refuse hand-ins other users can read where a sandboxed child could read them too (no mount namespace, no
    Landlock): one line, exit 2."""
    from ..isolation import landlock, sandbox

    readable = [p for p in paths if p.is_dir() and os.stat(p).st_mode & 0o005]
    level = sandbox.probe()
    if not readable or level.startswith("bubblewrap") or landlock.abi():
        return
    raise CgfsError(
        f"{visible(readable[0])} can be read by other users, and the {level} sandbox here has neither a mount "
        f"namespace nor Landlock: a submission could read its classmates' files there. Make it private "
        f"(chmod -R go-rwx {visible(readable[0])}) and run again"
    )
