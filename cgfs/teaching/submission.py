"""What a submission is: one Python file defining some of the chapter's functions.

The contract (``docs/teaching.md``): a submission may define any of
:data:`CONTRACT`'s functions, each taking exactly the parameters that
:mod:`cgfs.listing` gives it.  Its functions call each other by name; a name it
does not define (or leaves as the starter's ``raise NotImplementedError``) is
the reference's.  This module turns such a file into a :class:`Listings`: every
function of :mod:`cgfs.listing`, with the submission's in place, so that the
reference's ``render`` draws with the student's ``compute_lighting`` and the
student's ``trace_ray`` calls the reference's ``closest_intersection``.

Two namespaces make that work without touching :mod:`cgfs.listing`:

- the reference namespace: a copy of the listing module's globals, with copies
  of its functions bound to it, and the submission's contract functions in it;
- the submission's own module namespace, into which the reference versions of
  the contract functions it lacks are put after it has run.

Both then agree on every contract name.  ``only=`` restricts which of the
submission's functions take part (the rest are the reference's, even inside
the submission's namespace): that is how one function is scored in isolation.

:func:`load_submission` runs the file in this process.  It is meant for a
student's own code (a notebook, ``cgfs.render(..., listings=...)``); checks
and grading never import a submission: they run it in a child process
(:mod:`cgfs.teaching.runner`).
"""

from __future__ import annotations

import ast
import inspect
import types
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

from .. import listing
from ..errors import CgfsError

#: The functions a submission may define, in chapter order.
CONTRACT = ("intersect_ray_sphere", "closest_intersection", "compute_lighting", "reflect_ray", "trace_ray")
#: Largest submission file read, in bytes: far beyond any real solution.
MAX_SOURCE_BYTES = 1_000_000
#: The file name compiled code reports, so tracebacks point at the student's lines.
SOURCE_NAME = "submission.py"


#: The listing module's globals as they were when cgfs loaded, before any submission ran: the
#: reference is built from this copy, so a submission that rebinds ``cgfs.listing.<name>`` changes
#: nothing of the reference's.
_LISTING_GLOBALS = dict(vars(listing))


class SubmissionError(CgfsError):
    """A submission cannot be used: unreadable, does not compile, or breaks the contract."""


def contract_parameters(name: str) -> tuple[str, ...]:
    """The parameter names of contract function ``name``, as :mod:`cgfs.listing` has them."""
    return tuple(inspect.signature(getattr(listing, name)).parameters)


def signature_text(name: str) -> str:
    """``name(a, b, c)``: a contract function's signature, for messages."""
    return f"{name}({', '.join(contract_parameters(name))})"


@dataclass(frozen=True)
class Listings:
    """The chapter's functions, some of them a submission's.

    Attributes are the functions of :mod:`cgfs.listing` (``trace_ray``,
    ``closest_intersection``, ``render``, ...); ``defined`` names the contract
    functions that are the submission's, ``problems`` those it defines but
    that cannot be used (with the reason), and ``source`` where it came from.
    """

    namespace: dict = field(repr=False)
    defined: tuple[str, ...] = ()
    problems: Mapping[str, str] = field(default_factory=dict)
    source: str = "the reference"
    module_globals: dict | None = field(default=None, repr=False)  #: the submission's own namespace

    def rebind(self, name: str, function: Callable) -> Callable:
        """Put ``function`` in force for contract function ``name`` everywhere; returns the one it replaces."""
        previous = self.namespace[name]
        self.namespace[name] = function
        if self.module_globals is not None:
            self.module_globals[name] = function
        return previous

    def __getattr__(self, name: str):
        try:
            return self.namespace[name]
        except KeyError:
            raise AttributeError(name) from None


def reference_listings() -> Listings:
    """The reference: every listing function, rebound to a private namespace."""
    return Listings(_reference_namespace())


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


def load_submission(path: str | Path, only: Iterable[str] | None = None) -> Listings:
    """Run the submission at ``path`` in this process and bind it into the listings.

    Parameters
    ----------
    path : str or Path
        The student's ``.py`` file.
    only : iterable of str, optional
        Contract functions to take from the submission; the rest are the
        reference's.  Default: every contract function it implements.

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
    source = read_source(path)
    return bind_source(source, only=only, source_name=str(path))


def bind_source(source: str, only: Iterable[str] | None = None, source_name: str = SOURCE_NAME) -> Listings:
    """:func:`load_submission` for source text already read."""
    module_globals = run_source(source, source_name)
    found, problems = submitted_functions(module_globals, source)
    if only is not None:
        only = set(only)
        unknown = sorted(only - set(CONTRACT))
        if unknown:
            raise SubmissionError(f"{unknown[0]!r} is not a contract function; choose from {', '.join(CONTRACT)}")
        found = {name: f for name, f in found.items() if name in only}
    return bind_listings(found, module_globals, problems=problems, source=source_name)


def run_source(source: str, source_name: str = SOURCE_NAME) -> dict:
    """Compile and run submission text as a fresh module; its globals."""
    try:
        code = compile(source, source_name, "exec", dont_inherit=True)
    except SyntaxError as exc:
        raise SubmissionError(f"{source_name}: line {exc.lineno}: {exc.msg} (SyntaxError)") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise SubmissionError(f"{source_name}: cannot be compiled ({exc.__class__.__name__})") from None
    module_globals = {"__name__": "submission", "__file__": source_name, "__builtins__": __builtins__}
    try:
        exec(code, module_globals)
    except SystemExit as exc:
        raise SubmissionError(f"{source_name}: exits while it is loaded (SystemExit {exc.code!r})") from None
    except Exception as exc:
        line = _submission_line(exc.__traceback__, source_name)
        raise SubmissionError(
            f"{source_name}{line}: raises {exc.__class__.__name__} while it is loaded: {exc}"
        ) from None
    return module_globals


def submitted_functions(module_globals: Mapping[str, object], source: str) -> tuple[dict, dict]:
    """The usable contract functions a module defines, and the problems of the others.

    A name that holds the starter's stub (a body that only raises
    ``NotImplementedError``, or only ``pass`` / ``...``) is not implemented
    and is left to the reference.  A name that is not a function, or whose
    parameters do not accept the contract's arguments, is a problem.
    """
    stubs = stub_definitions(source)
    found, problems = {}, {}
    for name in CONTRACT:
        if name not in module_globals:
            continue
        f = module_globals[name]
        code = getattr(f, "__code__", None)
        if code is not None and (name, code.co_firstlineno) in stubs:
            continue
        problem = signature_problem(name, f)
        if problem:
            problems[name] = problem
        else:
            found[name] = f
    return found, problems


def signature_problem(name: str, f: object) -> str | None:
    """Why ``f`` cannot stand in for contract function ``name``, or ``None``."""
    if not callable(f):
        return f"{name} is a {type(f).__name__}, not a function; the contract is {signature_text(name)}"
    try:
        signature = inspect.signature(f)
    except (TypeError, ValueError):
        return f"{name}: its parameters cannot be read; the contract is {signature_text(name)}"
    expected = contract_parameters(name)
    try:
        signature.bind(*expected)
    except TypeError:
        shown = ", ".join(signature.parameters)
        return f"{name}({shown}) does not take the contract's arguments {signature_text(name)}"
    return None


def stub_definitions(source: str) -> set[tuple[str, int]]:
    """``(name, first line)`` of top-level contract functions whose body is a stub."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return set()
    stubs = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in CONTRACT and _is_stub(node.body):
            first_line = node.decorator_list[0].lineno if node.decorator_list else node.lineno
            stubs.add((node.name, first_line))
    return stubs


def _is_stub(body: list[ast.stmt]) -> bool:
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]  # the docstring
    if not body:
        return True
    if len(body) != 1:
        return False
    statement = body[0]
    if isinstance(statement, ast.Pass):
        return True
    if isinstance(statement, ast.Expr) and isinstance(statement.value, ast.Constant) and statement.value.value is ...:
        return True
    if isinstance(statement, ast.Raise) and statement.exc is not None:
        exc = statement.exc.func if isinstance(statement.exc, ast.Call) else statement.exc
        return isinstance(exc, ast.Name) and exc.id == "NotImplementedError"
    return False


def bind_listings(
    functions: Mapping[str, Callable],
    module_globals: dict | None = None,
    *,
    problems: Mapping[str, str] | None = None,
    source: str = SOURCE_NAME,
) -> Listings:
    """The listings with ``functions`` (contract name -> callable) in place of the reference's.

    ``module_globals`` is the submission's namespace: every contract name in
    it is set to the function now in force, so a submission calling a
    function it does not define (or one excluded from ``functions``) reaches
    the reference's.
    """
    namespace = _reference_namespace()
    namespace.update(functions)
    if module_globals is not None:
        for name in CONTRACT:
            module_globals[name] = namespace[name]
    defined = tuple(n for n in CONTRACT if n in functions)
    return Listings(namespace, defined, dict(problems or {}), source, module_globals)


def _reference_namespace() -> dict:
    """A copy of :mod:`cgfs.listing`'s globals whose functions look names up in the copy."""
    namespace = dict(_LISTING_GLOBALS)
    for name, value in _LISTING_GLOBALS.items():
        if isinstance(value, types.FunctionType) and value.__module__ == listing.__name__:
            copy = types.FunctionType(value.__code__, namespace, name, value.__defaults__, value.__closure__)
            copy.__kwdefaults__ = value.__kwdefaults__
            copy.__doc__ = value.__doc__
            copy.__qualname__ = value.__qualname__
            copy.__module__ = value.__module__
            namespace[name] = copy
    return namespace


def _submission_line(tb, source_name: str) -> str:
    """``", line N"`` of the deepest traceback frame in the submission, or ``""``."""
    line = ""
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == source_name:
            line = f", line {tb.tb_lineno}"
        tb = tb.tb_next
    return line
