"""Chapter 4's mistakes that are made by rewriting the reference function's syntax tree.

``mistakes.toml`` names one of these with ``rewrite = "NAME"``.  Each takes the
``ast.FunctionDef`` of the reference's function (after the text edits of any
other mistakes made with it) and changes it in place; it raises
``LookupError`` when the code it changes is not there, so a combination that
cannot be made is skipped rather than made wrongly.

A rewrite is the form for a mistake that removes or restructures a whole
statement: as a text edit it would have to quote that statement, and so
collide with every other mistake that edits a word inside it.
"""

from __future__ import annotations

import ast


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def drop_first_root_test(function: ast.FunctionDef) -> None:
    """ClosestIntersection without the test of ``t1``: only ``t2`` can be the hit."""
    loop = next((n for n in function.body if isinstance(n, ast.For)), None)
    if loop is None:
        raise LookupError("no loop over the spheres")
    test = next((n for n in loop.body if isinstance(n, ast.If) and "t1" in _names(n.test)), None)
    if test is None:
        raise LookupError("no test of t1")
    loop.body.remove(test)


def return_local_colour(function: ast.FunctionDef) -> None:
    """TraceRay that never reflects: it returns its local colour as soon as it has it."""
    at = next(
        (
            k
            for k, n in enumerate(function.body)
            if isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "local_color" for t in n.targets)
        ),
        None,
    )
    if at is None:
        raise LookupError("no assignment to local_color")
    function.body[at + 1 :] = [ast.Return(ast.Name("local_color", ast.Load()))]
