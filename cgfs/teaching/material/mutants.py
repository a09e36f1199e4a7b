"""Mutants of a listing function: one operator, comparison, constant or argument changed at a time.

This is how the probes' strength is measured (``scripts/mutation_score.py``,
docs/mistakes.md, "How strong the probes are"), as mutation testing tools
such as mutmut and cosmic-ray measure a test suite's: each mutant is the
reference's function with one small change, written out as a student's file,
and a mutant the checks pass is one that no probe tells from the book.

The changes, in the order the function's syntax tree is walked:

- ``operator``: ``+`` and ``-`` swapped, ``*`` and ``/``, ``**`` made ``*``,
  ``//`` made ``/``, ``%`` made ``//`` (in expressions and in ``+=`` and the like);
- ``comparison``: ``<`` made ``<=`` or ``>``, ``<=`` made ``<`` or ``>=`` (and so
  on), ``==`` and ``!=`` swapped, ``is`` and ``is not``, ``in`` and ``not in``;
- ``boolean``: ``and`` and ``or`` swapped, ``not`` dropped;
- ``sign``: a unary minus dropped;
- ``constant``: a number ``n`` made ``n + 1``, ``True`` and ``False`` swapped;
- ``argument``: two neighbouring arguments of a call swapped, where they differ.

Annotations and docstrings are left alone.  A mutant is named by its
function, the change's kind, the line in the listing module and the text
before and after (``intersect_ray_sphere:operator:62 b * b - 4 * a * c ->
b * b + 4 * a * c``), which stays the same while the listing does.
"""

from __future__ import annotations

import ast
import copy
import inspect
from dataclasses import dataclass
from functools import cache

from ...child.syntax import parse
from ...tomltable import TomlTable, read_toml
from .contract import ChapterContract, ContractError, _resolve, reference_namespace

_OPERATORS = {
    ast.Add: (ast.Sub,),
    ast.Sub: (ast.Add,),
    ast.Mult: (ast.Div,),
    ast.Div: (ast.Mult,),
    ast.Pow: (ast.Mult,),
    ast.FloorDiv: (ast.Div,),
    ast.Mod: (ast.FloorDiv,),
}
_COMPARISONS = {
    ast.Lt: (ast.LtE, ast.Gt),
    ast.LtE: (ast.Lt, ast.GtE),
    ast.Gt: (ast.GtE, ast.Lt),
    ast.GtE: (ast.Gt, ast.LtE),
    ast.Eq: (ast.NotEq,),
    ast.NotEq: (ast.Eq,),
    ast.Is: (ast.IsNot,),
    ast.IsNot: (ast.Is,),
    ast.In: (ast.NotIn,),
    ast.NotIn: (ast.In,),
}
_BOOLEANS = {ast.And: ast.Or, ast.Or: ast.And}


@dataclass(frozen=True)
class Mutant:
    """One changed copy of a listing function, as a student file that defines only it."""

    function: str
    kind: str  #: operator, comparison, boolean, sign, constant or argument
    line: int  #: the changed expression's line in the listing module
    before: str  #: the expression as the listing has it
    after: str  #: the expression changed
    source: str  #: a student file: the listing module's imports, then the changed function

    @property
    def name(self) -> str:
        return f"{self.function}:{self.kind}:{self.line} {self.before} -> {self.after}"


class _Sites(ast.NodeTransformer):
    """Walks a function's tree; counts the changes it could make, and makes the ``target``-th one."""

    def __init__(self, target: int = -1):
        self.target, self.count = target, 0
        self.found: list[tuple[str, ast.AST, ast.AST]] = []  #: (kind, the node before, after) of each change

    def _offer(self, kind: str, node: ast.AST, changed: ast.AST) -> ast.AST:
        index = self.count
        self.count += 1
        if self.target < 0:
            self.found.append((kind, node, changed))
        return changed if index == self.target else node

    # what is not code: left alone
    def visit_arg(self, node):
        return node

    def visit_FunctionDef(self, node):
        body = node.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]  # the docstring
        node.body[len(node.body) - len(body) :] = [self.visit(statement) for statement in body]
        node.returns = node.returns  # the annotation, as it was
        return node

    def visit_BinOp(self, node):
        node = self.generic_visit(node)
        for other in _OPERATORS.get(type(node.op), ()):
            node = self._offer("operator", node, ast.BinOp(node.left, other(), node.right))
        return node

    def visit_AugAssign(self, node):
        node = self.generic_visit(node)
        for other in _OPERATORS.get(type(node.op), ()):
            node = self._offer("operator", node, ast.AugAssign(node.target, other(), node.value))
        return node

    def visit_Compare(self, node):
        node = self.generic_visit(node)
        for k, op in enumerate(node.ops):
            for other in _COMPARISONS.get(type(op), ()):
                ops = list(node.ops)
                ops[k] = other()
                node = self._offer("comparison", node, ast.Compare(node.left, ops, node.comparators))
        return node

    def visit_BoolOp(self, node):
        node = self.generic_visit(node)
        return self._offer("boolean", node, ast.BoolOp(_BOOLEANS[type(node.op)](), node.values))

    def visit_UnaryOp(self, node):
        node = self.generic_visit(node)
        if isinstance(node.op, ast.USub):
            return self._offer("sign", node, node.operand)
        if isinstance(node.op, ast.Not):
            return self._offer("boolean", node, node.operand)
        return node

    def visit_Constant(self, node):
        if isinstance(node.value, bool):
            return self._offer("constant", node, ast.Constant(not node.value))
        if isinstance(node.value, (int, float)):
            return self._offer("constant", node, ast.Constant(node.value + 1))
        return node

    def visit_Call(self, node):
        node = self.generic_visit(node)
        for k in range(len(node.args) - 1):
            a, b = node.args[k], node.args[k + 1]
            if isinstance(a, ast.Starred) or isinstance(b, ast.Starred) or ast.dump(a) == ast.dump(b):
                continue
            args = list(node.args)
            args[k], args[k + 1] = b, a
            node = self._offer("argument", node, ast.Call(node.func, args, node.keywords))
        return node


@cache
def mutants(chapter: ChapterContract, function: str) -> tuple[Mutant, ...]:
    """Every mutant of the reference's ``function`` in ``chapter``, in the order of the function's text."""
    reference = reference_namespace(chapter)[function]
    module = inspect.getmodule(reference)
    lines, first = inspect.getsourcelines(reference)
    text = "".join(lines)
    preamble = _imports(module, chapter.listings)
    counting = _Sites()
    counting.visit(parse(text).body[0])
    made = []
    for index, (kind, before, after) in enumerate(counting.found):
        tree = parse(text)
        _Sites(index).visit(tree.body[0])
        ast.fix_missing_locations(tree)
        shown_after = _shown(after, before)
        made.append(
            Mutant(
                function,
                kind,
                first - 1 + before.lineno,
                ast.unparse(before),
                shown_after,
                f"{preamble}\n\n{ast.unparse(tree)}\n",
            )
        )
    return tuple(made)


#: The file in a chapter's folder that lists its equivalent mutants, each with why no probe can kill it.
EQUIVALENT_FILE = "equivalent_mutants.toml"


@cache
def equivalent_mutants(chapter: ChapterContract) -> dict[str, str]:
    """The chapter's equivalent mutants (``EQUIVALENT_FILE``): name -> why; each must name a mutant there is."""
    path = chapter.path.parent / EQUIVALENT_FILE
    if not path.is_file():
        return {}
    data = read_toml(path, ContractError, EQUIVALENT_FILE)
    table = TomlTable(data, str(path), None)
    table.error = ContractError
    table.check_keys(("equivalent",))
    listed = {}
    names = {m.name for f in chapter.names for m in mutants(chapter, f)}
    for k, row in enumerate(data.get("equivalent", [])):
        where = f"{path}: [[equivalent]] {k + 1}"
        strings = isinstance(row, dict) and all(isinstance(v, str) for v in row.values())
        if not strings or set(row) != {"mutant", "why"}:
            raise ContractError(f"{where}: must hold exactly a mutant name and why it is equivalent (two strings)")
        if row["mutant"] not in names:
            raise ContractError(f"{where}: no mutant {row['mutant']!r} of this chapter's listings (is it stale?)")
        listed[row["mutant"]] = row["why"]
    return listed


def _shown(after: ast.AST, before: ast.AST) -> str:
    shown = copy.copy(after)
    ast.copy_location(shown, before)
    return ast.unparse(ast.fix_missing_locations(shown))


def _imports(module, listings) -> str:
    """The module's imports and constants, its relative imports made absolute: a student file's head.

    Imports from the chapter's other listing modules are left out: those functions are the reference's,
    which the binding gives a file that calls them without defining them."""
    tree = parse(inspect.getsource(module))
    kept = []
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            absolute = _resolve(node, module.__package__)
            if node.module != "__future__" and absolute not in listings:
                kept.append(ast.ImportFrom(absolute, node.names, 0))
        elif isinstance(node, ast.Import):
            kept.append(node)
        elif isinstance(node, ast.Assign | ast.AnnAssign) and not isinstance(node, ast.FunctionDef):
            kept.append(node)
        elif isinstance(node, ast.If):  # if TYPE_CHECKING: annotations only
            continue
    return ast.unparse(ast.fix_missing_locations(ast.Module(kept, []))) if kept else ""


__all__ = ["EQUIVALENT_FILE", "Mutant", "equivalent_mutants", "mutants"]
