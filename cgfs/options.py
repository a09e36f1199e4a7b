"""Render options: the one object every backend, the reference and the CLI share.

Precedence, lowest first: the project defaults below, the scene file's
``[render]`` and ``[canvas]`` tables, then explicit overrides (command-line
flags or keyword arguments).  :func:`resolve_options` applies it.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields
from enum import Enum

from .errors import OptionsError
from .interval import Interval
from .scene import Scene

#: Largest canvas side accepted; beyond it a typo is likelier than intent.
MAX_CANVAS_SIDE = 16384
#: Deepest reflection recursion accepted (the chapter suggests 3).
MAX_RECURSION_DEPTH = 100


@dataclass(frozen=True)
class Limit:
    """The values a numeric setting accepts: the one rule the scene file, the API and the CLI apply.

    ``whole`` settings take integers only; the others take any finite real.
    Both bounds are inclusive.  numpy scalars count as numbers; booleans do not.
    """

    low: float
    high: float = math.inf
    whole: bool = False

    def describe(self) -> str:
        kind = "a whole number" if self.whole else "a finite number"
        if self.high == math.inf:
            return f"{kind} >= {_plain(self.low)}"
        return f"{kind} from {_plain(self.low)} to {_plain(self.high)}"

    def problem(self, value) -> str | None:
        """``None`` when ``value`` is accepted, else what is wrong: ``"must be ..., got ..."``."""
        wanted = numbers.Integral if self.whole else numbers.Real
        ok = isinstance(value, wanted) and not isinstance(value, bool)
        if ok and not self.whole:
            try:
                ok = math.isfinite(value)
            except OverflowError:  # an integer beyond the float range
                ok = False
        if ok and self.low <= value <= self.high:
            return None
        return f"must be {self.describe()}, got {_shown(value)}"

    def convert(self, value, where: str, error=OptionsError):
        """``value`` as ``int`` or ``float`` if accepted; else ``error("where: must be ...")``."""
        problem = self.problem(value)
        if problem:
            raise error(f"{where}: {problem}")
        return int(value) if self.whole else float(value)


#: The accepted range of every numeric render option, by field name.
LIMITS = {
    "width": Limit(1, MAX_CANVAS_SIDE, whole=True),
    "height": Limit(1, MAX_CANVAS_SIDE, whole=True),
    "recursion_depth": Limit(0, MAX_RECURSION_DEPTH, whole=True),
    "shadow_epsilon": Limit(0.0),
    "reflection_epsilon": Limit(0.0),
}


class Lighting(str, Enum):
    """Which light model shades a hit: the chapters' three steps."""

    NONE = "none"  #: chapter 2: the sphere's own colour, unlit (listing 2-4)
    DIFFUSE = "diffuse"  #: chapter 3, listing 3-1: ambient and diffuse; no sphere has a highlight
    SPECULAR = "specular"  #: chapter 3, listing 3-2 on: diffuse and the spheres' specular highlights


@dataclass(frozen=True)
class RenderOptions:
    """How to render a scene.

    Parameters
    ----------
    width, height : int
        Canvas size in pixels (``Cw``, ``Ch``).
    recursion_depth : int
        The reflection limit ``r`` of listing 4.4; 0 draws no reflections.
    shadow_epsilon : float
        ``t_min`` of shadow rays (listing 4.3).  0 shows shadow acne.
    reflection_epsilon : float
        ``t_min`` of reflection rays (listing 4.4).
    interval : Interval or str
        ``"closed"`` (the listing's ``[t_min, t_max]``) or ``"open"`` (the
        demos' strict comparisons).
    lighting : Lighting or str
        ``"none"`` (chapter 2: flat colours; no lights, shadows or
        reflections), ``"diffuse"`` (listing 3-1: highlights off) or
        ``"specular"`` (listing 3-2 and later).
    shadows : bool
        Whether ComputeLighting checks for shadows (listing 4.3) or not
        (listing 3-2).

    Every numeric field must lie in its :data:`LIMITS` range.
    """

    width: int = 600
    height: int = 600
    recursion_depth: int = 3
    shadow_epsilon: float = 0.001
    reflection_epsilon: float = 0.001
    interval: Interval = Interval.CLOSED
    lighting: Lighting = Lighting.SPECULAR
    shadows: bool = True

    def __post_init__(self):
        for name, limit in LIMITS.items():
            object.__setattr__(self, name, limit.convert(getattr(self, name), f"option {name}"))
        object.__setattr__(self, "interval", parse_choice(Interval, self.interval, "option interval"))
        object.__setattr__(self, "lighting", parse_choice(Lighting, self.lighting, "option lighting"))
        if not isinstance(self.shadows, bool):
            raise OptionsError(f"option shadows: must be True or False, got {_shown(self.shadows)}")


def parse_choice(kind: type[Enum], value, where: str):
    """``value`` (a member of the enum ``kind`` or its string) as that member, else a one-line error."""
    try:
        return kind(value)
    except ValueError:
        choices = ", ".join(repr(member.value) for member in kind)
        raise OptionsError(f"{where}: must be one of {choices}, got {_shown(value)}") from None


def resolve_options(scene: Scene, **overrides) -> RenderOptions:
    """The options for rendering ``scene``: defaults < scene file < ``overrides``.

    ``overrides`` takes any :class:`RenderOptions` field; a value of ``None``
    means "not given" and leaves the lower layer in force.
    """
    if not isinstance(scene, Scene):
        raise OptionsError(f"resolve_options needs a cgfs Scene, got {type(scene).__name__}")
    known = {f.name for f in fields(RenderOptions)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise OptionsError(f"unknown render option {unknown[0]!r}; known: {', '.join(sorted(known))}")
    layers = {"width": scene.canvas_width, "height": scene.canvas_height}
    for f in fields(scene.render):
        value = getattr(scene.render, f.name)
        if value is not None:
            layers[f.name] = value
    layers.update({k: v for k, v in overrides.items() if v is not None})
    return RenderOptions(**layers)


def huge_integer(value) -> str | None:
    """``"a whole number of N digits"`` for an integer too long to show, else ``None``."""
    if isinstance(value, numbers.Integral) and not -(10**20) < value < 10**20:
        return f"a whole number of {len(str(abs(int(value))))} digits"
    return None


def _plain(x) -> str:
    """A bound as a person writes it: 0 rather than 0.0."""
    return str(int(x)) if float(x).is_integer() else repr(x)


def _shown(value) -> str:
    """A rejected value for a message, short even when it is a huge integer or a long string."""
    huge = huge_integer(value)
    if huge:
        return huge
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
