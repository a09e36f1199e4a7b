"""The ``cgfs`` command line.

:func:`build_parser` registers each command group: ``cgfs render`` from
this module, and the Mitsuba cross-check's ``reference``, ``compare`` and
``conform`` from :mod:`cgfs.reference.cli`, which loads Mitsuba only when one
of them runs.  Shared argument types live in :mod:`cgfs.cliargs`, which
imports no command, so there is no import loop.  An incomplete install (a
command group that cannot be imported) is an error, not a missing command.
Every user error ends as one line on standard error and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from pathlib import Path

from . import __version__
from .cliargs import CliParser, add_render_flags, options_from_flags, scene_from_flags
from .errors import CgfsError
from .files import check_output
from .model import describe
from .options import RenderOptions
from .progress import ProgressBar
from .rendering import BACKENDS, render
from .scenefile import load_scene

DESCRIPTION = """\
The raytracer of Computer Graphics from Scratch, chapters 2 to 5: render the
chapters' scenes with a raytracer that follows the book's listings, and
cross-check it against Mitsuba 3."""

#: Modules whose ``register(commands)`` adds a group of subcommands, in help order.
COMMAND_GROUPS = (
    "cgfs.cli", "cgfs.teaching.cli", "cgfs.teaching.grading.cli", "cgfs.teaching.gradescope.cli", "cgfs.reference.cli"
)

_DEFAULTS = RenderOptions()
RENDER_EPILOG = f"""\
Flags override the scene file's [render] and [canvas] tables, which override
the defaults ({_DEFAULTS.width}x{_DEFAULTS.height}, recursion depth {_DEFAULTS.recursion_depth}, \
shadow epsilon {_DEFAULTS.shadow_epsilon:g},
reflection epsilon {_DEFAULTS.reflection_epsilon:g}, {_DEFAULTS.interval.value} interval).

examples:
  cgfs render chapters/04-shadows-and-reflections/scenes/book-online.toml
  cgfs render scene.toml -o acne.png --shadow-epsilon 0 --interval open
  cgfs render scene.toml --backend listing --size 200x200 --recursion-depth 1
  cgfs render scene.toml --lighting diffuse --no-shadows --recursion-depth 0   # chapter 3's model"""


def build_parser() -> argparse.ArgumentParser:
    """The ``cgfs`` parser with every command group of :data:`COMMAND_GROUPS` registered."""
    parser = CliParser(prog="cgfs", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"cgfs {__version__}")
    commands = parser.add_subparsers(title="commands", metavar="COMMAND", parser_class=CliParser)
    for name in COMMAND_GROUPS:
        try:
            group = importlib.import_module(name)
        except ImportError as exc:
            raise CgfsError(
                f"the install is incomplete: cannot load the commands of {name} ({exc}); reinstall cgfs"
            ) from None
        group.register(commands)
    return parser


def register(commands) -> None:
    """Add ``cgfs render`` to an ``add_subparsers()`` result."""
    _add_render(commands)


def _add_render(commands) -> None:
    p = commands.add_parser(
        "render",
        help="render a scene file to PNG",
        description="Render a scene file to a PNG image.",
        epilog=RENDER_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", metavar="SCENE", type=Path, help="scene file (.toml); see docs/scene-format.md")
    p.add_argument(
        "-o", "--output", metavar="OUT.png", type=Path, help="where to write (default: <scene name>.png here)"
    )
    add_render_flags(p)
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="fast",
        help="fast (default: compiled where it can run, else numpy), compiled, numpy or listing (the pseudocode)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_run_render)


def _run_render(args) -> int:
    scene = scene_from_flags(load_scene(args.scene), args)
    options = options_from_flags(scene, args)
    output = args.output if args.output is not None else Path(f"{scene.name}.png")
    check_output(output, ".png", inputs=[args.scene])

    bar = ProgressBar(f"rendering {scene.name}") if not args.quiet else None
    try:
        rendering = render(scene, options, backend=args.backend, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    path = rendering.save(output)
    if not args.quiet:
        print(
            f"wrote {path} ({options.width}x{options.height}, {rendering.backend_label} backend, "
            f"{describe(scene, options)}, {options.interval.value} interval, {rendering.seconds:.2f} s)"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not hasattr(args, "func"):
            parser.print_help(sys.stderr)
            return 2
        return args.func(args)
    except CgfsError as exc:
        print(f"cgfs: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("cgfs: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(
            "cgfs: error: out of memory; render smaller, or lower CGFS_MEMORY_BUDGET to trace in smaller chunks",
            file=sys.stderr,
        )
        return 2
    except BrokenPipeError:  # the reader went away (`cgfs trace ... | head`): nothing is wrong here
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the exit's flush finds no pipe
        return 0
    except OSError as exc:  # a failure no check foresaw; name the file, not a traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"cgfs: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


def run() -> None:
    """The ``cgfs`` program: :func:`main`, then an exit that a late Ctrl-C cannot turn into a traceback.

    Once the command has returned, its work is done and written; a SIGINT that arrives while the
    interpreter shuts down (joining threads, removing temporary folders) is ignored, so it cannot
    print a traceback from inside that shutdown nor leave a temporary folder behind.
    """
    try:
        code = main()
    finally:  # argparse's --help and usage errors leave by SystemExit
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


if __name__ == "__main__":
    run()
