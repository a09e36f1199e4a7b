"""Chapter 2's mistakes that are made by rewriting the reference function's syntax tree.

``mistakes.toml`` names one of these with ``rewrite = "NAME"``.  Each takes the
``ast.FunctionDef`` of the reference's function (after the text edits of any
other mistakes made with it) and changes it in place; it raises
``LookupError`` when the code it changes is not there, so a combination that
cannot be made is skipped rather than made wrongly.
"""

from __future__ import annotations

import ast


def _names(node: ast.AST) -> set[str]:
    return {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}


def _returned_tuple(function: ast.FunctionDef) -> ast.Tuple:
    found = next((n for n in function.body if isinstance(n, ast.Return) and isinstance(n.value, ast.Tuple)), None)
    if found is None or len(found.value.elts) != 3:
        raise LookupError("no return of a 3-tuple")
    return found.value


def negate_viewport_y(function: ast.FunctionDef) -> None:
    """CanvasToViewport with the viewport's y the other way round (as if canvas y pointed down)."""
    elts = _returned_tuple(function).elts
    elts[1] = ast.UnaryOp(ast.USub(), elts[1])


def scene_canvas_size(function: ast.FunctionDef) -> None:
    """CanvasToViewport that divides by the scene file's canvas size instead of the canvas being drawn."""
    swapped = 0
    for node in ast.walk(_returned_tuple(function)):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "options":
            if node.attr in ("width", "height"):
                node.value.id = "scene"
                node.attr = f"canvas_{node.attr}"
                swapped += 1
    if not swapped:
        raise LookupError("no options.width or options.height in the returned point")


def _root_test(function: ast.FunctionDef, root: str) -> tuple[list, ast.If]:
    loop = next((n for n in function.body if isinstance(n, ast.For)), None)
    if loop is None:
        raise LookupError("no loop over the spheres")
    test = next((n for n in loop.body if isinstance(n, ast.If) and root in _names(n.test)), None)
    if test is None:
        raise LookupError(f"no test of {root}")
    return loop.body, test


def drop_second_root_test(function: ast.FunctionDef) -> None:
    """TraceRay without the test of ``t2``: only ``t1`` (the root with +sqrt) can be the hit."""
    body, test = _root_test(function, "t2")
    body.remove(test)


def drop_first_root_test(function: ast.FunctionDef) -> None:
    """TraceRay without the test of ``t1``: only ``t2`` (the root with -sqrt) can be the hit."""
    body, test = _root_test(function, "t1")
    body.remove(test)
