"""The ``cgfs`` command line.

``cgfs render`` renders a scene file to PNG.  The Mitsuba cross-check adds
its own subcommands (``reference``, ``compare``, ``conform``) from
:mod:`cgfs.reference.cli`, which loads Mitsuba only when one of them runs.
Every user error ends as one line on standard error and exit status 2.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from . import __version__
from .errors import CgfsError
from .files import check_output
from .interval import Interval
from .options import MAX_CANVAS_SIDE, resolve_options
from .progress import ProgressBar
from .rendering import BACKENDS, render
from .scenefile import load_scene

DESCRIPTION = """\
Chapter 4 of Computer Graphics from Scratch, "Shadows and Reflections":
render the chapter's scenes with a raytracer that follows the book's
listings, and cross-check it against Mitsuba 3."""

RENDER_EPILOG = """\
Flags override the scene file's [render] and [canvas] tables, which override
the defaults (600x600, recursion depth 3, epsilons 0.001, closed interval).

examples:
  cgfs render chapters/04-shadows-and-reflections/scenes/book-online.toml
  cgfs render scene.toml -o acne.png --shadow-epsilon 0 --interval open
  cgfs render scene.toml --backend listing --size 200x200 --recursion-depth 1"""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``cgfs render: error: ... (see --help)``."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def parse_size(text: str) -> tuple[int, int]:
    """``--size`` values: ``WIDTHxHEIGHT``, each side 1..MAX_CANVAS_SIDE."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"size must look like WIDTHxHEIGHT, e.g. 600x600, got {text!r}")
    width, height = int(match.group(1)), int(match.group(2))
    if not (1 <= width <= MAX_CANVAS_SIDE and 1 <= height <= MAX_CANVAS_SIDE):
        raise argparse.ArgumentTypeError(f"each side must be from 1 to {MAX_CANVAS_SIDE}, got {text!r}")
    return width, height


def parse_count(low: int):
    """An argument type for whole numbers >= ``low`` (``--recursion-depth``, ``--spp``)."""

    def parse(text: str) -> int:
        if not re.fullmatch(r"\s*-?\d+\s*", text):
            raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}")
        value = int(text)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
        return value

    return parse


def _epsilon(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cgfs", description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"cgfs {__version__}")
    commands = parser.add_subparsers(title="commands", metavar="COMMAND", parser_class=_Parser)
    _add_render(commands)
    _add_reference_commands(commands)
    return parser


def _add_render(commands) -> None:
    p = commands.add_parser(
        "render",
        help="render a scene file to PNG",
        description="Render a scene file to a PNG image.",
        epilog=RENDER_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", metavar="SCENE", type=Path, help="scene file (.toml); see docs/scene-format.md")
    p.add_argument("-o", "--output", metavar="OUT.png", type=Path, help="where to write (default: <scene name>.png here)")
    p.add_argument("--size", metavar="WxH", type=parse_size, help="canvas size in pixels, e.g. 600x600")
    p.add_argument("--recursion-depth", metavar="N", type=parse_count(0), help="reflection recursion limit r (0: none)")
    p.add_argument("--shadow-epsilon", metavar="E", type=_epsilon, help="t_min of shadow rays (0 shows acne)")
    p.add_argument("--reflection-epsilon", metavar="E", type=_epsilon, help="t_min of reflection rays")
    p.add_argument(
        "--interval",
        choices=[i.value for i in Interval],
        help="closed: t in [t_min, t_max] as the listing; open: t_min < t < t_max as the demos",
    )
    p.add_argument(
        "--backend",
        choices=BACKENDS,
        default="fast",
        help="fast (default: compiled where it can run, else numpy), compiled, numpy or listing (the pseudocode)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    p.set_defaults(func=_run_render)


def _add_reference_commands(commands) -> None:
    try:
        from .reference.cli import register
    except ModuleNotFoundError as exc:  # a tree without the cross-check
        if exc.name not in ("cgfs.reference.cli", "cgfs.reference"):
            raise
        return
    register(commands)


def _run_render(args) -> int:
    scene = load_scene(args.scene)
    width, height = args.size if args.size else (None, None)
    options = resolve_options(
        scene,
        width=width,
        height=height,
        recursion_depth=args.recursion_depth,
        shadow_epsilon=args.shadow_epsilon,
        reflection_epsilon=args.reflection_epsilon,
        interval=args.interval,
    )
    output = check_output(args.output if args.output is not None else Path(f"{scene.name}.png"), ".png")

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
            f"r={options.recursion_depth}, shadow eps={options.shadow_epsilon:g}, "
            f"{options.interval.value} interval, {rendering.seconds:.2f} s)"
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help(sys.stderr)
        return 2
    try:
        return args.func(args)
    except CgfsError as exc:
        print(f"cgfs: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("cgfs: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # e.g. a read-only output folder
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"cgfs: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
