"""``ast.parse`` that threads may share.

CPython 3.11 keeps the recursion depth of its AST constructor in state shared
by every thread of the interpreter, so two threads parsing at once can fail
with ``SystemError: AST constructor recursion depth mismatch`` (python/cpython
gh-106905; a batch's workers, the checker's preparing thread and the judging
thread all parse). Every parse of the grader goes through :func:`parse`,
which holds one lock while the tree is built.
"""

from __future__ import annotations

import ast
import threading

_lock = threading.Lock()


def parse(source: str, filename: str = "<unknown>") -> ast.Module:
    """``ast.parse(source)``, one thread at a time."""
    with _lock:
        return ast.parse(source, filename)
