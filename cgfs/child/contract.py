"""A chapter's contract: the functions a submission may define, their parameters and results.

The chapter declares it (``chapters/NN-name/chapter.toml``); the trusted side
sends it to the child with each request, so the child needs no chapter
material and no listing to know what it runs.
"""

from __future__ import annotations

from dataclasses import dataclass

#: The kinds of result a graded function has, as :mod:`cgfs.child.answers` writes them.
RESULT_KINDS = ("number", "vector", "roots", "hit", "ray")
#: Parameters that the child fills from the task's scene and options, not from its arguments.
CONTEXT = ("scene", "options")
#: The two functions every chapter's listings define, by which the child runs a whole pipeline:
#: ``render(scene, options)`` draws the float canvas, ``pixel_color(x, y, scene, options)`` is
#: the main loop's body, the colour seen through one canvas point.
RENDER = "render"
PIXEL = "pixel_color"


@dataclass(frozen=True)
class Function:
    """One graded function: its name, its parameters in order, the kind of its result."""

    name: str
    parameters: tuple[str, ...]
    result: str

    @property
    def signature(self) -> str:
        """``name(a, b, c)``, for messages."""
        return f"{self.name}({', '.join(self.parameters)})"

    @property
    def arguments(self) -> tuple[str, ...]:
        """The parameters a task gives values for: all but :data:`CONTEXT`."""
        return tuple(p for p in self.parameters if p not in CONTEXT)


@dataclass(frozen=True)
class Contract:
    """The graded functions of a chapter, in chapter order, and what the step-through records.

    ``recorded`` names the functions whose calls the step-through keeps: the
    graded ones and any others of the listings that a pixel's call tree shows
    (``canvas_to_viewport``); ``signatures`` has the parameters of those.
    ``earlier`` names the listing functions that an earlier chapter grades and
    this one does not (chapter 2's IntersectRaySphere in chapter 3): a file's
    own version of one is not what this chapter's functions are graded with
    (:mod:`cgfs.child.binding`).
    """

    functions: tuple[Function, ...]
    recorded: tuple[str, ...] = ()
    signatures: tuple[tuple[str, tuple[str, ...]], ...] = ()
    earlier: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.functions)

    def function(self, name: str) -> Function:
        for f in self.functions:
            if f.name == name:
                return f
        raise KeyError(name)

    def parameters(self, name: str) -> tuple[str, ...]:
        """The parameters of a graded or recorded function."""
        for f in self.functions:
            if f.name == name:
                return f.parameters
        return dict(self.signatures)[name]

    def to_wire(self) -> dict:
        return {
            "functions": [[f.name, list(f.parameters), f.result] for f in self.functions],
            "recorded": list(self.recorded),
            "signatures": [[name, list(params)] for name, params in self.signatures],
            "earlier": list(self.earlier),
        }

    @classmethod
    def from_wire(cls, data: dict) -> Contract:
        return cls(
            tuple(Function(name, tuple(params), result) for name, params, result in data["functions"]),
            tuple(data["recorded"]),
            tuple((name, tuple(params)) for name, params in data["signatures"]),
            tuple(data.get("earlier", ())),
        )
