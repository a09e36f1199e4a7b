"""What a submission is: one Python file defining some of the chapter's functions, bound in this process.

The contract (``docs/teaching.md``, declared in the chapter's ``chapter.toml``):
a submission may define any of the chapter's graded functions, each taking
exactly the parameters the listings give it.  Its functions call each other
by name; a name it does not define (or leaves as the starter's ``raise
NotImplementedError``) is the reference's.  The binding itself is
:mod:`cgfs.child.binding`, the same code the grading child runs; here the
reference namespace is built from the listing modules in this process
(:func:`cgfs.teaching.material.contract.reference_namespace`), a fresh copy each time, so
the listing modules themselves are never changed.  Every function here takes
the chapter's contract (:func:`cgfs.teaching.material.contract.load_contract`); without
one, the default chapter's.

:func:`load_submission` runs the file in this process.  It is meant for a
student's own code (a notebook, ``cgfs.render(..., listings=...)``); checks
and grading never import a submission: they run it in a child process
(:mod:`cgfs.teaching.checking.runner`) that holds no reference of what it grades.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

from ...child import binding
from ...child.binding import Listings, SubmissionError
from .contract import ChapterContract, contract_of, reference_namespace

__all__ = [
    "Listings",
    "SubmissionError",
    "bind_listings",
    "bind_source",
    "contract_parameters",
    "imported_modules",
    "load_submission",
    "modules_beside",
    "read_source",
    "reference_listings",
    "signature_text",
]

#: Largest submission file read, in bytes: far beyond any real solution.
MAX_SOURCE_BYTES = 1_000_000
#: The file name compiled code reports when no other is given.
SOURCE_NAME = "submission.py"


def contract_parameters(name: str, chapter: ChapterContract | int | str | None = None) -> tuple[str, ...]:
    """The parameter names of contract function ``name``."""
    return contract_of(chapter).contract.function(name).parameters


def signature_text(name: str, chapter: ChapterContract | int | str | None = None) -> str:
    """``name(a, b, c)``: a contract function's signature, for messages."""
    return contract_of(chapter).contract.function(name).signature


def reference_listings(chapter: ChapterContract | int | str | None = None) -> Listings:
    """The reference: every listing function, rebound to a private namespace."""
    chapter = contract_of(chapter)
    return Listings(reference_namespace(chapter), contract_names=chapter.contract.names)


def read_source(path: str | Path) -> str:
    """The text of a submission file, or a one-line :class:`SubmissionError`."""
    path = Path(path)
    if not path.exists():
        raise SubmissionError(f"{path}: no such submission file")
    if not path.is_file():
        raise SubmissionError(f"{path}: not a regular file (a submission is one .py file)")
    if path.stat().st_size > MAX_SOURCE_BYTES:
        raise SubmissionError(f"{path}: larger than {MAX_SOURCE_BYTES // 1000} KB; a submission is one .py file")
    try:
        with path.open("rb") as f:
            raw = f.read(MAX_SOURCE_BYTES + 1)
    except OSError as exc:
        raise SubmissionError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SubmissionError(f"{path}: not UTF-8 text (byte {exc.start})") from None


#: The most modules of its own a submission's file may import (each at most MAX_SOURCE_BYTES).
MAX_OWN_MODULES = 20


def imported_modules(source: str, available: Mapping[str, Callable[[], str | None]]) -> dict[str, str]:
    """The files beside a submission that it imports, directly or through each other: name -> text.

    ``available`` maps a module name (``myvec`` for ``myvec.py``) to a
    function reading its text (None where it cannot be read).  Only names the
    code imports are read, at most :data:`MAX_OWN_MODULES`; a name of the
    standard library, numpy or cgfs is never one of them, nor one that is not
    a Python identifier.  Nothing is run: the imports are read from the
    syntax tree.
    """
    import ast
    import sys

    from ...child.syntax import parse

    reserved = set(sys.stdlib_module_names) | {"cgfs", "numpy", "np"}
    found: dict[str, str] = {}
    queue = [source]
    while queue and len(found) < MAX_OWN_MODULES:
        try:
            tree = parse(queue.pop())
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name.split(".")[0] for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module.split(".")[0]]
            else:
                continue
            for name in names:
                if name in found or name in reserved or name not in available or not name.isidentifier():
                    continue
                text = available[name]()
                if text is not None and len(found) < MAX_OWN_MODULES:
                    found[name] = text
                    queue.append(text)
    return found


def modules_beside(path: str | Path) -> dict[str, Callable[[], str | None]]:
    """The ``.py`` files in the folder of the submission at ``path`` (itself left out), each readable once asked:
    what :func:`imported_modules` may serve to ``cgfs check``.  Links and files that are not plain are left out."""
    path = Path(path)
    found = {}
    try:
        entries = list(path.resolve().parent.iterdir())
    except OSError:
        return {}
    for entry in entries:
        if entry.suffix == ".py" and entry.name != path.name and entry.stem.isidentifier() and not entry.is_symlink():

            def read(entry=entry):
                try:
                    return read_source(entry)
                except SubmissionError:
                    return None

            found[entry.stem] = read
    return found


def load_submission(
    path: str | Path, only: Iterable[str] | None = None, chapter: ChapterContract | int | str | None = None
) -> Listings:
    """Run the submission at ``path`` in this process and bind it into the listings.

    Parameters
    ----------
    path : str or Path
        The student's ``.py`` file.
    only : iterable of str, optional
        Contract functions to take from the submission; the rest are the
        reference's.  Default: every contract function it implements.
    chapter : ChapterContract, int or str, optional
        The chapter the file is for: a contract, a number (``2``) or a
        chapter folder (default: the default chapter).

    Returns
    -------
    Listings
        ``render``, ``trace_ray`` and the rest, ready to call.  A function
        whose signature breaks the contract is left out and named in
        ``problems``.

    Raises
    ------
    SubmissionError
        The file cannot be read or compiled, or raises while it runs.
    """
    return bind_source(read_source(path), only=only, source_name=Path(path).name, chapter=chapter)


def bind_source(
    source: str,
    only: Iterable[str] | None = None,
    source_name: str = SOURCE_NAME,
    chapter: ChapterContract | int | str | None = None,
) -> Listings:
    """:func:`load_submission` for source text already read."""
    chapter = contract_of(chapter)
    return binding.bind_source(
        source, reference_namespace(chapter), chapter.contract, only=only, source_name=source_name
    )


def bind_listings(
    functions: Mapping[str, Callable],
    module_globals: dict | None = None,
    *,
    problems: Mapping[str, str] | None = None,
    source: str = SOURCE_NAME,
    chapter: ChapterContract | int | str | None = None,
) -> Listings:
    """The listings with ``functions`` (contract name -> callable) in place of the reference's."""
    chapter = contract_of(chapter)
    return binding.bind_functions(
        functions, reference_namespace(chapter), chapter.contract, module_globals, problems=problems, source=source
    )
