"""Argument parsing shared by every ``cgfs`` subcommand.

The parser class that turns argparse's errors into one line, and the
argument types for sizes, counts and epsilons.  The ranges come from
:data:`cgfs.options.LIMITS`, the rule the scene file and the API apply too.
This module imports nothing from the commands, so each command group
(:mod:`cgfs.cli`, :mod:`cgfs.reference.cli`) can import it without a loop.
"""

from __future__ import annotations

import argparse
import math
import re
import sys

from .options import LIMITS, Limit

_NEGATIVE_VALUE = re.compile(r"-\.?\d")


class CliParser(argparse.ArgumentParser):
    """argparse with one-line errors: ``cgfs render: error: ... (see --help)``.

    A flag's value may begin with a minus sign (``--size -5x5``); argparse
    would take it for another flag, so such a value is joined to its flag
    (``--size=-5x5``) and then reported by the flag's own check.
    """

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")

    def parse_known_args(self, args=None, namespace=None):
        args = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(_join_negative_values(self, args), namespace)


def _value_flags(parser: argparse.ArgumentParser) -> set[str]:
    """The option strings of ``parser`` and its subcommands that take one value."""
    flags = set()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                flags |= _value_flags(sub)
        elif action.option_strings and action.nargs is None:
            flags.update(action.option_strings)
    return flags


def _join_negative_values(parser: argparse.ArgumentParser, args: list[str]) -> list[str]:
    flags = _value_flags(parser)
    joined, i = [], 0
    while i < len(args):
        if args[i] in flags and i + 1 < len(args) and _NEGATIVE_VALUE.match(args[i + 1]):
            joined.append(f"{args[i]}={args[i + 1]}")
            i += 2
        else:
            joined.append(args[i])
            i += 1
    return joined


def limited(limit: Limit):
    """An argument type: text to a number that ``limit`` accepts, else argparse's one-line error."""

    def parse(text: str):
        text = text.strip()
        if limit.whole:
            if not re.fullmatch(r"[-+]?\d+", text):
                raise argparse.ArgumentTypeError(f"must be {limit.describe()}, got {text!r}")
            value = int(text)
        else:
            try:
                value = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"must be {limit.describe()}, got {text!r}") from None
        problem = limit.problem(value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value

    parse.__name__ = "number"  # argparse names the type in some messages
    return parse


def option_value(name: str):
    """The argument type of render option ``name`` (``recursion_depth``, ``shadow_epsilon``, ...)."""
    return limited(LIMITS[name])


def parse_size(text: str) -> tuple[int, int]:
    """``--size`` values: ``WIDTHxHEIGHT``, each side in the range of the options ``width`` and ``height``."""
    match = re.fullmatch(r"\s*([-+]?\d+)\s*[xX]\s*([-+]?\d+)\s*", text)
    if not match:
        raise argparse.ArgumentTypeError(f"size must look like WIDTHxHEIGHT, e.g. 600x600, got {text!r}")
    sides = []
    for name, digits in zip(("width", "height"), match.groups()):
        problem = LIMITS[name].problem(int(digits))
        if problem:
            raise argparse.ArgumentTypeError(f"{name} {problem}")
        sides.append(int(digits))
    return sides[0], sides[1]


def size_at_least(smallest: int):
    """A ``--size`` type for commands that need each side to be at least ``smallest``."""

    def parse(text: str) -> tuple[int, int]:
        width, height = parse_size(text)
        if min(width, height) < smallest:
            raise argparse.ArgumentTypeError(f"each side must be at least {smallest}, got {text!r}")
        return width, height

    parse.__name__ = "size"
    return parse


#: The render options every command that renders takes as flags, with their help.
RENDER_FLAGS = {
    "recursion_depth": ("--recursion-depth", "N", "reflection recursion limit r (0: none)"),
    "shadow_epsilon": ("--shadow-epsilon", "E", "t_min of shadow rays (0 shows acne)"),
    "reflection_epsilon": ("--reflection-epsilon", "E", "t_min of reflection rays"),
}


def add_render_flags(parser: argparse.ArgumentParser, interval_help: str | None = None) -> None:
    """``--size``, ``--recursion-depth``, the two epsilons, ``--interval``, the chapters' models, the camera."""
    from .interval import Interval
    from .options import Lighting

    parser.add_argument("--size", metavar="WxH", type=parse_size, help="canvas size in pixels, e.g. 600x600")
    for name, (flag, metavar, text) in RENDER_FLAGS.items():
        parser.add_argument(flag, metavar=metavar, type=option_value(name), help=text)
    parser.add_argument(
        "--interval",
        choices=[i.value for i in Interval],
        help=interval_help or "closed: t in [t_min, t_max] as the listing; open: t_min < t < t_max as the demos",
    )
    parser.add_argument(
        "--lighting",
        choices=[m.value for m in Lighting],
        help="none: flat colours (chapter 2); diffuse: no highlights (listing 3-1); specular: with highlights (3-2)",
    )
    parser.add_argument(
        "--shadows",
        action=argparse.BooleanOptionalAction,
        help="whether lit points check for shadows (listing 4.3) or not (chapter 3)",
    )
    parser.add_argument(
        "--camera-position", metavar="X,Y,Z", type=finite_numbers(3), help="where the camera is (listing 5-1)"
    )
    parser.add_argument(
        "--camera-rotation",
        metavar="R11,...,R33",
        type=camera_rotation,
        help="the camera's rotation matrix, 9 numbers row by row, e.g. 0,0,1,0,1,0,-1,0,0 (listing 5-1)",
    )


def finite_numbers(count: int):
    """An argument type: ``count`` finite numbers separated by commas, as a tuple of floats."""

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        try:
            values = tuple(float(part) for part in parts)
        except ValueError:
            values = ()
        if len(parts) != count or len(values) != count or not all(math.isfinite(v) for v in values):
            raise argparse.ArgumentTypeError(f"must be {count} finite numbers separated by commas, got {text!r}")
        return values

    parse.__name__ = "numbers"
    return parse


def camera_rotation(text: str) -> tuple[tuple[float, float, float], ...]:
    """``--camera-rotation``: 9 numbers, row by row, that the scene file would accept as ``[camera] rotation``."""
    from .scenefile import rotation_problem

    values = finite_numbers(9)(text)
    rows = (values[0:3], values[3:6], values[6:9])
    problem = rotation_problem(rows)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return rows


def scene_from_flags(scene, args):
    """``scene`` with the camera of ``--camera-position`` and ``--camera-rotation`` where given."""
    from dataclasses import replace

    changes = {"camera_position": args.camera_position, "camera_rotation": args.camera_rotation}
    return replace(scene, **{name: value for name, value in changes.items() if value is not None})


def options_from_flags(scene, args):
    """The render options of ``scene`` with the flags of :func:`add_render_flags` over its defaults."""
    from .options import resolve_options

    width, height = args.size if args.size else (None, None)
    flags = {name: getattr(args, name) for name in (*RENDER_FLAGS, "interval", "lighting", "shadows")}
    return resolve_options(scene, width=width, height=height, **flags)
