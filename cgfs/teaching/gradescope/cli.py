"""The instructor's ``cgfs autograder build``: the Gradescope autograder zip (:mod:`.autograder`)."""

from __future__ import annotations

from pathlib import Path

from ..cli import chapter_flag, chosen_chapter, missing_action


def register(commands) -> None:
    """Add ``autograder`` (and its ``build`` action) to an ``add_subparsers()`` result."""
    p = commands.add_parser(
        "autograder",
        help="build a Gradescope autograder",
        description="Build a Gradescope autograder zip that grades with cgfs.",
    )
    actions = p.add_subparsers(title="actions", metavar="ACTION", parser_class=type(p))
    q = actions.add_parser(
        "build",
        help="write the autograder zip",
        description="Write OUT.zip: setup.sh installs cgfs from a wheel inside it; run_autograder "
        "grades /autograder/submission into /autograder/results/results.json.",
    )
    q.add_argument("output", metavar="OUT.zip", type=Path)
    q.add_argument("--exercise", metavar="ID", action="append", default=[], help="grade only this exercise; repeatable")
    chapter_flag(q)
    q.set_defaults(func=run_autograder_build)
    p.set_defaults(func=lambda args: missing_action(p))


def run_autograder_build(args) -> int:
    from .autograder import build_autograder

    chapter = chosen_chapter(args).chapter
    exercises = chapter.select(args.exercise)
    path = build_autograder(args.output, [e.id for e in exercises] if args.exercise else [], chapter.name)
    print(f"wrote {path}: upload it as the autograder of a Gradescope programming assignment")
    return 0
