"""Probes: the registry a chapter's ``probes.py`` fills with direct-call inputs, and the kit it writes them with.

A probe is a named function that returns :class:`Case` values: the arguments
of one call of a contract function, the scene and options it runs in, and
where it is in plain words.  The exercises' manifests refer to probes by
``(function, name)``; expected answers are computed by the checker, not
written in the probe.

The kit (the second half of this module) is what every chapter's probes are
written with, and what a course adding a chapter writes its own with
(docs/teaching.md, "Adding a chapter")::

    from cgfs.teaching.material import probes as kit

    library = kit.ProbeLibrary()

    @library.probe("intersect_ray_sphere", "roots")
    def roots():
        ball = kit.sphere((0, 0, 5))
        return [kit.Case(((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), ball), kit.scene([ball]), where="a ray at its centre")]
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ...child.wire import SphereRef
from ...errors import CgfsError
from ...options import RenderOptions
from ...scene import NO_SPECULAR, Scene, Sphere
from ...scenefile import load_scene
from ...vector import add, length, scale, subtract

#: Options of the probe calls that do not set their own: the canvas a probe's pixels are on.
PROBE_OPTIONS = RenderOptions(width=64, height=64)


class ProbeError(CgfsError):
    """A probe cannot build its cases: its scene no longer holds what the probe looks for."""


@dataclass(frozen=True)
class Case:
    """One call: ``args`` as the contract function takes them (without scene and options)."""

    args: tuple
    scene: Scene
    options: RenderOptions | None = None  #: None: :data:`PROBE_OPTIONS`
    where: str = ""


class ProbeLibrary:
    """Probes by ``(function, name)``; each is built once, when first used."""

    def __init__(self):
        self._builders: dict[tuple[str, str], Callable[[], list[Case]]] = {}
        self._built: dict[tuple[str, str], list[Case]] = {}

    def probe(self, function: str, name: str):
        """Decorator: register a builder of :class:`Case` lists as probe ``name`` of ``function``."""

        def register(builder):
            key = (function, name)
            if key in self._builders:
                raise ValueError(f"probe {function}.{name} is defined twice")
            self._builders[key] = builder
            return builder

        return register

    def names(self, function: str | None = None) -> list[tuple[str, str]]:
        """The registered ``(function, name)`` pairs, optionally of one function."""
        return [key for key in self._builders if function is None or key[0] == function]

    def cases(self, function: str, name: str) -> list[Case]:
        """The cases of probe ``name`` of ``function``; ``KeyError`` if there is none."""
        key = (function, name)
        if key not in self._built:
            self._built[key] = list(self._builders[key]())
        return self._built[key]


# ---- The kit ----

INF = math.inf
ORIGIN = (0.0, 0.0, 0.0)
#: The background of :func:`scene`: dark, and no sphere's colour, so a ray that misses is seen.
BACKGROUND = (10.0, 20.0, 30.0)


def sphere(center, radius=1.0, color=(200.0, 100.0, 50.0), specular=NO_SPECULAR, reflective=0.0) -> Sphere:
    """A sphere from plain numbers (ints welcome); by default orange, matte and not a mirror."""
    return Sphere(tuple(map(float, center)), float(radius), tuple(map(float, color)), float(specular),
                  float(reflective))  # fmt: skip


def scene(spheres=(), lights=(), background=BACKGROUND, **viewport) -> Scene:
    """A scene of ``spheres`` and ``lights``; ``viewport`` sets the viewport, canvas or camera fields."""
    return Scene(spheres=tuple(spheres), lights=tuple(lights), background=background, **viewport)


def scene_beside(probes_file: str, name: str) -> Scene:
    """The scene ``name`` of the chapter whose ``probes.py`` is ``probes_file`` (pass ``__file__``)."""
    return load_scene(Path(probes_file).resolve().parent / "scenes" / f"{name}.toml")


def largest_sphere(scene: Scene) -> SphereRef:
    """A reference to the scene's largest sphere (a demo's ground), whatever its place in the scene file."""
    return SphereRef(max(range(len(scene.spheres)), key=lambda k: scene.spheres[k].radius))


def surface(scene: Scene, O, D, hit) -> tuple:
    """``(P, N, V, sphere)`` where the ray ``O + t D`` meets ``hit = (sphere, t)``, as TraceRay computes them.

    ``hit`` is what the chapter's own search for the nearest sphere returned;
    :class:`ProbeError` where it found none.
    """
    found, t = hit
    if found is None:
        raise ProbeError(f"probe ray {D} meets nothing in {scene.name}")
    P = add(O, scale(t, D))
    N = subtract(P, found.center)
    N = scale(1.0 / length(N), N)
    return P, N, scale(-1.0, D), found


def vec(v) -> str:
    """A vector as a probe's description writes it: ``(0.5, 1, -2.25)``, 4 significant digits."""
    return "(" + ", ".join(f"{c:.4g}" for c in v) + ")"
