"""Scene files: TOML in, a validated :class:`~cgfs.scene.Scene` out.

The format mirrors the book's ``sphere { ... }`` / ``light { ... }`` notation;
``docs/scene-format.md`` is its reference.  Every problem is reported as one
:class:`~cgfs.errors.SceneError` whose message names the file, the table, the
key and what is wrong, e.g.::

    scenes/bad.toml: [[sphere]] 2, key 'radius': must be > 0, got -1
"""

from __future__ import annotations

import math
import numbers
import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .errors import SceneError
from .interval import Interval
from .options import LIMITS, Lighting, huge_integer
from .scene import (
    IDENTITY,
    NO_SPECULAR,
    AmbientLight,
    DirectionalLight,
    Light,
    PointLight,
    RenderDefaults,
    Scene,
    Sphere,
)
from .tomltable import TomlTable, parse_toml

#: Largest Phong exponent accepted: far beyond any visible difference, and
#: small enough that pow() of a cosine rounded just above 1 cannot overflow.
MAX_SPECULAR = 1e6
#: Largest scene file read.  The chapter's scenes are under 2 KB; a file of
#: thousands of spheres is still far below this.
MAX_SCENE_BYTES = 16 * 1024 * 1024
#: Smallest radius accepted, absolutely: its square must not underflow, or
#: the normal ``P - C`` of a hit can come out as the zero vector.
MIN_RADIUS = 1e-100
#: Smallest radius accepted relative to the scene's extent (the farthest
#: sphere surface or the camera from the origin).  float64 places a point to
#: about 1e-16 of its magnitude; a sphere far smaller than that is hit at its
#: centre, where the normal has no direction.
MIN_RADIUS_SHARE = 1e-9
#: How far a camera rotation's rows may be from unit length and from perpendicular.  The camera
#: demo writes 1/sqrt(2) as 0.7071 (rows of length 0.99998); its matrix is used as written.
ROTATION_TOLERANCE = 1e-3

_TOP_KEYS = ("background", "canvas", "viewport", "camera", "render", "sphere", "light")
_SPHERE_KEYS = ("center", "radius", "color", "specular", "reflective")
_LIGHT_KEYS = {
    "ambient": ("type", "intensity"),
    "point": ("type", "intensity", "position"),
    "directional": ("type", "intensity", "direction"),
}


def load_scene(path: str | Path) -> Scene:
    """Read and validate the scene file at ``path``.

    Only regular files are read (not devices or FIFOs), and at most
    :data:`MAX_SCENE_BYTES` of them.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise SceneError(f"load_scene needs a file path, got {_kind(path)}")
    path = Path(path)
    raw = _read_scene_bytes(path)
    return scene_from_dict(_parse_toml(raw, str(path)), source=str(path), name=path.stem)


def loads_scene(text: str | bytes, name: str = "scene") -> Scene:
    """Validate a scene given as TOML text (``source`` in errors is ``<string>``).

    ``bytes`` are read as UTF-8.
    """
    if not isinstance(text, (str, bytes)):
        raise SceneError(f"<string>: loads_scene needs TOML text (a str), got {_kind(text)}")
    raw = text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass")
    return scene_from_dict(_parse_toml(raw, "<string>"), source="<string>", name=name)


def _read_scene_bytes(path: Path) -> bytes:
    try:
        info = path.stat()
        if stat.S_ISDIR(info.st_mode):
            raise SceneError(f"{path}: is a directory, not a scene file")
        if not stat.S_ISREG(info.st_mode):
            raise SceneError(f"{path}: is {_file_kind(info.st_mode)}, not a scene file (a regular .toml file)")
        if info.st_size > MAX_SCENE_BYTES:
            raise SceneError(f"{path}: is {info.st_size:,} bytes; a scene file may have at most {MAX_SCENE_BYTES:,}")
        with path.open("rb") as f:
            raw = f.read(MAX_SCENE_BYTES + 1)
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except OSError as exc:
        raise SceneError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_SCENE_BYTES:  # it grew while being read
        raise SceneError(f"{path}: a scene file may have at most {MAX_SCENE_BYTES:,} bytes")
    return raw


def _parse_toml(raw: bytes, source: str) -> dict:
    """A scene file's bytes as a dict, or a one-line :class:`SceneError` (:func:`cgfs.tomltable.parse_toml`)."""
    return parse_toml(raw, source, SceneError, "scene file")


def _file_kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def scene_from_dict(data: Mapping[str, Any], source: str = "<dict>", name: str = "scene") -> Scene:
    """Validate a parsed scene table and build the :class:`Scene`."""
    if not isinstance(data, Mapping):
        raise SceneError(f"{source}: a scene must be a table (a dict of its keys), got {_kind(data)}")
    top = _Table(data, source, None)
    top.check_keys(_TOP_KEYS)

    canvas = top.subtable("canvas", ("width", "height"))
    viewport = top.subtable("viewport", ("width", "height", "distance"))
    camera = top.subtable("camera", ("position", "rotation"))
    render = top.subtable(
        "render", ("recursion_depth", "shadow_epsilon", "reflection_epsilon", "interval", "lighting", "shadows")
    )

    scene = Scene(
        spheres=tuple(_sphere(t) for t in top.array_of_tables("sphere")),
        lights=tuple(_light(t) for t in top.array_of_tables("light")),
        background=top.color("background", default=(255.0, 255.0, 255.0)),
        canvas_width=canvas.option("width", "width", default=600),
        canvas_height=canvas.option("height", "height", default=600),
        viewport_width=viewport.positive("width", default=1.0),
        viewport_height=viewport.positive("height", default=1.0),
        projection_distance=viewport.positive("distance", default=1.0),
        camera_position=camera.vector("position", default=(0.0, 0.0, 0.0)),
        camera_rotation=camera.rotation("rotation", default=IDENTITY),
        render=RenderDefaults(
            recursion_depth=render.option("recursion_depth", "recursion_depth", default=None),
            shadow_epsilon=render.option("shadow_epsilon", "shadow_epsilon", default=None),
            reflection_epsilon=render.option("reflection_epsilon", "reflection_epsilon", default=None),
            interval=render.choice("interval", [i.value for i in Interval], default=None),
            lighting=render.choice("lighting", [m.value for m in Lighting], default=None),
            shadows=render.boolean("shadows", default=None),
        ),
        name=name,
    )
    _check_radii(top, scene)
    return scene


def check_scene(scene: Scene) -> Scene:
    """Apply the scene file's rules to a :class:`Scene` built in Python; returns it unchanged.

    Errors name the source ``<Scene>`` and the table as a scene file would,
    e.g. ``<Scene>: [[sphere]] 1, key 'radius': must be > 0, got 0``.
    """
    if not isinstance(scene, Scene):
        hint = f"; read a scene file with cgfs.load_scene({str(scene)!r})" if isinstance(scene, (str, Path)) else ""
        raise SceneError(f"expected a cgfs Scene (from cgfs.load_scene or cgfs.Scene), got {_kind(scene)}{hint}")
    try:
        data = _scene_as_dict(scene)
    except (TypeError, AttributeError, KeyError) as exc:
        raise SceneError(f"<Scene>: malformed scene object ({exc})") from None
    scene_from_dict(data, source="<Scene>", name=scene.name)
    return scene


def _scene_as_dict(scene: Scene) -> dict:
    """A :class:`Scene` as the dict a scene file would parse to (for :func:`check_scene`)."""
    kinds = {AmbientLight: "ambient", PointLight: "point", DirectionalLight: "directional"}
    fields = {"point": "position", "directional": "direction"}
    lights = []
    for light in scene.lights:
        kind = kinds.get(type(light))
        if kind is None:
            lights.append({"type": type(light).__name__})
            continue
        entry = {"type": kind, "intensity": light.intensity}
        if kind in fields:
            entry[fields[kind]] = getattr(light, fields[kind])
        lights.append(entry)
    render = {k: v for k, v in vars(scene.render).items() if v is not None}
    return {
        "background": scene.background,
        "canvas": {"width": scene.canvas_width, "height": scene.canvas_height},
        "viewport": {
            "width": scene.viewport_width,
            "height": scene.viewport_height,
            "distance": scene.projection_distance,
        },
        "camera": {"position": scene.camera_position, "rotation": scene.camera_rotation},
        "render": render,
        "sphere": [vars(s) if isinstance(s, Sphere) else s for s in scene.spheres],
        "light": lights,
    }


def _sphere(t: _Table) -> Sphere:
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


def _light(t: _Table) -> Light:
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


def _check_radii(top: _Table, scene: Scene) -> None:
    """Refuse spheres too small for float64 to hit anywhere but at their centre."""
    extent = max([math.hypot(*scene.camera_position)] + [math.hypot(*s.center) + s.radius for s in scene.spheres])
    smallest = max(MIN_RADIUS, MIN_RADIUS_SHARE * extent)
    for i, sphere in enumerate(scene.spheres, start=1):
        if sphere.radius < smallest:
            where = _Table({}, top.source, f"[[sphere]] {i}")
            where.fail(
                "radius",
                f"{sphere.radius:g} is too small to render in float64 for a scene that reaches {extent:g} "
                f"from the origin (at least {smallest:g})",
            )


_MISSING = object()


class _Table(TomlTable):
    """One TOML table of a scene file plus where it sits, for error messages."""

    error = SceneError

    def subtable(self, key: str, allowed) -> _Table:
        value = self.data.get(key, {})
        if not isinstance(value, Mapping):
            self.fail(key, f"must be a table [{key}], got {_kind(value)}")
        table = _Table(value, self.source, f"[{key}]")
        table.check_keys(allowed)
        return table

    def array_of_tables(self, key: str) -> list[_Table]:
        value = self.data.get(key, [])
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, Mapping) for v in value):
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

    def _finite(self, key: str, value, wrong_kind: str, not_finite: str) -> float:
        """``value`` as a finite float, or a one-line error about ``key``."""
        if not _is_number(value):
            self.fail(key, f"{wrong_kind}, got {_kind(value)}")
        try:
            number = float(value)
        except OverflowError:  # an integer literal beyond the float range, e.g. 1 followed by 400 zeros
            self.fail(key, f"{not_finite}, got {_kind(value)}, too large for a float")
        if not math.isfinite(number):
            self.fail(key, f"{not_finite}, got {value!r}")
        return number

    def number(self, key: str, default=_MISSING) -> float:
        value = self._get(key, default)
        if value is _MISSING:
            return default
        return self._finite(key, value, "must be a number", "must be a finite number")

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

    def option(self, key: str, option: str, default=_MISSING):
        """A value that sets the render option ``option``, checked by that option's :data:`LIMITS` rule."""
        value = self._get(key, default)
        if value is _MISSING:
            return default
        problem = LIMITS[option].problem(value)
        if problem:
            self.fail(key, problem)
        return int(value) if LIMITS[option].whole else float(value)

    def boolean(self, key: str, default=_MISSING):
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if not isinstance(value, bool):
            self.fail(key, f"must be true or false, got {_kind(value)}")
        return value

    def choice(self, key: str, choices, default=_MISSING):
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if not isinstance(value, str) or value not in choices:
            options = ", ".join(repr(c) for c in choices)
            self.fail(key, f"must be one of {options}, got {_kind(value)}")
        return value

    # ---- vectors ----

    def vector(self, key: str, default=_MISSING) -> tuple[float, float, float]:
        value = self._get(key, default)
        if value is _MISSING:
            return default
        return self._three_numbers(key, value)

    def _three_numbers(self, key: str, value, part: str = "") -> tuple[float, float, float]:
        """``value`` as 3 finite floats; ``part`` (e.g. ``"row 2"``) names the part of ``key`` it is."""
        must = f"{part} must" if part else "must"
        if not _is_triple(value):
            self.fail(key, f"{must} be a list of 3 numbers, got {_kind(value)}")
        components = []
        for v in value:
            if not _is_number(v):
                self.fail(key, f"{must} be a list of 3 numbers, got an element that is {_kind(v)}")
            components.append(self._finite(key, v, f"{must} be a list of 3 numbers", f"{must} hold finite numbers"))
        return tuple(components)

    def rotation(self, key: str, default=_MISSING) -> tuple:
        """A camera rotation: 3 rows of 3 finite numbers, orthonormal to :data:`ROTATION_TOLERANCE`, not a mirror."""
        value = self._get(key, default)
        if value is _MISSING:
            return default
        if not _is_triple(value):
            self.fail(key, f"must be a list of 3 rows of 3 numbers, got {_kind(value)}")
        rows = tuple(self._three_numbers(key, row, f"row {i}") for i, row in enumerate(value, start=1))
        problem = rotation_problem(rows)
        if problem:
            self.fail(key, problem)
        return rows

    def color(self, key: str, default=_MISSING) -> tuple[float, float, float]:
        value = self.vector(key, default)
        if any(not 0 <= c <= 255 for c in value):
            self.fail(key, f"colour channels must be in 0..255, got {[_num(c) for c in value]}")
        return value


def rotation_problem(rows) -> str | None:
    """``None`` when 3 rows of 3 finite floats are a camera rotation, else what is wrong: ``"must be ..."``.

    Rows of length 1 and at right angles to within :data:`ROTATION_TOLERANCE`
    (Mitsuba's sensor accepts the same), and a positive determinant (not a mirror).
    """
    for i in range(3):
        for j in range(i, 3):
            product = sum(a * b for a, b in zip(rows[i], rows[j]))
            if abs(product - (1.0 if i == j else 0.0)) > ROTATION_TOLERANCE:
                problem = (
                    f"row {i + 1} has length {math.sqrt(product):.6g}"
                    if i == j
                    else f"rows {i + 1} and {j + 1} are not perpendicular (dot product {product:.6g})"
                )
                return (f"must be a rotation matrix, rows of length 1 and at right angles to within "
                        f"{ROTATION_TOLERANCE:g}: {problem}")
    (a, b, c), (d, e, f), (g, h, k) = rows
    if a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g) < 0:
        return "must be a rotation, not a mirror (its determinant is negative)"
    return None


def _is_triple(value) -> bool:
    """A list-like of 3 (not a string or a table)."""
    return not isinstance(value, (str, bytes, Mapping)) and hasattr(value, "__len__") and len(value) == 3


def _is_number(value) -> bool:
    """Python and numpy integers and reals count; booleans do not."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _kind(value) -> str:
    """A short description of a TOML value, for 'got ...' in messages."""
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}" if len(value) <= 40 else f"a string of {len(value)} characters"
    if isinstance(value, bytes):
        return "bytes"
    if value is None:
        return "None"
    if huge_integer(value):
        return huge_integer(value)
    if _is_number(value):
        return f"the number {_num(value)}"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    if isinstance(value, Mapping):
        return "a table"
    return type(value).__name__


def _num(x: float):
    """A number as written in a scene file: 2 rather than 2.0."""
    return int(x) if isinstance(x, float) and x.is_integer() else x
