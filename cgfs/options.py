"""Render options: the one object every backend, the reference and the CLI share.

Precedence, lowest first: the project defaults below, the scene file's
``[render]`` and ``[canvas]`` tables, then explicit overrides (command-line
flags or keyword arguments).  :func:`resolve_options` applies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .errors import OptionsError
from .interval import Interval
from .scene import Scene

#: Largest canvas side accepted; beyond it a typo is likelier than intent.
MAX_CANVAS_SIDE = 16384
#: Deepest reflection recursion accepted (the chapter suggests 3).
MAX_RECURSION_DEPTH = 100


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
    """

    width: int = 600
    height: int = 600
    recursion_depth: int = 3
    shadow_epsilon: float = 0.001
    reflection_epsilon: float = 0.001
    interval: Interval = Interval.CLOSED

    def __post_init__(self):
        for name in ("width", "height"):
            value = getattr(self, name)
            if not _is_int(value) or not 1 <= value <= MAX_CANVAS_SIDE:
                raise OptionsError(
                    f"option {name}: must be a whole number from 1 to {MAX_CANVAS_SIDE}, got {value!r}"
                )
        depth = self.recursion_depth
        if not _is_int(depth) or not 0 <= depth <= MAX_RECURSION_DEPTH:
            raise OptionsError(
                f"option recursion_depth: must be a whole number from 0 to {MAX_RECURSION_DEPTH}, got {depth!r}"
            )
        for name in ("shadow_epsilon", "reflection_epsilon"):
            value = getattr(self, name)
            if not _is_real(value) or not math.isfinite(value) or value < 0:
                raise OptionsError(f"option {name}: must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        object.__setattr__(self, "interval", parse_interval(self.interval, "option interval"))


def parse_interval(value, where: str) -> Interval:
    """``"closed"``/``"open"`` (or an :class:`Interval`) as an :class:`Interval`."""
    try:
        return Interval(value)
    except ValueError:
        choices = ", ".join(repr(i.value) for i in Interval)
        raise OptionsError(f"{where}: must be one of {choices}, got {value!r}") from None


def resolve_options(scene: Scene, **overrides) -> RenderOptions:
    """The options for rendering ``scene``: defaults < scene file < ``overrides``.

    ``overrides`` takes any :class:`RenderOptions` field; a value of ``None``
    means "not given" and leaves the lower layer in force.
    """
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


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_real(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)
