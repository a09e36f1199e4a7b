"""A chapter's teaching material: exercises and their manifests, probes, the mistake catalogue.

Everything here is data shipped in :mod:`cgfs.chapters` (TOML, Markdown, a
starter file) plus the chapter's Python (``probes.py``, ``rewrites.py``).  Instructors change points
and visibility in the manifests without touching code; :func:`load_chapter`
validates them and reports a problem as one line naming the file and key.

Layout of a chapter folder (docs/teaching.md, "Adding a chapter")::

    chapter.toml                 the contract: graded functions, listings, starter name (units.py)
    scenes/*.toml                the chapter's scenes
    exercises/README.md          the chapter's overview for students
    exercises/starter.py         every graded function, raising NotImplementedError
    exercises/<folder>/README.md one exercise: goal, function, image, common mistakes
    exercises/<folder>/manifest.toml
    probes.py                    direct-call inputs (cgfs.teaching.material.probes.ProbeLibrary)
    mistakes.toml                the catalogue: id, function, symptom, hint, how to make it
    rewrites.py                  syntax-tree rewrites some mistakes are made with (optional)
"""

from __future__ import annotations

import importlib
import itertools
import re
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path

from ...chapters import find_chapter
from ...errors import CgfsError
from ...tomltable import TomlTable, read_toml
from .contract import ChapterContract, ImageSetup, load_contract, preamble
from .mistakes import MistakeError, made, made_source, reference_module
from .student_file import Listings

#: Who sees a check's result on Gradescope (its ``visibility`` values).
VISIBILITIES = ("visible", "hidden", "after_due_date", "after_published")


class MaterialError(CgfsError):
    """A chapter's manifests or catalogue are malformed."""


@dataclass(frozen=True)
class CheckSpec:
    """One check of an exercise, as its manifest gives it."""

    name: str
    function: str
    points: float
    exercise: str
    listing: str
    probe: str | None = None
    image: ImageSetup | None = None
    visibility: str = "visible"
    description: str = ""

    @property
    def title(self) -> str:
        """``4.3 compute_lighting: a blocked point light``: unique within a chapter."""
        return f"{self.exercise} {self.function}: {self.name}"


@dataclass(frozen=True)
class Exercise:
    """One exercise: the functions it grades and its checks."""

    id: str
    title: str
    listing: str
    order: int
    functions: tuple[str, ...]
    checks: tuple[CheckSpec, ...]
    folder: Path

    @property
    def max_points(self) -> float:
        return sum(c.points for c in self.checks)

    @property
    def readme(self) -> Path:
        return self.folder / "README.md"


@dataclass(frozen=True)
class Mistake:
    """One catalogued mistake and how to make it in the reference (:mod:`cgfs.teaching.material.mistakes`)."""

    id: str
    function: str
    title: str
    symptom: str
    hint: str
    replace: tuple[tuple[str, str], ...] = ()
    #: a rewrite of the function's syntax tree (``rewrites.py``), run after the text edits
    rewrite: Callable | None = field(default=None, compare=False, repr=False)
    #: the chapter whose reference the mistake is made in
    chapter: ChapterContract | None = field(default=None, compare=False, repr=False)

    def source(self) -> str:
        """The reference's function with this mistake made: the text of one ``def``."""
        return made_source([self])

    def listings(self) -> Listings:
        """The reference with this mistake in its one function."""
        return made([self])

    def submission_text(self) -> str:
        """A stand-alone submission file that makes this mistake (for corpora and demonstrations)."""
        head = preamble(self.chapter, reference_module(self.chapter, self.function))
        head = re.sub(r"^from \.", "from cgfs.", head, flags=re.MULTILINE)  # relative imports, in a file of its own
        title = f'"""A submission with the catalogued mistake {self.id}: {self.title}."""'
        return f"{title}\n\n{head}\n\n\n{self.source()}"



@dataclass(frozen=True)
class Chapter:
    """Everything the harness reads for one chapter."""

    name: str
    folder: Path
    exercises: tuple[Exercise, ...]
    mistakes: tuple[Mistake, ...]
    probes: object = field(repr=False)  #: the chapter's ProbeLibrary
    contract: ChapterContract = field(default=None, repr=False)  #: what chapter.toml declares

    @property
    def number(self) -> int:
        return self.contract.number

    @property
    def title(self) -> str:
        return self.contract.title

    @property
    def functions(self) -> tuple[str, ...]:
        """The graded functions, in chapter order."""
        return self.contract.names

    @property
    def scenes_dir(self) -> Path:
        return self.folder / "scenes"

    @property
    def exercises_dir(self) -> Path:
        return self.folder / "exercises"

    @property
    def starter(self) -> Path:
        return self.exercises_dir / "starter.py"

    def mistakes_of(self, function: str) -> list[Mistake]:
        return [m for m in self.mistakes if m.function == function]

    def mistake(self, mistake_id: str) -> Mistake:
        return next(m for m in self.mistakes if m.id == mistake_id)

    def select(self, ids: list[str] | None) -> list[Exercise]:
        """The exercises named by ``ids`` (listing numbers, function names or folder names); all if empty."""
        if not ids:
            return list(self.exercises)
        chosen = []
        for given in ids:
            matches = [e for e in self.exercises if given in (e.id, e.listing, e.folder.name) or given in e.functions]
            if not matches:
                known = ", ".join(e.id for e in self.exercises)
                raise CgfsError(
                    f"no exercise {given!r} in chapter {self.number}; choose a listing ({known}) "
                    f"or a function ({', '.join(self.functions)})"
                )
            chosen += [e for e in matches if e not in chosen]
        return sorted(chosen, key=lambda e: e.order)


def load_chapter(chapter: str | int | Path | None = None, folder: Path | None = None) -> Chapter:
    """Read and validate a chapter's material: ``chapter`` as :func:`cgfs.chapters.find_chapter` takes it.

    ``folder`` names a chapter folder directly (a course's own, or a test's).
    Without either, the default chapter of the installed package.
    """
    folder = Path(folder).resolve() if folder is not None else find_chapter(chapter)
    contract = load_contract(folder)
    package = _chapter_package(folder)
    probes = _load_probes(folder / "probes.py", package, contract)
    mistakes = _load_mistakes(folder / "mistakes.toml", _load_rewrites(folder / "rewrites.py", package), contract)
    manifests = sorted((folder / "exercises").glob("*/manifest.toml"))
    if not manifests:
        raise MaterialError(f"{folder / 'exercises'}: no exercise manifests found (is the cgfs install complete?)")
    exercises = sorted((_load_exercise(path, probes, contract) for path in manifests), key=lambda e: e.order)
    ids = [e.id for e in exercises]
    duplicate = next((i for i in ids if ids.count(i) > 1), None)
    if duplicate:
        raise MaterialError(f"{folder / 'exercises'}: two exercises have the id {duplicate!r}")
    return Chapter(folder.name, folder, tuple(exercises), tuple(mistakes), probes, contract)


def load_chapters() -> list[Chapter]:
    """Every shipped chapter that has teaching material, in the book's order."""
    from ...chapters import teaching_folders

    return [load_chapter(name) for name in teaching_folders()]


_loads = itertools.count()


def _chapter_package(folder: Path) -> str:
    """A fresh package for the chapter folder's Python files, so that they can import each other (``from .x``)."""
    name = f"cgfs_chapter_{next(_loads)}_{re.sub(r'[^0-9a-z]', '_', folder.name.lower())}"
    package = types.ModuleType(name, f"The Python files of the chapter in {folder}.")
    package.__path__ = [str(folder)]
    sys.modules[name] = package
    return name


def _load_probes(path: Path, package: str, contract: ChapterContract):
    if not path.is_file():
        raise MaterialError(f"{path}: the chapter's probes are missing")
    library = _load_module(package, "probes").library
    for function, name in library.names():
        if function not in contract.names:
            raise MaterialError(f"{path}: probe {name!r} is of {function!r}, not a graded function of the chapter")
    return library


def _load_rewrites(path: Path, package: str) -> dict[str, Callable]:
    """The public functions of a chapter's ``rewrites.py`` by name (none if it has no such file)."""
    if not path.is_file():
        return {}
    module = _load_module(package, "rewrites")
    return {
        name: f
        for name, f in vars(module).items()
        if callable(f) and not name.startswith("_") and getattr(f, "__module__", None) == module.__name__
    }


def _load_module(package: str, kind: str):
    return importlib.import_module(f"{package}.{kind}")


class _Fields(TomlTable):
    """One manifest or catalogue table, with errors that name the file, table and key (:mod:`cgfs.tomltable`)."""

    error = MaterialError

    def __init__(self, data, path: Path, where: str, allowed: tuple[str, ...]):
        super().__init__(data, str(path), where)
        if not isinstance(data, dict):
            self.fail(None, "must be a table")
        self.check_keys(allowed)

    get = TomlTable.value


def _load_exercise(path: Path, probes, contract: ChapterContract) -> Exercise:
    data = read_toml(path, MaterialError, "manifest")
    top = _Fields(data, path, "manifest", ("id", "title", "listing", "order", "functions", "check"))
    functions = top.get("functions", list)
    for f in functions:
        if f not in contract.names:
            top.fail("functions", f"{f!r} is not a contract function ({', '.join(contract.names)})")
    exercise_id = top.get("id", str)
    listing_name = top.get("listing", str)
    checks = []
    for k, raw in enumerate(top.get("check", list), start=1):
        c = _Fields(
            raw, path, f"[[check]] {k}", ("name", "function", "probe", "image", "points", "visibility", "description")
        )
        function = c.get("function", str)
        if function not in functions:
            c.fail("function", f"{function!r} is not one of this exercise's functions {functions}")
        points = c.get("points", float)
        if not points >= 0:
            c.fail("points", f"must be >= 0, got {points}")
        visibility = c.get("visibility", str, "visible")
        if visibility not in VISIBILITIES:
            c.fail("visibility", f"must be one of {', '.join(VISIBILITIES)}, got {visibility!r}")
        probe = c.get("probe", str, None)
        image = c.get("image", dict, None)
        if (probe is None) == (image is None):
            c.fail(None, "needs exactly one of 'probe' and 'image'")
        if probe is not None and (function, probe) not in probes.names():
            known = ", ".join(n for _, n in probes.names(function))
            c.fail("probe", f"no probe {probe!r} for {function}; known: {known}")
        checks.append(
            CheckSpec(
                name=c.get("name", str),
                function=function,
                points=points,
                exercise=exercise_id,
                listing=listing_name,
                probe=probe,
                image=_image(image, path, k) if image is not None else None,
                visibility=visibility,
                description=c.get("description", str, ""),
            )
        )
    keys = [(c.function, c.name) for c in checks]
    duplicate = next((k for k in keys if keys.count(k) > 1), None)
    if duplicate:
        top.fail("check", f"two checks of {duplicate[0]} are named {duplicate[1]!r}")
    return Exercise(
        exercise_id,
        top.get("title", str),
        listing_name,
        top.get("order", int),
        tuple(functions),
        tuple(checks),
        path.parent,
    )


#: The keys of a check's ``image`` table besides ``scene``, with their types (defaults: :class:`ImageSetup`).
_IMAGE_KEYS = {
    "size": int,
    "recursion_depth": int,
    "shadow_epsilon": float,
    "reflection_epsilon": float,
    "max_differing": float,
}


def _image(raw: dict, path: Path, k: int) -> ImageSetup:
    t = _Fields(
        raw,
        path,
        f"[[check]] {k} image",
        ("scene", *_IMAGE_KEYS),
    )
    defaults = {f.name: f.default for f in fields(ImageSetup)}
    setup = ImageSetup(
        scene=t.get("scene", str), **{k: t.get(k, kind, defaults[k]) for k, kind in _IMAGE_KEYS.items()}
    )
    if not 8 <= setup.size <= 256:
        t.fail("size", f"must be from 8 to 256 pixels, got {setup.size}")
    if not 0 <= setup.max_differing < 1:
        t.fail("max_differing", f"must be a share from 0 to 1, got {setup.max_differing}")
    return setup


def _load_mistakes(path: Path, rewrites: dict[str, Callable], contract: ChapterContract) -> list[Mistake]:
    data = read_toml(path, MaterialError, "mistake catalogue")
    top = _Fields(data, path, "catalogue", ("mistake",))
    mistakes = []
    for k, raw in enumerate(top.get("mistake", list), start=1):
        t = _Fields(
            raw, path, f"[[mistake]] {k}", ("id", "function", "title", "symptom", "hint", "replace", "rewrite")
        )
        function = t.get("function", str)
        if function not in contract.names:
            t.fail("function", f"{function!r} is not a contract function ({', '.join(contract.names)})")
        replace = t.get("replace", list, [])
        if not all(isinstance(p, list) and len(p) == 2 and all(isinstance(s, str) for s in p) for p in replace):
            t.fail("replace", "must be a list of [old, new] text pairs")
        rewrite_name = t.get("rewrite", str, None)
        if rewrite_name is not None and rewrite_name not in rewrites:
            known = ", ".join(sorted(rewrites)) or "none"
            t.fail("rewrite", f"no function {rewrite_name!r} in {path.parent / 'rewrites.py'}; known: {known}")
        if not replace and rewrite_name is None:
            t.fail(None, "needs 'replace' (text edits) or 'rewrite' (a function of rewrites.py), or both")
        mistake = Mistake(
            t.get("id", str),
            function,
            t.get("title", str),
            t.get("symptom", str),
            t.get("hint", str),
            tuple(tuple(p) for p in replace),
            rewrites.get(rewrite_name),
            contract,
        )
        try:
            mistake.source()
        except MistakeError as exc:
            t.fail("replace" if replace else "rewrite", str(exc))
        mistakes.append(mistake)
    ids = [m.id for m in mistakes]
    duplicate = next((i for i in ids if ids.count(i) > 1), None)
    if duplicate:
        top.fail("mistake", f"two mistakes have the id {duplicate!r}")
    return mistakes
