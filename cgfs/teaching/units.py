"""A chapter's contract, and its reference cut into what a grading child may hold.

The contract comes from the chapter's ``chapter.toml``: the graded functions
with their parameters and result kinds, the reference's listing modules, and
for each function the listing helpers it ``hides`` (those that compute it or
part of it).  :func:`reference_units` gives the source text of every listing
function except the one graded and the ones it hides, with each module's
preamble (its imports and constants): that, and not the listings, is what the
child is sent.  :func:`reference_namespace` builds the same namespace in this
process from the modules themselves, for the trusted side and for notebooks.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import tomllib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from ..chapters import CHAPTER, chapter_dir
from ..child.contract import RESULT_KINDS, Contract, Function
from ..errors import CgfsError
from ..model import namespace


class ContractError(CgfsError):
    """A chapter's ``chapter.toml`` is missing, malformed, or disagrees with its listings."""


@dataclass(frozen=True)
class ChapterContract:
    """What ``chapter.toml`` declares, checked against the listing modules it names."""

    contract: Contract
    listings: tuple[str, ...]  #: the reference's modules, in order
    hides: dict  #: graded function -> listing helpers that are hidden with it
    starter: str  #: the starter file's name
    path: Path

    def hidden(self, target: str | None) -> frozenset[str]:
        """The reference functions a child grading ``target`` must not hold."""
        if target is None:
            return frozenset()
        return frozenset((target, *self.hides.get(target, ())))


@cache
def load_contract(folder: Path | None = None) -> ChapterContract:
    """The contract of the chapter in ``folder`` (default: chapter 4 of the installed package)."""
    folder = Path(folder) if folder is not None else chapter_dir(CHAPTER)
    path = folder / "chapter.toml"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ContractError(f"{path}: missing (a chapter declares its contract there)") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ContractError(f"{path}: not valid TOML: {exc}") from None
    chapter = data.get("chapter", {})
    listings = tuple(chapter.get("listings", ()))
    if not listings or not all(isinstance(m, str) for m in listings):
        raise ContractError(f"{path}: [chapter] listings must name the reference's modules")
    try:
        functions_of = namespace([importlib.import_module(m) for m in listings])
    except ImportError as exc:
        raise ContractError(f"{path}: [chapter] listings: {exc}") from None
    functions, hides = [], {}
    for k, row in enumerate(data.get("function", ())):
        where = f"{path}: [[function]] {k + 1}"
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
        unknown = sorted(set(row) - {"name", "parameters", "result", "hides"})
        if unknown:
            raise ContractError(f"{where}: unknown key {unknown[0]!r}")
        functions.append(Function(name, tuple(parameters), result))
        hides[name] = hidden
    if not functions:
        raise ContractError(f"{path}: no [[function]] tables: a chapter grades at least one function")
    recorded_extra = tuple(chapter.get("recorded", ()))
    for name in recorded_extra:
        if not callable(functions_of.get(name)):
            raise ContractError(f"{path}: [chapter] recorded: {name!r} is not a listing function")
    signatures = tuple((n, tuple(inspect.signature(functions_of[n]).parameters)) for n in recorded_extra)
    contract = Contract(tuple(functions), recorded_extra + tuple(f.name for f in functions), signatures)
    return ChapterContract(contract, listings, hides, str(chapter.get("starter", "submission.py")), path)


def reference_units(chapter: ChapterContract, target: str | None) -> dict:
    """The reference a child grading ``target`` is sent: every module's preamble and its allowed functions.

    A function that a later listing module of the chapter replaces is not
    sent, nor are the graded function and those it hides: the child holds one
    implementation of each name, and none of the one it grades.  A module's
    imports from the chapter's other listing modules are left out of its
    preamble: those names are the units themselves.
    """
    hidden = chapter.hidden(target)
    modules, later = [], set()
    for name in reversed(chapter.listings):
        package, preamble, functions = _module_source(name, chapter.listings)
        modules.append(
            {
                "name": name,
                "package": package,
                "preamble": preamble,
                "functions": [[f, text] for f, text in functions if f not in hidden and f not in later],
            }
        )
        later |= {f for f, _ in functions}
    return {"modules": modules[::-1]}


@cache
def _module_source(name: str, listings: tuple[str, ...]) -> tuple[str, str, tuple]:
    module = importlib.import_module(name)
    source = inspect.getsource(module)
    lines = source.splitlines(keepends=True)
    tree = ast.parse(source)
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
