"""The grader's threads parse Python at once (a batch's workers, the checker's preparing and judging threads).

CPython 3.11's AST constructor keeps its recursion depth in state every
thread shares; a finalizer run by the garbage collector mid-construction lets
another thread parse, and one of them then fails with ``SystemError: AST
constructor recursion depth mismatch`` (python/cpython gh-106905). It failed
a check of a batch once. :func:`cgfs.child.syntax.parse` holds a lock while
a tree is built, and every parse of cgfs goes through it.
"""

import re
from pathlib import Path

from cgfs.child.syntax import parse

ROOT = Path(__file__).resolve().parents[1]


def test_the_grader_parses_only_through_the_lock():
    raw = [f"{p.relative_to(ROOT)}:{n}" for p in (ROOT / "cgfs").rglob("*.py") if p.name != "syntax.py"
           for n, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1)
           if re.search(r"\bast\.parse\(", line)]  # fmt: skip
    assert raw == [], raw
    for folder in ("reference", "chapters"):  # the rest of the package, shipped as cgfs.reference and cgfs.chapters
        assert not [p for p in (ROOT / folder).rglob("*.py") if "ast.parse(" in p.read_text(encoding="utf-8")]


def test_the_locked_parse_is_ast_parse():
    tree = parse("def f(x):\n    return x + 1\n")
    assert tree.body[0].name == "f" and tree.body[0].body[0].value.op.__class__.__name__ == "Add"
