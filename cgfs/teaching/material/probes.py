"""Probes: the registry a chapter's ``probes.py`` fills with direct-call inputs.

A probe is a named function that returns :class:`Case` values: the arguments
of one call of a contract function, the scene and options it runs in, and
where it is in plain words.  The exercises' manifests refer to probes by
``(function, name)``; expected answers are computed by the checker, not
written in the probe.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ...errors import CgfsError
from ...options import RenderOptions
from ...scene import Scene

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
