"""The package's doors: the import graph has no cycle, and ``import cgfs`` offers its names lazily.

The graph is read from the source, not from a running interpreter: every ``import`` statement of
every module, at module level or inside a function, is an edge.  A function-level import hides a
cycle from Python (it runs after both modules have loaded) but not from a reader, so it counts.
A module that calls ``importlib.import_module`` imports each of the project's modules it names in
a string (``cgfs.cli``'s command groups).  A name a package hands out through a ``lazy_loader``
stub (``cgfs/__init__.pyi``) is an edge of whoever imports that name, to the module that defines
it: importing the package itself loads nothing behind its names.  The packages and their folders
come from ``pyproject.toml`` (``cgfs.reference`` is ``reference/``, ``cgfs.chapters`` is
``chapters/``); a chapter's ``probes.py``, which the harness loads by its path, is read too.
"""

import ast
import importlib.metadata
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import cgfs

from .paths import ROOT

#: Cycles that remain, each as the set of its modules: the test fails on any other, and once one
#: of these is gone (then strike it here).  None remains: runner -> tasks -> trace -> runner went
#: when the child's protocol and recording moved into cgfs.child.
KNOWN_CYCLES: set[frozenset[str]] = set()


def package_folders() -> dict[str, Path]:
    """Each top-level package folder of the project, by package name, as pyproject.toml maps them."""
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    return {package: ROOT / folder for package, folder in setuptools["package-dir"].items()}


def module_files() -> dict[str, list[Path]]:
    """Every module of the project by dotted name: its ``.py`` file and, for a package, its ``.pyi`` stub."""
    modules: dict[str, list[Path]] = {}
    for package, folder in package_folders().items():
        for path in sorted([*folder.rglob("*.py"), *folder.rglob("*.pyi")]):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules.setdefault(".".join([package, *parts]), []).append(path)
    return modules


def lazy_names(stub: Path, package: str) -> dict[str, str]:
    """The names a ``lazy_loader`` stub hands out, each with the module that defines it."""
    names = {}
    for node in ast.parse(stub.read_text()).body:
        if isinstance(node, ast.ImportFrom):
            assert node.level == 1 and node.module, f"{stub}: lazy_loader takes only 'from .module import name'"
            names.update({alias.name: f"{package}.{node.module}" for alias in node.names})
    return names


def _absolute(module: str, is_package: bool, level: int, name: str | None) -> str:
    """The absolute module name of ``from <level dots><name> import ...`` written in ``module``."""
    if level == 0:
        return name or ""
    parts = module.split(".") if is_package else module.split(".")[:-1]
    parts = parts[: len(parts) - (level - 1)]
    return ".".join([*parts, *([name] if name else [])])


def import_graph() -> dict[str, set[str]]:
    """Module -> the project's modules it imports anywhere in its source."""
    files = module_files()
    lazy = {
        package: lazy_names(stub, package)
        for package, paths in files.items()
        for stub in paths
        if stub.suffix == ".pyi"
    }

    def target(module: str, name: str) -> str | None:
        """What ``from module import name`` loads: a submodule, a lazily handed-out name's module, or the module."""
        if f"{module}.{name}" in files:
            return f"{module}.{name}"
        if name in lazy.get(module, {}):
            return lazy[module][name]
        return module if module in files else None

    graph = {}
    for module, paths in files.items():
        edges = set()
        for path in paths:
            if path.suffix == ".pyi":
                continue  # its imports are lazy: edges of whoever uses the names (above)
            tree = ast.parse(path.read_text(), filename=str(path))
            bound = {}  # local name -> a package with lazy names, as bound by `import cgfs`
            for node in ast.walk(tree):
                if isinstance(node, ast.Import):
                    for alias in node.names:
                        if alias.name in files:
                            edges.add(alias.name)
                        if alias.name in lazy and alias.asname is None and "." not in alias.name:
                            bound[alias.name] = alias.name
                        elif alias.name in lazy and alias.asname:
                            bound[alias.asname] = alias.name
                elif isinstance(node, ast.ImportFrom):
                    source = _absolute(module, path.name == "__init__.py", node.level, node.module)
                    edges.update(t for alias in node.names if (t := target(source, alias.name)))
            for node in ast.walk(tree):  # `cgfs.render(...)` after `import cgfs` imports cgfs.rendering
                if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in bound:
                    edges.add(target(bound[node.value.id], node.attr))
            if _calls_import_module(tree):  # the modules it may load by name: every one it names in a string
                edges.update(n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and n.value in files)
        graph[module] = edges - {module, None}
    return graph


def _calls_import_module(tree: ast.AST) -> bool:
    return any(
        isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) == "import_module"
        for node in ast.walk(tree)
    )


def cycles(graph: dict[str, set[str]]) -> set[frozenset[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], set()
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, successors = work[-1]
            step = next(successors, None)
            if step is not None:
                if step not in index:
                    index[step] = low[step] = len(index)
                    stack.append(step)
                    on_stack.add(step)
                    work.append((step, iter(sorted(graph.get(step, ())))))
                elif step in on_stack:
                    low[node] = min(low[node], index[step])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = set()
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.add(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.add(frozenset(component))
    return found


def test_the_import_graph_has_no_cycle_but_the_known_ones():
    found = cycles(import_graph())
    new = [sorted(c) for c in found - KNOWN_CYCLES]
    gone = [sorted(c) for c in KNOWN_CYCLES - found]
    assert not new, f"import cycles (function-level imports count): {new}"
    assert not gone, f"these cycles are gone: strike them from KNOWN_CYCLES: {gone}"


#: The harness's rooms (cgfs/teaching/*/), and the other rooms each may import: the layering a reader
#: sees in the folder names.  Grading uses checking (and the step-through, for each feedback's page), never
#: the reverse; isolation knows no chapter, check or grade; material is read by everyone and reads no one.
ROOM_RULES = {
    "isolation": set(),
    "material": set(),
    "checking": {"material", "isolation"},
    "stepthrough": {"material", "checking"},
    "grading": {"material", "isolation", "checking", "stepthrough"},
    "gradescope": {"material", "checking", "grading"},
}


def room_of(module: str) -> str | None:
    """The harness room a module lives in (``cgfs.teaching.checking.plan`` -> ``checking``), or None."""
    parts = module.split(".")
    return parts[2] if parts[:2] == ["cgfs", "teaching"] and len(parts) > 3 else None


def reach(graph: dict[str, set[str]], start: str) -> set[str]:
    """Every module that importing ``start`` may load (function-level imports included)."""
    seen, todo = set(), [start]
    while todo:
        for nxt in graph.get(todo.pop(), ()):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def test_each_room_of_the_harness_imports_only_the_rooms_below_it():
    graph = import_graph()
    rooms = {room_of(m) for m in graph} - {None}
    assert rooms == set(ROOM_RULES), f"a room without a rule (or a rule without a room): {rooms ^ set(ROOM_RULES)}"
    crossing = sorted(
        f"{module} -> {target}"
        for module, targets in graph.items()
        if (room := room_of(module))
        for target in targets
        if (other := room_of(target)) and other != room and other not in ROOM_RULES[room]
    )
    assert not crossing, f"imports across rooms that the layering forbids: {crossing}"


def test_isolation_reaches_no_chapter_and_nothing_else_of_the_harness():
    """Whatever a sandbox module loads, directly or not, is the core's or the sandbox's own."""
    graph = import_graph()
    for module in (m for m in graph if room_of(m) == "isolation"):
        loaded = reach(graph, module)
        foreign = sorted(m for m in loaded if m.startswith(("cgfs.chapters", "cgfs.child", "cgfs.reference"))
                         or (m.startswith("cgfs.teaching") and room_of(m) != "isolation"))  # fmt: skip
        assert not foreign, f"{module} loads {foreign}"


def test_checking_never_loads_grading_and_the_core_never_loads_the_harness():
    graph = import_graph()
    for module in (m for m in graph if room_of(m) == "checking"):
        assert not {room_of(m) for m in reach(graph, module)} & {"grading", "gradescope"}, module
    core = [m for m in graph if m.startswith("cgfs.") and m.count(".") == 1 and m not in ("cgfs.cli", "cgfs.teaching")]
    for module in core + ["cgfs"]:
        harness = sorted(m for m in graph[module] if m.startswith(("cgfs.teaching", "cgfs.reference")))
        assert not harness, f"{module} imports {harness}: only the command line loads the harness and the cross-check"


def test_the_graph_sees_every_kind_of_import():
    """The walk finds what it must: package folders, relative and function-level imports, lazy names."""
    files = module_files()
    assert {"cgfs.reference.report", "cgfs.chapters", "cgfs.teaching.isolation.sandbox", "cgfs.parallel"} <= set(files)
    graph = import_graph()
    assert "cgfs.reference.report" in graph["cgfs.reference.conformance.run"]  # inside run_conformance
    assert "cgfs.rendering" in graph["cgfs.reference.conformance.framework"]  # from cgfs.rendering import ...
    assert "cgfs.teaching.checking.runner" in graph["cgfs.teaching.checking.checker"]  # from .runner import ...
    assert "cgfs" in graph["cgfs.cli"]  # from . import __version__: the package, not what it hands out
    assert {"cgfs.teaching.cli", "cgfs.reference.cli"} <= graph["cgfs.cli"]  # importlib.import_module(name)
    assert graph["cgfs"] == set()  # import cgfs loads nothing behind its names
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == {frozenset("abc")}
    assert cycles({"a": {"b"}, "b": set()}) == set()


def test_the_stub_is_the_front_door():
    """Every name of ``cgfs.__all__`` is in the stub, and resolves to the object its module defines."""
    stub = lazy_names(Path(cgfs.__file__).with_suffix(".pyi"), "cgfs")
    assert sorted(cgfs.__all__) == sorted(stub) and sorted(dir(cgfs)) == sorted(stub)
    for name, module in stub.items():
        assert getattr(cgfs, name) is getattr(importlib.import_module(module), name), name
    with pytest.raises(AttributeError):
        cgfs.no_such_name  # noqa: B018


def test_import_cgfs_loads_nothing_behind_its_names():
    code = (
        "import json, sys; before = set(sys.modules); import cgfs; "
        "print(json.dumps(sorted(m for m in set(sys.modules) - before if m == 'numpy' or m.startswith('cgfs.'))))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert json.loads(done.stdout) == []


def test_the_version_is_written_once():
    assert importlib.metadata.version("cgfs") == cgfs.__version__
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]


@pytest.mark.parametrize("room", sorted(ROOM_RULES))
def test_each_room_s_public_face_is_its_stub_and_loads_nothing_until_used(room):
    """A room with a public face hands out its names through a lazy_loader stub, each the object its module
    defines; importing the room loads none of its modules."""
    package = f"cgfs.teaching.{room}"
    stub = ROOT / "cgfs" / "teaching" / room / "__init__.pyi"
    if not stub.exists():
        assert room == "gradescope"  # no public face: its command and the script the autograder runs
        return
    names = lazy_names(stub, package)
    loaded_now = f"sorted(m for m in sys.modules if m.startswith('{package}.'))"
    code = f"import json, sys; import {package} as room; print(json.dumps([sorted(room.__all__), {loaded_now}]))"
    exported, loaded = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                                 check=True).stdout)  # fmt: skip
    assert exported == sorted(names) and loaded == []
    for name, module in names.items():
        assert getattr(importlib.import_module(package), name) is getattr(importlib.import_module(module), name)
