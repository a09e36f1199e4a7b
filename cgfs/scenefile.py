"""Scene files: TOML in, a validated :class:`~cgfs.scene.Scene` out.

The format mirrors the book's ``sphere { ... }`` / ``light { ... }`` notation;
``docs/scene-format.md`` is its reference.  Every problem is reported as one
:class:`~cgfs.errors.SceneError` whose message names the file, the table, the
key and what is wrong, e.g.::

    scenes/bad.toml: [[sphere]] 2, key 'radius': must be > 0, got -1
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path
from typing import Any

from .errors import SceneError
from .interval import Interval
from .options import MAX_CANVAS_SIDE, MAX_RECURSION_DEPTH
from .scene import (
    NO_SPECULAR,
    AmbientLight,
    DirectionalLight,
    Light,
    PointLight,
    RenderDefaults,
    Scene,
    Sphere,
)

#: Largest Phong exponent accepted: far beyond any visible difference, and
#: small enough that pow() of a cosine rounded just above 1 cannot overflow.
MAX_SPECULAR = 1e6

_TOP_KEYS = ("background", "canvas", "viewport", "camera", "render", "sphere", "light")
_SPHERE_KEYS = ("center", "radius", "color", "specular", "reflective")
_LIGHT_KEYS = {
    "ambient": ("type", "intensity"),
    "point": ("type", "intensity", "position"),
    "directional": ("type", "intensity", "direction"),
}


def load_scene(path: str | Path) -> Scene:
    """Read and validate the scene file at ``path``."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except IsADirectoryError:
        raise SceneError(f"{path}: is a directory, not a scene file") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise SceneError(f"{path}: not a TOML scene file (not UTF-8 text)") from None
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{path}: not valid TOML: {exc}") from None
    return scene_from_dict(data, source=str(path), name=path.stem)


def loads_scene(text: str, name: str = "scene") -> Scene:
    """Validate a scene given as TOML text (``source`` in errors is ``<string>``)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"<string>: not valid TOML: {exc}") from None
    return scene_from_dict(data, source="<string>", name=name)


def scene_from_dict(data: dict[str, Any], source: str = "<dict>", name: str = "scene") -> Scene:
    """Validate a parsed scene table and build the :class:`Scene`."""
    top = _Table(data, source, None)
    top.check_keys(_TOP_KEYS)

    canvas = top.subtable("canvas", ("width", "height"))
    viewport = top.subtable("viewport", ("width", "height", "distance"))
    camera = top.subtable("camera", ("position",))
    render = top.subtable("render", ("recursion_depth", "shadow_epsilon", "reflection_epsilon", "interval"))

    return Scene(
        spheres=tuple(_sphere(t) for t in top.array_of_tables("sphere")),
        lights=tuple(_light(t) for t in top.array_of_tables("light")),
        background=top.color("background", default=(255.0, 255.0, 255.0)),
        canvas_width=canvas.integer("width", 1, MAX_CANVAS_SIDE, default=600),
        canvas_height=canvas.integer("height", 1, MAX_CANVAS_SIDE, default=600),
        viewport_width=viewport.positive("width", default=1.0),
        viewport_height=viewport.positive("height", default=1.0),
        projection_distance=viewport.positive("distance", default=1.0),
        camera_position=camera.vector("position", default=(0.0, 0.0, 0.0)),
        render=RenderDefaults(
            recursion_depth=render.integer("recursion_depth", 0, MAX_RECURSION_DEPTH, default=None),
            shadow_epsilon=render.non_negative("shadow_epsilon", default=None),
            reflection_epsilon=render.non_negative("reflection_epsilon", default=None),
            interval=render.choice("interval", [i.value for i in Interval], default=None),
        ),
        name=name,
    )


def _sphere(t: "_Table") -> Sphere:
    t.check_keys(_SPHERE_KEYS)
    specular = t.number("specular", default=NO_SPECULAR)
    if specular != NO_SPECULAR and not 0 <= specular <= MAX_SPECULAR:
        t.fail("specular", f"must be -1 (no highlight) or from 0 to {MAX_SPECULAR:g}, got {_num(specular)}")
    return Sphere(
        center=t.vector("center"),
        radius=t.positive("radius"),
        color=t.color("color"),
        specular=specular,
        reflective=t.number_in("reflective", 0.0, 1.0, default=0.0),
    )


def _light(t: "_Table") -> Light:
    kind = t.choice("type", list(_LIGHT_KEYS))
    t.check_keys(_LIGHT_KEYS[kind])
    intensity = t.non_negative("intensity")
    if kind == "ambient":
        return AmbientLight(intensity)
    if kind == "point":
        return PointLight(intensity, t.vector("position"))
    direction = t.vector("direction")
    if sum(c * c for c in direction) == 0:  # also catches lengths whose square underflows
        t.fail("direction", f"must not be the zero vector (a direction needs a length), got {list(direction)}")
    return DirectionalLight(intensity, direction)


_MISSING = object()


class _Table:
    """One TOML table plus where it sits, for error messages."""

    def __init__(self, data: Any, source: str, where: str | None):
        self.data = data
        self.source = source
        self.where = where  # e.g. "[canvas]" or "[[sphere]] 2"; None for the top level

    # ---- errors ----

    def _prefix(self, key: str | None = None) -> str:
        place = ", ".join(p for p in (self.where, f"key {key!r}" if key else None) if p)
        return f"{self.source}: {place}" if place else self.source

    def fail(self, key: str | None, message: str):
        raise SceneError(f"{self._prefix(key)}: {message}")

    # ---- structure ----

    def check_keys(self, allowed) -> None:
        for key in self.data:
            if key not in allowed:
                hint = difflib.get_close_matches(key, list(allowed), n=1)
                suggestion = f" (did you mean {hint[0]!r}?)" if hint else f"; allowed: {', '.join(allowed)}"
                raise SceneError(f"{self._prefix()}: unknown key {key!r}{suggestion}")

    def subtable(self, key: str, allowed) -> "_Table":
        value = self.data.get(key, {})
        if not isinstance(value, dict):
            self.fail(key, f"must be a table [{key}], got {_kind(value)}")
        table = _Table(value, self.source, f"[{key}]")
        table.check_keys(allowed)
        return table

    def array_of_tables(self, key: str) -> list["_Table"]:
        value = self.data.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            self.fail(key, f"must be written as [[{key}]] tables, got {_kind(value)}")
        return [_Table(v, self.source, f"[[{key}]] {i}") for i, v in enumerate(value, start=1)]

    def _get(self, key: str, default):
        value = self.data.get(key, _MISSING)
        if value is _MISSING:
            if default is _MISSING:
                self.fail(None, f"missing key {key!r}")
            return _MISSING
        return value

    # ---- scalars ----

    def number(self, key: str, default=_MISSING) -> float:
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, f"must be a number, got {_kind(value)}")
        if not math.isfinite(value):
            self.fail(key, f"must be a finite number, got {value!r}")
        return float(value)

    def positive(self, key: str, default=_MISSING) -> float:
        value = self.number(key, default)
        if value is not None and value <= 0:
            self.fail(key, f"must be > 0, got {_num(value)}")
        return value

    def non_negative(self, key: str, default=_MISSING) -> float:
        value = self.number(key, default)
        if value is not None and value < 0:
            self.fail(key, f"must be >= 0, got {_num(value)}")
        return value

    def number_in(self, key: str, low: float, high: float, default=_MISSING) -> float:
        value = self.number(key, default)
        if not low <= value <= high:
            self.fail(key, f"must be in [{_num(low)}, {_num(high)}], got {_num(value)}")
        return value

    def integer(self, key: str, low: int, high: int, default=_MISSING):
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(key, f"must be a whole number, got {_kind(value)}")
        if not low <= value <= high:
            self.fail(key, f"must be from {low} to {high}, got {value}")
        return value

    def choice(self, key: str, choices, default=_MISSING):
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if value not in choices or not isinstance(value, str):
            options = ", ".join(repr(c) for c in choices)
            self.fail(key, f"must be one of {options}, got {value!r}")
        return value

    # ---- vectors ----

    def vector(self, key: str, default=_MISSING) -> tuple[float, float, float]:
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if not isinstance(value, list) or len(value) != 3:
            self.fail(key, f"must be a list of 3 numbers, got {_kind(value)}")
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                self.fail(key, f"must be a list of 3 numbers, got an element that is {_kind(v)}")
            if not math.isfinite(v):
                self.fail(key, f"must hold finite numbers, got {v!r}")
        return (float(value[0]), float(value[1]), float(value[2]))

    def color(self, key: str, default=_MISSING) -> tuple[float, float, float]:
        value = self.vector(key, default)
        if any(not 0 <= c <= 255 for c in value):
            self.fail(key, f"colour channels must be in 0..255, got {[_num(c) for c in value]}")
        return value


def _kind(value) -> str:
    """A short description of a TOML value, for 'got ...' in messages."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, (int, float)):
        return f"the number {_num(value)}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def _num(x: float):
    """A number as written in a scene file: 2 rather than 2.0."""
    return int(x) if isinstance(x, float) and x.is_integer() else x
