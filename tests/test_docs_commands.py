"""The commands the README, docs/ and the exercises' READMEs show are commands cgfs takes, as written.

Every ``cgfs ...`` line of their shell blocks is parsed by cgfs's own argument
parser, so a renamed flag or subcommand fails here; every path it names in the
checkout must exist; and the ones that finish in a moment (listings, help)
are run. A doc cannot drift from the program.
"""

import ast
import re
import shlex
from pathlib import Path

import pytest

from cgfs.cli import build_parser

from .paths import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
        *sorted((ROOT / "chapters").glob("*/exercises/README.md"))]  # fmt: skip
#: Subcommands quick enough to run for real from any folder.
RUN = {("exercise", "list"), ("--help",)}


#: Placeholders the docs write, and a value of their shape.
PLACEHOLDERS = {"X,Y": "8,8", "WxH": "64x48", "N": "1"}


def _filled(words: list[str]) -> list[str]:
    """``words`` with usage syntax dropped (``[-o OUT.png]``) and placeholders given values."""
    kept, depth = [], 0
    for word in words:
        depth += word.count("[")
        if depth == 0:
            kept.append(PLACEHOLDERS.get(word, word))
        depth -= word.count("]")
    return kept


def _commands() -> list[tuple[str, list[str]]]:
    found = []
    for doc in DOCS:
        text = doc.read_text(encoding="utf-8")
        for block in re.findall(r"```(?:sh|bash|shell|console)?\n(.*?)```", text, re.S):
            for line in block.replace("\\\n", " ").splitlines():
                line = line.strip().removeprefix("$ ")
                if re.match(r"(\.venv/bin/)?cgfs ", line):  # not "cgfs: error: ..." in a sample of output
                    try:
                        words = _filled(shlex.split(line, comments=True)[1:])
                    except ValueError as e:  # the doc's line is no shell: fails below
                        words = [f"(not shell: {e})"]
                    found.append((f"{doc.relative_to(ROOT)}: {line}", words))
    return found


COMMANDS = _commands()


def test_the_docs_show_commands():
    assert len(COMMANDS) >= 25, len(COMMANDS)  # the README alone shows a dozen


@pytest.mark.parametrize("where, args", COMMANDS, ids=[w for w, _ in COMMANDS])
def test_a_command_in_the_docs_is_one_cgfs_takes(where, args, cli):
    parser = build_parser()
    try:
        parser.parse_args(args)
    except SystemExit as exit_:
        assert exit_.code == 0, f"{where}: cgfs does not take it"  # --help exits 0
    for word in args:  # a path into the checkout that the docs name must be there
        if re.match(r"(chapters|docs|tests|scripts|benchmarks)/", word) and not re.search(r"[A-Z<*]", word):
            assert (ROOT / word).exists(), f"{where}: {word} does not exist"
    if tuple(args[:2]) in RUN or tuple(args[:1]) in RUN:
        code, out, err = cli(args)
        assert code == 0 and out and "Traceback" not in err, (where, err)


def test_a_changed_flag_would_fail_here():
    """The check above can fail: a flag cgfs does not take is refused by the same parser."""
    with pytest.raises(SystemExit) as exit_:
        build_parser().parse_args(["render", "scene.toml", "--recursion-deep", "1"])
    assert exit_.value.code == 2
    assert Path(ROOT / "chapters").is_dir()


def _top_level_names(tree: ast.Module) -> dict[str, ast.AST]:
    """What a module defines or imports at its top level, by name."""
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names[node.name] = node
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for target in node.targets if isinstance(node, ast.Assign) else [node.target]:
                for name in target.elts if isinstance(target, ast.Tuple) else [target]:
                    if isinstance(name, ast.Name):
                        names[name.id] = node
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            for alias in node.names:
                names[(alias.asname or alias.name).split(".")[0]] = node
    return names


def _resolves(reference: str, files: dict[str, list[Path]]) -> bool:
    """Whether ``cgfs.x.y.name`` names a module of the project, or a name (a class's member) one defines."""
    parts = reference.split(".")
    for k in range(len(parts), 0, -1):
        module = ".".join(parts[:k])
        if module not in files:
            continue
        rest = parts[k:]
        if not rest or rest[0].startswith("__"):  # the module itself, or what every module has (__file__)
            return True
        source = next(p for p in files[module] if p.suffix == ".py")
        names = _top_level_names(ast.parse(source.read_text()))
        stub = [p for p in files[module] if p.suffix == ".pyi"]
        if stub:  # a lazy_loader package hands these out too
            names |= _top_level_names(ast.parse(stub[0].read_text()))
        node = names.get(rest[0])
        if node is None:
            return False
        if len(rest) > 1 and isinstance(node, ast.ClassDef):  # Class.member
            members = {n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
            members |= {t.id for n in node.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
            assigned = [t for n in node.body if isinstance(n, ast.Assign) for t in n.targets]
            members |= {t.id for t in assigned if isinstance(t, ast.Name)}
            return rest[1] in members
        return True
    return False


def test_every_module_and_name_of_cgfs_the_docs_and_docstrings_cite_exists():
    """``cgfs.teaching.isolation.sandbox``, ``cgfs.load_submission``: a rename that leaves a doc behind fails here."""
    from .test_imports import module_files

    files = module_files()
    pattern = re.compile(r"\bcgfs(?:\.[A-Za-z_][A-Za-z0-9_]*)+")
    code = [p for folder in ("cgfs", "reference", "chapters") for p in sorted((ROOT / folder).rglob("*.py"))]
    sources = [*DOCS, *code]
    cited = {(m.group(0), str(path.relative_to(ROOT))) for path in sources for m in pattern.finditer(path.read_text())}
    missing = sorted(f"{where}: {name}" for name, where in cited if not _resolves(name.rstrip("."), files))
    assert len(cited) > 150 and not missing, missing
    assert not _resolves("cgfs.teaching.sandbox", files)  # the module before the rooms: the check can fail
    assert not _resolves("cgfs.teaching.checking.answers.nothing", files)
