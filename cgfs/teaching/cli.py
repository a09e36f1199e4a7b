"""The student's commands: ``cgfs exercise``, ``cgfs check``, ``cgfs trace``.

:func:`register` adds them to the ``cgfs`` parser; the instructor's ``cgfs grade`` and ``cgfs
autograder`` are :mod:`cgfs.teaching.grading.cli` and :mod:`cgfs.teaching.gradescope.cli`, which
share this module's ``--chapter`` flag (:func:`chapter_flag`, :func:`chosen_chapter`).  Handlers return the exit
status; user errors are :class:`~cgfs.errors.CgfsError` (one line, exit 2).
``cgfs check`` exits 0 when every check passes and 1 when one fails.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from ..errors import CgfsError
from ..files import check_output, check_output_folder, write_atomically
from ..safetext import visible
from ..words import plural

CHECK_EPILOG = """\
Runs the exercises' checks on your file in a separate process (time and memory
limits), each function with the reference's others, and names the likely
mistake. Exit status 0: every check passed; 1: some failed; 2: bad input.

The chapter is the one --chapter names, else the one an exercise id names (2.1 is
chapter 2's), else the one whose graded functions the file defines most of (a tie goes
to the chapter it defines completely, then to the one it is named after, chapter3.py),
else 4; the first line says which and why.

examples:
  cgfs check chapter4.py
  cgfs check chapter4.py --exercise 4.3 --out images/
  cgfs check chapter2.py --exercise 2.2
  cgfs check chapter3.py --chapter 3 --exercise compute_lighting --json"""

TRACE_EPILOG = """\
X is the column and Y the row of the PNG, counted from 0 at the top left. The listings
traced are --chapter's; else, with --submission, those of the chapter the scene is shipped
with (default 4); else those of the chapter whose model cgfs render draws the scene with.

examples:
  cgfs trace chapters/04-shadows-and-reflections/scenes/official-shadows-demo.toml --pixel 300,420
  cgfs trace SCENE --pixel 552,160 --shadow-epsilon 0 --submission chapter4.py
  cgfs trace SCENE --pixel 300,420 --json --svg rays.svg
  cgfs trace official-camera-demo --pixel 300,300"""


def register(commands) -> None:
    """Add ``exercise``, ``check`` and ``trace`` to an ``add_subparsers()`` result."""
    from ..cliargs import add_render_flags

    p = commands.add_parser(
        "exercise",
        help="list the chapters' exercises or start working on them",
        description="The chapters' exercises: list them, or write a chapter's starter and READMEs.",
    )
    actions = p.add_subparsers(title="actions", metavar="ACTION", parser_class=type(p))
    q = actions.add_parser(
        "list", help="list the exercises", description="List the exercises, every chapter's or one chapter's."
    )
    chapter_flag(q, "only this chapter's (default: every chapter's)")
    q.set_defaults(func=run_exercise_list)
    q = actions.add_parser(
        "start",
        help="write the starter file and the READMEs into a folder",
        description="Write the chapter's starter (chapterN.py: every graded function, raising "
        "NotImplementedError), the exercises' READMEs and the walkthrough notebook into DIR.",
    )
    q.add_argument(
        "folder",
        metavar="DIR",
        nargs="?",
        type=Path,
        default=None,
        help="where to write (default: ./chapterN); refused if it already holds a starter",
    )
    chapter_flag(q)
    q.set_defaults(func=run_exercise_start)
    p.set_defaults(func=lambda args: missing_action(p))

    p = commands.add_parser(
        "check",
        help="check a submission's functions against the reference",
        description="Check the chapter's functions in a submission file.",
        epilog=CHECK_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("submission", metavar="SUBMISSION", type=Path, help="your .py file")
    p.add_argument(
        "--exercise",
        metavar="ID",
        action="append",
        default=[],
        help="only this exercise: an id (2.1, 4.3, reflect-ray; see cgfs exercise list) or a function name; "
        "repeatable",
    )
    chapter_flag(p)
    p.add_argument("--json", action="store_true", help="print the results as JSON instead of text")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        help="write the images (yours | reference | difference) here (default: a folder per file in the user's "
        "cache, ~/.cache/cgfs/check/; the path is printed)",
    )
    p.add_argument(
        "--html",
        metavar="OUT.html",
        type=Path,
        help="also write the step-through in one file: your images beside the reference's, and the call trees "
        "of the pixels where they differ, to click and step through (works from file://, no network)",
    )
    p.set_defaults(func=run_check)

    p = commands.add_parser(
        "studio",
        help="step through your file's images and ray trees in the browser",
        description="Serve the step-through of one submission on 127.0.0.1: your render beside the reference's "
        "for any of the chapter's scenes and options, any pixel's two call trees, stepped through. The URL (with "
        "its token) is the first line printed. Your code runs only in the sandbox.",
    )
    p.add_argument("submission", metavar="FILE", type=Path, help="your .py file")
    chapter_flag(p)
    from ..cliargs import limited
    from ..options import Limit

    p.add_argument("--port", metavar="P", type=limited(Limit(0, 65535, whole=True)), default=0,
                   help="the port to listen on (default: a free one)")  # fmt: skip
    p.add_argument("--no-browser", action="store_true", help="print the URL only; do not open a browser")
    p.set_defaults(func=run_studio)

    p = commands.add_parser(
        "trace",
        help="step through one pixel's ray tree",
        description="Record every listing call behind one pixel and print the tree.",
        epilog=TRACE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scene",
        metavar="SCENE",
        type=Path,
        help="scene file (.toml), or the name of a shipped scene, e.g. official-shadows-demo",
    )
    p.add_argument("--pixel", metavar="X,Y", required=True, type=_parse_pixel, help="column,row of the PNG")
    add_render_flags(p, interval_help="closed or open interval convention")
    p.add_argument(
        "--submission",
        metavar="FILE",
        type=Path,
        help="also trace your functions (in a separate process) and show the first divergence",
    )
    chapter_flag(p, "whose listings to trace when the scene is not a shipped chapter's (default 4)")
    p.add_argument("--json", action="store_true", help="print the trace as JSON")
    p.add_argument("--svg", metavar="OUT.svg", type=Path, help="draw the ray tree (from the camera and from above)")
    p.set_defaults(func=run_trace)


def chapter_flag(parser, words: str = "the chapter (default: the one an exercise id names, else the one the files "
                 "are written for)") -> None:
    parser.add_argument("--chapter", metavar="N", default=None, help=f"{words}; a number, or a chapter folder")


def chosen_chapter(args, files=()):
    """The chapter a command's ``--chapter``, exercise ids and files choose, and why
    (:func:`cgfs.teaching.material.which_chapter.choose`)."""
    from .material.which_chapter import choose

    return choose(args.chapter, getattr(args, "exercise", []), files)


def missing_action(parser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _parse_pixel(text: str) -> tuple[int, int]:
    match = re.fullmatch(r"\s*(\d+)\s*,\s*(\d+)\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"must look like X,Y (column,row), e.g. 300,200, got {text!r}")
    return int(match.group(1)), int(match.group(2))


# ---- exercise ----


def run_exercise_list(args) -> int:
    from .material.chapter import load_chapter, load_chapters

    chapters = [load_chapter(args.chapter)] if args.chapter is not None else load_chapters()
    for k, chapter in enumerate(chapters):
        print(("\n" if k else "") + f"chapter {chapter.number}: {visible(chapter.title)} ({chapter.contract.starter})")
        print(f"  {'id':<12} {'points':>6}  {'functions':<44} title")
        for e in chapter.exercises:
            print(f"  {e.id:<12} {e.max_points:>6g}  {', '.join(e.functions):<44} {visible(e.title)}")
    print("\nstart with: cgfs exercise start [DIR] --chapter N; check with: cgfs check DIR/chapterN.py --exercise ID")
    return 0


def run_exercise_start(args) -> int:
    from .material.chapter import load_chapter
    from .material.starter import write_starter

    chapter = load_chapter(args.chapter)
    folder = args.folder if args.folder is not None else Path(Path(chapter.contract.starter).stem)
    written = write_starter(chapter, folder)
    print(
        f"wrote {plural(len(written), 'file')} into {folder}/: start with {folder / 'README.md'}; "
        f"write your functions in {folder / chapter.contract.starter}"
    )
    return 0


# ---- check ----


def run_check(args) -> int:
    from .checking.checker import Checker
    from .checking.report_views import dumps, report_lines, write_images
    from .material.student_file import imported_modules, modules_beside, read_source

    source = read_source(args.submission)
    choice = chosen_chapter(args, [(args.submission.name, source)])
    chapter = choice.chapter
    exercises = chapter.select(args.exercise)
    if args.out is None:
        out = images_folder(args.submission)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise CgfsError(f"{visible(out.parent)}: cannot be made ({e.strerror}); give --out DIR") from None
    out = check_output_folder(args.out if args.out is not None else out)
    page = None if args.html is None else check_output(args.html, ".html")
    modules = imported_modules(source, modules_beside(args.submission))
    checker = Checker(chapter)
    report = checker.check(source, exercises, name=str(args.submission), modules=modules)
    out.mkdir(exist_ok=True)
    images = write_images(report, out)
    if page is not None:
        from .stepthrough.view import view_document, view_page

        document = view_document(checker, report, source, exercises, file=args.submission.name, modules=modules)
        write_atomically(page, view_page(document).encode("utf-8"))
    if args.json:
        data = {"chapter": choice.as_dict(), **report.as_dict()}
        data["images"] = [str(p) for p in images]
        print(dumps(data))
    else:
        print(visible(choice.line()))
        print("\n".join(report_lines(report)))
        if images:
            print(f"images (yours | reference | difference) in {out}/")
        if page is not None:
            print(f"step-through in one file: {visible(page)} (open it in a browser)")
    return 0 if report.passed else 1


def run_studio(args) -> int:
    from .material.student_file import read_source
    from .stepthrough.studio import run

    source = read_source(args.submission)
    choice = chosen_chapter(args, [(args.submission.name, source)])
    return run(args.submission, choice.chapter, port=args.port, browser=not args.no_browser)


def images_folder(submission: Path) -> Path:
    """Where ``cgfs check`` puts a file's images without ``--out``: the user's cache, one folder per file.

    ``$CGFS_CACHE_DIR/check/<name>-<hash>`` (else ``~/.cache/cgfs/check/...``,
    else the temporary folder): never the current folder. The hash is of the
    file's absolute path, so two ``chapter4.py`` of one user do not mix.
    """
    import hashlib
    import tempfile

    from ..compiled import cache_dir

    where = cache_dir() or Path(tempfile.gettempdir()) / f"cgfs-{os.getuid()}"
    mark = hashlib.sha256(os.fsencode(os.path.abspath(submission))).hexdigest()[:8]
    return where / "check" / f"{submission.stem}-{mark}"


# ---- trace ----


def _scene_path(given: Path) -> Path:
    """``given``, or the shipped scene of that name (in any chapter) when no such file exists."""
    from ..chapters import every_shipped_scene

    if not given.exists() and given.parent == Path(".") and given.suffix == "":
        shipped = [p for p in every_shipped_scene() if p.stem == given.name]
        if shipped:
            return shipped[-1]
    return given


def _trace_chapter(path: Path, scene, options, given, submission: bool):
    """The chapter whose listings trace the scene.

    ``--chapter`` when given.  With a submission, the chapter it was written
    for: the one the scene file is shipped with, else the default.  Without,
    the chapter of the model ``cgfs render`` uses for this scene and these
    options (:func:`cgfs.model.model_chapter`), so the colour traced is the
    one it writes.
    """
    from ..chapters import CHAPTERS_DIR, find_chapter, teaching_folders
    from ..model import model_chapter
    from .material.contract import load_contract

    if given is not None:
        return load_contract(find_chapter(given))
    shipped = {int(name[:2]): name for name in teaching_folders()}
    if not submission and model_chapter(scene, options) in shipped:
        return load_contract(find_chapter(shipped[model_chapter(scene, options)]))
    folder = path.resolve().parent.parent
    if folder.parent == CHAPTERS_DIR and folder.name in teaching_folders():
        return load_contract(folder)
    return load_contract(find_chapter(None))


def run_trace(args) -> int:
    from ..cliargs import options_from_flags
    from ..files import check_output, write_atomically
    from ..safetext import visible
    from ..scenefile import load_scene
    from .checking.report_views import dumps, indented
    from .stepthrough.pixel_trace import trace

    path = _scene_path(args.scene)
    scene = load_scene(path)
    options = options_from_flags(scene, args)
    chapter = _trace_chapter(path, scene, options, args.chapter, args.submission is not None)
    column, row = args.pixel
    if column >= options.width or row >= options.height:
        raise CgfsError(
            f"--pixel {column},{row}: outside the {options.width}x{options.height} canvas "
            f"(columns 0..{options.width - 1}, rows 0..{options.height - 1})"
        )
    svg = check_output(args.svg, ".svg") if args.svg is not None else None
    if args.submission is not None:
        from .material.student_file import read_source

        read_source(args.submission)  # a missing or unreadable file is bad input, before any work
    result = trace(
        scene, column, row, options, submission=str(args.submission) if args.submission else None, chapter=chapter
    )
    if svg is not None:
        write_atomically(svg, result.svg().encode())
    if args.json:
        print(dumps(result.as_dict()))
        return 0
    from ..model import model_chapter

    print("\n".join(result.lines()))
    drawn = model_chapter(scene, options)
    if chapter.number == drawn:
        print(f"rgb {result.rgb} (what cgfs render writes at this pixel with these options)")
    else:  # a submission of an earlier chapter traced on a scene that asks for more
        print(f"rgb {result.rgb} (with chapter {chapter.number}'s listings; cgfs render draws this scene with "
              f"these options in chapter {drawn}'s model, so its pixel can differ)")  # fmt: skip
    if args.submission is not None:
        if result.submission_error:
            print(f"your functions could not be traced: {visible(result.submission_error)}")
        elif result.divergence is None:
            print(result.agreement())
        else:
            d = result.divergence
            print(f"first divergence in {d['path']}: {d['message']}")
        if result.submission_output:
            print("what your code printed while it was traced:")
            print(indented(result.submission_output))
    if svg is not None:
        print(f"wrote {svg}")
    return 0
