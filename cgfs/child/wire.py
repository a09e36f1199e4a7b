"""Scenes, options and tasks as JSON, the only form in which they reach the child.

The request is JSON, not pickle: the child unpickles nothing and so needs no
class of the trusted side.  Values of the student API's frozen dataclasses
(:class:`~cgfs.scene.Scene`, :class:`~cgfs.scene.Sphere`, the lights,
:class:`~cgfs.options.RenderOptions`) are written with their type name and
fields, so a field added to one of them travels without a change here.  Lists
come back as tuples, as the student API has them.  Floats survive exactly:
``json`` writes ``repr``, which round-trips every float64 (infinity included,
as ``Infinity``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, is_dataclass

from ..interval import Interval
from ..options import RenderOptions
from ..scene import AmbientLight, DirectionalLight, PointLight, RenderDefaults, Scene, Sphere

_TYPES = {cls.__name__: cls for cls in (Scene, Sphere, AmbientLight, PointLight, DirectionalLight, RenderDefaults,
                                        RenderOptions)}


@dataclass(frozen=True)
class SphereRef:
    """An argument that is the scene's sphere number ``index`` (resolved in the child)."""

    index: int


@dataclass(frozen=True)
class Task:
    """One thing to compute with a submission's functions.

    ``kind`` is ``"call"`` (``function`` on ``args``), ``"render"`` (the
    listings' main loop at ``options``' size) or ``"trace"`` (every recorded
    listing call for ``pixel``, see :mod:`cgfs.child.record`).  ``target`` is
    the one function that is the student's (the rest are the reference's), or
    ``None`` for the student's whole pipeline.
    """

    id: str
    kind: str
    scene: Scene
    options: RenderOptions
    target: str | None = None
    function: str | None = None
    args: tuple = ()
    pixel: tuple[int, int] | None = None


def to_wire(value):
    """``value`` (student-API values, tuples, numbers, text) as JSON data."""
    if isinstance(value, Interval):
        return {"$interval": value.value}
    if isinstance(value, SphereRef):
        return {"$sphere": value.index}
    if is_dataclass(value) and type(value).__name__ in _TYPES:
        return {"$type": type(value).__name__, **{f.name: to_wire(getattr(value, f.name)) for f in fields(value)}}
    if isinstance(value, (tuple, list)):
        return [to_wire(v) for v in value]
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"{type(value).__name__} cannot be sent to the child")


def from_wire(data):
    """The inverse of :func:`to_wire`."""
    if isinstance(data, list):
        return tuple(from_wire(v) for v in data)
    if isinstance(data, dict):
        if "$interval" in data:
            return Interval(data["$interval"])
        if "$sphere" in data:
            return SphereRef(data["$sphere"])
        cls = _TYPES[data["$type"]]
        return cls(**{k: from_wire(v) for k, v in data.items() if k != "$type"})
    return data


def tasks_to_wire(tasks: list[Task]) -> dict:
    """``tasks`` as JSON data, each scene and set of options written once."""
    scenes: list = []
    options: list = []

    def index(table: list, value) -> int:
        for k, known in enumerate(table):
            if known is value or known == value:
                return k
        table.append(value)
        return len(table) - 1

    rows = [
        {
            "id": t.id,
            "kind": t.kind,
            "scene": index(scenes, t.scene),
            "options": index(options, t.options),
            "target": t.target,
            "function": t.function,
            "args": to_wire(t.args),
            "pixel": list(t.pixel) if t.pixel is not None else None,
        }
        for t in tasks
    ]
    return {"scenes": [to_wire(s) for s in scenes], "options": [to_wire(o) for o in options], "tasks": rows}


def tasks_from_wire(data: dict) -> list[Task]:
    """The inverse of :func:`tasks_to_wire`."""
    scenes = [from_wire(s) for s in data["scenes"]]
    options = [from_wire(o) for o in data["options"]]
    return [
        Task(
            row["id"],
            row["kind"],
            scenes[row["scene"]],
            options[row["options"]],
            row["target"],
            row["function"],
            from_wire(row["args"]),
            tuple(row["pixel"]) if row["pixel"] is not None else None,
        )
        for row in data["tasks"]
    ]
