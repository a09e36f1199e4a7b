"""Noticing a submission whose text reaches for cgfs's implementation, to say so kindly.

While a function is graded, the child holds no implementation of it but the
student's (``docs/sandbox.md``), so handing in cgfs's own code cannot score:
an import of ``cgfs.listing`` fails there, and nothing else computes the
function.  What this module finds is only a note for the student and the
instructor ("this imports trace_ray from cgfs.listing"): it never changes a
point.  It covers a function imported or aliased from cgfs's implementation
(``from cgfs.listing import trace_ray``), a wrapper that calls into it
(``return listing.trace_ray(...)``, ``cgfs.render(...)``) and cgfs's source
read and run (``inspect.getsource``, a string naming ``listing.py``).  Code
that merely resembles the listing is not reuse: the pseudocode is public; a
docstring or comment that names a file is not either.

:func:`static_reuse` reads the source's syntax tree in the trusted process
(nothing runs), in time linear in its size, and not at all past
:data:`MAX_SOURCE` characters or :data:`MAX_NODES` syntax nodes: the note is
a courtesy, and a hostile hand-in must not hold the grader.  The student API
(:data:`cgfs.teaching.isolation.child_runtime.STUDENT_API`) is allowed.
"""

from __future__ import annotations

import ast
import re

from ...child.syntax import parse
from ..isolation.child_runtime import STUDENT_API
from ..material.contract import ChapterContract, load_contract

#: Attributes of ``cgfs`` (or an alias of it) that reach its implementation (and the chapter's listing modules).
_FORBIDDEN_ATTRIBUTES = {
    "listing",
    "model",
    "fast",
    "rendering",
    "render",
    "render_canvas",
    "teaching",
    "reference",
    "kernel",
    "compiled",
    "__file__",
    "__path__",
    "__loader__",
    "__spec__",
}
#: Modules whose import is cgfs's implementation (everything of cgfs but the student API).
_ALLOWED_MODULES = {"cgfs"} | {f"cgfs.{name}" for name in STUDENT_API}
#: Names from the package itself that are allowed (``from cgfs import Interval``).
_ALLOWED_FROM_CGFS = {
    "vector",
    "scene",
    "interval",
    "options",
    "Interval",
    "Sphere",
    "Scene",
    "AmbientLight",
    "PointLight",
    "DirectionalLight",
    "RenderOptions",
    "errors",
    "pixels",
}
_FORBIDDEN_TEXT = re.compile(
    r"cgfs[./](listing|fast|rendering|teaching|reference|kernel|compiled)|"
    r"\b(listing|fast)\.py\b"
)
_FORBIDDEN_NAMES = {"getsource", "getsourcelines", "getsourcefile", "reload"}
#: Past these, no note is looked for (it changes no point).
MAX_SOURCE = 200_000
MAX_NODES = 60_000


def static_reuse(source: str, chapter: ChapterContract | None = None) -> dict[str, str]:
    """``{function: why}`` for the chapter's graded functions whose code reaches cgfs's implementation."""
    chapter = chapter or load_contract()
    contract = chapter.names
    listing_modules = {m.rsplit(".", 1)[-1] for m in chapter.listings}
    forbidden_attributes = _FORBIDDEN_ATTRIBUTES | listing_modules
    forbidden_text = re.compile(
        _FORBIDDEN_TEXT.pattern + "".join(rf"|cgfs[./]{re.escape(m)}\b|\b{re.escape(m)}\.py\b" for m in listing_modules)
    )
    if len(source) > MAX_SOURCE:
        return {}
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return {}
    nodes = list(ast.walk(tree))
    if len(nodes) > MAX_NODES:
        return {}
    cgfs_aliases, tainted = set(), {}
    # Strings that are statements of their own (docstrings, commented-out text) are no code.
    prose = {id(n.value) for n in nodes if isinstance(n, ast.Expr) and isinstance(n.value, ast.Constant)}
    for node in nodes:
        if isinstance(node, ast.Import):
            for alias in node.names:
                bound = alias.asname or alias.name.split(".")[0]
                if alias.name in _ALLOWED_MODULES or not alias.name.startswith("cgfs"):
                    if alias.name == "cgfs" or (alias.asname is None and alias.name.startswith("cgfs.")):
                        cgfs_aliases.add(bound)
                    continue
                if alias.asname is None:
                    cgfs_aliases.add(bound)  # import cgfs.listing binds cgfs; cgfs.listing... is caught below
                else:
                    tainted[bound] = f"imports {alias.name}"
        elif isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "cgfs":
            for alias in node.names:
                bound = alias.asname or alias.name
                if node.module in _ALLOWED_MODULES - {"cgfs"} or (
                    node.module == "cgfs" and alias.name in _ALLOWED_FROM_CGFS
                ):
                    continue
                if alias.name == "*":
                    for name in contract:
                        tainted[name] = f"imports everything from {node.module}"
                else:
                    tainted[bound] = f"imports {alias.name} from {node.module}"

    def events(body: ast.AST) -> list[tuple[str, str]]:
        """What in ``body`` may make it reuse, in the order :func:`ast.walk` meets it: a name to look up
        among the tainted (``("name", id)``), or a reason of its own (``("why", text)``)."""
        found = []
        for node in ast.walk(body):
            if isinstance(node, ast.Name) and node.id not in contract:  # another chapter function: not reuse
                found.append(("name", node.id))
            if isinstance(node, ast.Name) and node.id in _FORBIDDEN_NAMES:
                found.append(("why", f"uses {node.id}"))
            if isinstance(node, ast.Attribute):
                if node.attr in _FORBIDDEN_NAMES:
                    found.append(("why", f"uses {node.attr}"))
                root = node
                while isinstance(root, ast.Attribute):
                    if (
                        isinstance(root.value, ast.Name)
                        and root.value.id in cgfs_aliases
                        and root.attr in forbidden_attributes
                    ):
                        found.append(("why", f"calls into {root.value.id}.{root.attr}"))
                        break
                    root = root.value
            if (
                isinstance(node, ast.Constant)
                and isinstance(node.value, str)
                and id(node) not in prose
                and forbidden_text.search(node.value)
            ):
                found.append(("why", f"names cgfs's source ({node.value[:40]!r})"))
        return found

    # Module-level names tainted by what they are bound to, to a fixed point (helpers calling helpers):
    # each statement is walked once, and looked at again only when a name it uses becomes tainted, so a
    # chain of thousands of helpers costs its length, not its square.
    top = [
        n
        for n in tree.body
        if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Assign, ast.AnnAssign))
    ]
    seen = [events(node) for node in top]
    users: dict[str, list[int]] = {}
    for k, found in enumerate(seen):
        for kind, what in found:
            if kind == "name":
                users.setdefault(what, []).append(k)
    pending = list(range(len(top)))[::-1]
    while pending:
        k = pending.pop()
        names = _bound_names(top[k])
        if all(n in tainted for n in names):
            continue
        why = next((w if kind == "why" else tainted[w] for kind, w in seen[k] if kind == "why" or w in tainted), None)
        if why:
            for n in names:
                if n not in tainted:
                    tainted[n] = why
                    pending.extend(users.get(n, ())[::-1])
    return {name: tainted[name] for name in contract if name in tainted}


def _bound_names(node: ast.AST) -> list[str]:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return [node.name]
    targets = node.targets if isinstance(node, ast.Assign) else [node.target]
    return [n.id for t in targets for n in ast.walk(t) if isinstance(n, ast.Name)]
