"""A chapter's contract, and its reference cut into what a grading child may hold.

The contract comes from the chapter's ``chapter.toml``: the graded functions
with their parameters and result kinds, the reference's listing modules, and
for each function the listing helpers it ``hides`` (those that compute it or
part of it).  :func:`reference_units` gives the source text of every listing
function except the one graded and the ones it hides, with each module's
preamble (its imports and constants): that, and not the listings, is what the
child is sent.  :func:`rounds` orders a submission's children callees first
(:func:`grading_order`) and narrows each one's reference to what is not
graded at or after its own function in the same run.  :func:`reference_namespace` builds the same namespace in this
process from the modules themselves, for the trusted side and for notebooks.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from types import MappingProxyType

from ...chapters import chapter_dir, find_chapter, teaching_folders
from ...child.contract import PIXEL, RENDER, RESULT_KINDS, Contract, Function
from ...child.syntax import parse
from ...errors import CgfsError
from ...model import namespace
from ...tomltable import TomlTable, read_toml


class ContractError(CgfsError):
    """A chapter's ``chapter.toml`` is missing, malformed, or disagrees with its listings."""


@dataclass(frozen=True)
class ImageSetup:
    """A small render of one of the chapter's scenes: an image check's (its manifest's ``image`` table), or the
    whole-pipeline image every check adds (``chapter.toml``'s ``integrated``)."""

    scene: str
    size: int = 64
    recursion_depth: int = 0
    shadow_epsilon: float | None = None  #: None: the scene file's, else :class:`~cgfs.options.RenderOptions`'
    reflection_epsilon: float | None = None  #: None: the scene file's, else :class:`~cgfs.options.RenderOptions`'
    max_differing: float = 0.005  #: share of pixels allowed to differ by more than one level (image checks)


@dataclass(frozen=True, eq=False)
class ChapterContract:
    """What ``chapter.toml`` declares, checked against the listing modules it names (one object per load)."""

    contract: Contract
    listings: tuple[str, ...]  #: the reference's modules, in order
    hides: dict  #: graded function -> listing helpers that are hidden with it
    starter: str  #: the starter file's name
    path: Path
    number: int = 0  #: the book's chapter number
    title: str = ""
    integrated: ImageSetup | None = None  #: the whole-pipeline image; None: none
    helpers: str = ""  #: a module that knows the chapter's functions (cgfs.teaching.material.chapter_helpers), or none
    #: listing function -> the folder of the latest earlier chapter that grades it, where this one does not
    earlier: Mapping[str, Path] = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        """The graded functions, in chapter order."""
        return self.contract.names

    @property
    def kinds(self) -> dict[str, str]:
        """Each graded function's result kind."""
        return {f.name: f.result for f in self.contract.functions}

    def hidden(self, target: str | None) -> frozenset[str]:
        """The reference functions a child grading ``target`` must not hold."""
        if target is None:
            return frozenset()
        return frozenset((target, *self.hides.get(target, ())))


_CHAPTER_KEYS = ("number", "title", "listings", "starter", "recorded", "integrated", "helpers")


class _Table(TomlTable):
    """A table of ``chapter.toml`` (:mod:`cgfs.tomltable`): its errors are :class:`ContractError` lines."""

    error = ContractError

    def __init__(self, data, path: Path, where: str | None):
        super().__init__(data, str(path), where)
        if not isinstance(data, dict):
            self.fail(None, "must be a table")


@cache
def load_contract(folder: Path | None = None) -> ChapterContract:
    """The contract of the chapter in ``folder`` (default: the default chapter of the installed package)."""
    folder = Path(folder) if folder is not None else find_chapter(None)
    path = folder / "chapter.toml"
    data = read_toml(path, ContractError, "chapter.toml", "missing (a chapter declares its contract there)")
    _Table(data, path, None).check_keys(("chapter", "function"))
    chapter = _Table(data.get("chapter", {}), path, "[chapter]")
    chapter.check_keys(_CHAPTER_KEYS)
    chapter = chapter.data
    listings = tuple(chapter.get("listings", ()))
    if not listings or not all(isinstance(m, str) for m in listings):
        raise ContractError(f"{path}: [chapter] listings must name the reference's modules")
    try:
        functions_of = namespace([importlib.import_module(m) for m in listings])
    except ImportError as exc:
        raise ContractError(f"{path}: [chapter] listings: {exc}") from None
    for entry in (RENDER, PIXEL):
        if not callable(functions_of.get(entry)):
            raise ContractError(
                f"{path}: [chapter] listings: no {entry}() (every chapter's listings define "
                f"{RENDER} and {PIXEL}: docs/teaching.md)"
            )
    functions, hides = [], {}
    rows = data.get("function", [])
    if not isinstance(rows, list):
        _Table(data, path, None).fail("function", "must be an array of tables, [[function]]")
    for k, row in enumerate(rows):
        where = f"{path}: [[function]] {k + 1}"
        _Table(row, path, f"[[function]] {k + 1}").check_keys(("name", "parameters", "result", "hides"))
        name, parameters, result = row.get("name"), row.get("parameters"), row.get("result")
        if not isinstance(name, str) or not callable(functions_of.get(name)):
            raise ContractError(f"{where}: name {name!r} is not a function of {', '.join(listings)}")
        actual = tuple(inspect.signature(functions_of[name]).parameters)
        if not isinstance(parameters, list) or tuple(parameters) != actual:
            raise ContractError(f"{where}: parameters {parameters!r} differ from the listing's {list(actual)}")
        if result not in RESULT_KINDS:
            raise ContractError(f"{where}: result must be one of {', '.join(RESULT_KINDS)}, got {result!r}")
        hidden = tuple(row.get("hides", ()))
        missing = [h for h in hidden if not callable(functions_of.get(h))]
        if missing:
            raise ContractError(f"{where}: hides {missing[0]!r}, which is not a listing function")
        if name in hides:
            raise ContractError(f"{where}: {name} is declared twice")
        functions.append(Function(name, tuple(parameters), result))
        hides[name] = hidden
    if not functions:
        raise ContractError(f"{path}: no [[function]] tables: a chapter grades at least one function")
    recorded_extra = tuple(chapter.get("recorded", ()))
    for name in recorded_extra:
        if not callable(functions_of.get(name)):
            raise ContractError(f"{path}: [chapter] recorded: {name!r} is not a listing function")
    signatures = tuple((n, tuple(inspect.signature(functions_of[n]).parameters)) for n in recorded_extra)
    recorded = tuple(dict.fromkeys(recorded_extra + tuple(f.name for f in functions)))  # each recorded once
    number = chapter.get("number", 0)
    if type(number) is not int or not 0 <= number < 100:
        raise ContractError(f"{path}: [chapter] number must be a whole number from 0 to 99, got {number!r}")
    earlier = _earlier(number, functions_of, {f.name for f in functions}, path.parent)
    contract = Contract(tuple(functions), recorded, signatures, tuple(earlier))
    for key in ("title", "starter", "helpers"):
        if not isinstance(chapter.get(key, ""), str):
            raise ContractError(f"{path}: [chapter] {key} must be a string")
    starter = chapter.get("starter", "submission.py")
    if not (starter.endswith(".py") and starter == Path(starter).name and starter.isascii()):
        raise ContractError(f"{path}: [chapter] starter must be a plain file name ending in .py, got {starter!r}")
    loaded = ChapterContract(
        contract,
        listings,
        hides,
        starter,
        path,
        number=number,
        title=chapter.get("title", ""),
        integrated=_integrated(chapter.get("integrated"), path),
        helpers=chapter.get("helpers", ""),
        earlier=MappingProxyType(earlier),
    )
    grading_order(loaded)  # refuses a chapter whose graded functions call each other in a cycle
    return loaded


def _earlier(number: int, functions_of: dict, graded: set[str], folder: Path) -> dict[str, Path]:
    """The listing functions an earlier shipped chapter grades and this one does not, by name: that chapter's folder.

    "Earlier" is a smaller chapter number; of several, the latest wins.  A
    function counts only where both chapters hold the same listing function
    (not one a later listing replaces with another of the same name).
    """
    found: dict[str, Path] = {}
    for name in reversed(teaching_folders()):
        other_folder = chapter_dir(name)
        if not 0 < int(name[:2]) < number or other_folder.resolve() == folder.resolve():
            continue
        other = load_contract(other_folder)
        theirs = namespace([importlib.import_module(m) for m in other.listings])
        for f in other.names:
            if f not in graded and f not in found and f in functions_of and _same_code(theirs.get(f), functions_of[f]):
                found[f] = other_folder
    return found


def _same_code(a, b) -> bool:
    """Whether two listing functions are copies of one (:func:`cgfs.model.namespace` copies each per namespace)."""
    return getattr(a, "__code__", None) is not None and getattr(a, "__code__", None) is getattr(b, "__code__", None)


def contract_of(chapter=None) -> ChapterContract:
    """``chapter`` as a contract: a :class:`ChapterContract` itself, ``None`` for the default chapter's, or
    anything :func:`cgfs.chapters.find_chapter` takes (a number, a folder's name or path)."""
    if isinstance(chapter, ChapterContract):
        return chapter
    return load_contract(find_chapter(chapter))


def _integrated(raw, path: Path) -> ImageSetup | None:
    if raw is None:
        return None
    where = f"{path}: [chapter] integrated"
    if not isinstance(raw, dict) or type(raw.get("scene")) is not str:
        raise ContractError(f'{where} must be a table naming a shipped scene: {{ scene = "NAME" }}')
    _Table(raw, path, "[chapter] integrated").check_keys(("scene", "size", "recursion_depth"))
    integrated = ImageSetup(raw["scene"], raw.get("size", 64), raw.get("recursion_depth", 0))
    if type(integrated.size) is not int or not 8 <= integrated.size <= 256:
        raise ContractError(f"{where}: size must be from 8 to 256 pixels, got {integrated.size!r}")
    if type(integrated.recursion_depth) is not int or not 0 <= integrated.recursion_depth <= 10:
        raise ContractError(f"{where}: recursion_depth must be from 0 to 10, got {integrated.recursion_depth!r}")
    if not (path.parent / "scenes" / f"{integrated.scene}.toml").is_file():
        raise ContractError(f"{where}: no scene {integrated.scene!r} in {path.parent / 'scenes'}")
    return integrated


def reference_units(chapter: ChapterContract, target: str | None, holds: frozenset[str] | None = None) -> dict:
    """The reference a child grading ``target`` is sent: every module's preamble and its allowed functions.

    A function that a later listing module of the chapter replaces is not
    sent, nor are the graded function and those it hides: the child holds one
    implementation of each name, and none of the one it grades.  ``holds``,
    where given, narrows that to the names in it (:func:`rounds`).  A module's
    imports from the chapter's other listing modules are left out of its
    preamble: those names are the units themselves.
    """
    hidden = chapter.hidden(target)
    modules, later = [], set()
    for name in reversed(chapter.listings):
        package, preamble, functions = _module_source(name, chapter.listings)
        kept = [[f, text] for f, text in functions
                if f not in hidden and f not in later and (holds is None or f in holds)]  # fmt: skip
        modules.append({"name": name, "package": package, "preamble": preamble, "functions": kept})
        later |= {f for f, _ in functions}
    return {"modules": modules[::-1]}


# ---- The order in which a submission's functions are graded, and what each child holds ----


@cache
def call_graph(chapter: ChapterContract) -> Mapping[str, frozenset[str]]:
    """Each reference function (the one in force where listings replace one) -> the reference functions it names.

    Read once per chapter (the listings' text is parsed), and shared: read-only.
    """
    texts: dict[str, str] = {}
    for name in chapter.listings:
        texts.update(_module_source(name, chapter.listings)[2])
    graph = {}
    for name, text in texts.items():
        named = {n.id for n in ast.walk(parse(text)) if isinstance(n, ast.Name)}
        graph[name] = frozenset(named & set(texts) - {name})
    return MappingProxyType(graph)


def unit(chapter: ChapterContract, function: str) -> frozenset[str]:
    """A graded function with the listing helpers it hides: what its child may not hold until its answers are in."""
    return frozenset((function, *chapter.hides.get(function, ())))


@cache
def grading_order(chapter: ChapterContract) -> tuple[str, ...]:
    """The graded functions, callees first (chapter order among those that do not depend on each other).

    ``F`` depends on ``G`` where the reference's ``F`` reaches ``G`` through the
    listings' calls, directly or through helpers (chapter 4's ComputeLighting
    reaches ClosestIntersection through its shadow ray).  A cycle between graded
    functions is refused when the chapter loads: no order could then keep each
    child from holding a function graded after it.
    """
    graph = call_graph(chapter)
    needs = {f: _reach(graph, [f]) & set(chapter.names) - {f} for f in chapter.names}
    order: list[str] = []
    while len(order) < len(chapter.names):
        ready = [f for f in chapter.names if f not in order and needs[f] <= set(order)]
        if not ready:
            left = [f for f in chapter.names if f not in order]
            raise ContractError(f"{chapter.path}: the graded functions {', '.join(left)} call each other in a "
                                "cycle; each must be gradable after those it calls")  # fmt: skip
        order.append(ready[0])
    return tuple(order)


def _reach(graph: dict, start, skip: frozenset = frozenset()) -> set[str]:
    """The functions reached from ``start`` (included) through ``graph``, not entering ``skip``."""
    seen, todo = set(), [s for s in start if s not in skip]
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(n for n in graph.get(name, ()) if n not in skip)
    return seen


@dataclass(frozen=True)
class Round:
    """One child of a submission's grading: its function, the reference it holds, and its tasks."""

    target: str | None
    holds: frozenset[str]  #: the reference functions sent to it
    tasks: tuple  #: the :class:`~cgfs.child.wire.Task` it runs
    late: bool = False  #: it holds functions graded after its own (its tasks need the whole pipeline)

    def withheld(self, chapter: ChapterContract) -> dict[str, str]:
        """The reference functions not sent, each with the one-line error a call of it raises in the child."""
        graph = call_graph(chapter)
        before = [f for f in grading_order(chapter) if unit(chapter, f) <= self.holds]
        may = f"only {', '.join(before)}" if before else "none of them"
        words = {}
        for owner in chapter.names:
            for name in sorted(unit(chapter, owner) - self.holds):
                if name in graph and name not in chapter.hidden(self.target):
                    part = name if name == owner else f"{name} (part of {owner})"
                    words[name] = (f"{part} is graded after {self.target} and is not here while {self.target} is "
                                   f"graded: of the graded functions, {self.target} may call {may}")  # fmt: skip
        return words


def rounds(chapter: ChapterContract, tasks, defined: frozenset[str] = frozenset()) -> list[Round]:
    """``tasks`` cut into the children that run them, in the order they run; each child holds only what it must.

    Each graded function's tasks run in :func:`grading_order`, and its child
    holds the reference of the functions graded before it, of those this run
    does not grade, and of the helpers that none of them hides, never of one
    graded after it: whatever a child holds belongs to functions whose answers
    are already in, or to none this run scores.  Tasks
    that need the whole pipeline around an earlier function (an image check
    of IntersectRaySphere needs the reference's TraceRay) cannot run so: they
    run last, after every function's other answers, each in a child that
    holds every reference function but its own (``late``).  The whole
    pipeline's tasks (target ``None``, never scored) ride in the last such
    child whose function the file ``defined``, or get a child of their own at
    the end.
    """
    graph = call_graph(chapter)
    everything = frozenset(graph)
    present = {t.target for t in tasks}
    order = [f for f in grading_order(chapter) if f in present]  # the functions this run grades
    entry = {"render": RENDER, "trace": PIXEL}
    early: list[Round] = []
    late: list[Round] = []
    for k, target in enumerate(order):
        mine = [t for t in tasks if t.target == target]
        holds = everything - frozenset().union(*(unit(chapter, f) for f in order[k:]))  # its own and later ones
        ready, rest = [], []
        for task in mine:
            start = task.function if task.kind == "call" else entry.get(task.kind, RENDER)
            needs = _reach(graph, [start], unit(chapter, target))  # the student's function stands in for its unit
            (ready if needs <= holds else rest).append(task)
        if ready:
            early.append(Round(target, holds, tuple(ready)))
        if rest:
            late.append(Round(target, everything - unit(chapter, target), tuple(rest), late=True))
    plan = early + late
    whole = tuple(t for t in tasks if t.target is None)
    if whole:
        hosts = [i for i, r in enumerate(plan)
                 if r.target in defined and r.holds == everything - unit(chapter, r.target)]  # fmt: skip
        if hosts:
            host = plan[hosts[-1]]
            plan[hosts[-1]] = Round(host.target, host.holds, host.tasks + whole, host.late)
        else:
            plan.append(Round(None, everything, whole, late=True))
    return plan


def preamble(chapter: ChapterContract, module: str) -> str:
    """A listing module's preamble (its imports and constants) as the child is sent it, for a file of its own."""
    return _module_source(module, chapter.listings)[1]


@cache
def _module_source(name: str, listings: tuple[str, ...]) -> tuple[str, str, tuple]:
    module = importlib.import_module(name)
    source = inspect.getsource(module)
    lines = source.splitlines(keepends=True)
    tree = parse(source)
    preamble, functions = [], []
    for node in tree.body:
        first = node.decorator_list[0].lineno if getattr(node, "decorator_list", None) else node.lineno
        text = "".join(lines[first - 1 : node.end_lineno])
        padded = "\n" * (first - 1) + text  # tracebacks then name the listing's own lines
        if isinstance(node, ast.FunctionDef):
            functions.append((node.name, padded))
        elif isinstance(node, ast.ClassDef):
            raise ContractError(f"{name}: a listing module defines functions and constants only, not {node.name}")
        elif isinstance(node, ast.ImportFrom) and _resolve(node, module.__package__) in listings:
            continue  # a name of another listing module: sent as a unit of its own
        elif not (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)):  # not the docstring
            preamble.append(padded)
    return module.__package__, "\n".join(p.lstrip("\n") for p in preamble), tuple(functions)


def _resolve(node: ast.ImportFrom, package: str) -> str:
    if not node.level:
        return node.module or ""
    base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
    return f"{base}.{node.module}" if node.module else base


def reference_namespace(chapter: ChapterContract) -> dict:
    """A fresh namespace of every reference function (copies that look names up in it), in this process."""
    return namespace([importlib.import_module(name) for name in chapter.listings])
