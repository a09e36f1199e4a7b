"""A student's file bound in among the reference's functions.

A submission may define any of the contract's functions, each taking exactly
the contract's parameters.  Its functions call each other by name; a name it
does not define (or leaves as the starter's ``raise NotImplementedError``) is
the reference's, where the reference is there to stand in.  Two namespaces
make that work:

- the reference namespace: the reference's functions, which look each other
  up there, with the submission's functions put in;
- the submission's own module namespace, into which every contract name is
  then set to the function in force, and every other reference function it
  does not define itself is added (chapter 3's TraceRay calls chapter 2's
  IntersectRaySphere, which a chapter-3 student does not write).

Both agree on every contract name afterwards.  ``only=`` restricts which of the
submission's functions take part: that is how one function is graded in
isolation.  A file's own version of a function an earlier chapter grades
(``Contract.earlier``) is set aside while a function is graded: the
reference's stands in, so a slip there costs nothing in this chapter (it is
checked on its own chapter's probes instead).  Where the whole file runs
(``only=None``: the whole-pipeline image, the step-through) the file's own is
in force, in both namespaces, as in the student's own program.  Inside the
grading sandbox the reference namespace lacks the function being graded
altogether (:mod:`cgfs.teaching.material.contract`), so nothing but the
student's code can answer for it.
"""

from __future__ import annotations

import ast
import functools
import inspect
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field

from ..errors import CgfsError
from .contract import CONTEXT, Contract
from .syntax import parse


class SubmissionError(CgfsError):
    """A submission cannot be used: unreadable, does not compile, or breaks the contract."""


@dataclass(frozen=True)
class Listings:
    """The chapter's functions, some of them a submission's.

    Attributes are the functions of the namespace (``trace_ray``, ``render``,
    ...); ``defined`` names the contract functions that are the submission's,
    ``problems`` those it defines but that cannot be used (with the reason),
    and ``source`` where it came from.
    """

    namespace: dict = field(repr=False)
    defined: tuple[str, ...] = ()
    problems: Mapping[str, str] = field(default_factory=dict)
    source: str = "the reference"
    module_globals: dict | None = field(default=None, repr=False)  #: the submission's own namespace
    contract_names: tuple[str, ...] = ()
    #: the scene and options of the task being run, for stand-ins that fill a dropped parameter
    context: dict = field(default_factory=dict, repr=False)
    #: reference functions (not of the contract) given to the submission's module, which it does not define
    provided: tuple[str, ...] = ()
    #: functions of an earlier chapter (``Contract.earlier``) that the submission defines itself
    own_earlier: tuple[str, ...] = ()

    def rebind(self, name: str, function: Callable) -> Callable | None:
        """Put ``function`` in force for ``name`` everywhere; returns the one it replaces."""
        previous = self.namespace.get(name)
        self.namespace[name] = function
        if self.module_globals is not None and (name in self.contract_names or name in self.provided):
            self.module_globals[name] = function
        return previous

    def __getattr__(self, name: str):
        try:
            return self.namespace[name]
        except KeyError:
            raise AttributeError(name) from None


def run_source(source: str, source_name: str) -> dict:
    """Compile and run submission text as a fresh module; its globals.

    Errors name ``source_name`` (the student's own file name) and the line.
    """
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
        line = submission_line(exc.__traceback__, source_name)
        advice = ""
        if isinstance(exc, ModuleNotFoundError) and (exc.name or "").startswith("cgfs"):
            advice = f"; a graded file may import only the student API ({', '.join(student_api())})"
        raise SubmissionError(
            f"{source_name}{line}: raises {exc.__class__.__name__} while it is loaded: {exc}{advice}"
        ) from None
    return module_globals


def student_api() -> list[str]:
    """The modules of cgfs this process can import besides the child's own (inside the sandbox: the student API)."""
    import pkgutil

    import cgfs

    names = sorted(m.name for m in pkgutil.iter_modules(cgfs.__path__) if m.name != "child")
    return [f"cgfs.{n}" for n in names]


def submitted_functions(module_globals: Mapping[str, object], source: str, contract: Contract) -> tuple[dict, dict]:
    """The usable contract functions a module defines, and the problems of the others.

    A name that holds the starter's stub (a body that only raises
    ``NotImplementedError``, or only ``pass`` / ``...``) is not implemented.
    A name that is not a function, or whose parameters do not accept the
    contract's arguments, is a problem.
    """
    stubs = stub_definitions(source, contract.names)
    found, problems = {}, {}
    for function in contract.functions:
        name = function.name
        if name not in module_globals:
            continue
        f = module_globals[name]
        code = getattr(f, "__code__", None)
        if code is not None and (name, code.co_firstlineno) in stubs:
            continue
        problem = signature_problem(function.name, function.parameters, function.signature, f)
        if problem:
            problems[name] = problem
        else:
            found[name] = f
    return found, problems


def signature_problem(name: str, parameters: tuple[str, ...], signature: str, f: object) -> str | None:
    """Why ``f`` cannot stand in for ``name(parameters)``, or ``None``."""
    if not callable(f):
        return f"{name} is a {type(f).__name__}, not a function; the contract is {signature}"
    try:
        theirs = inspect.signature(f)
    except (TypeError, ValueError):
        return f"{name}: its parameters cannot be read; the contract is {signature}"
    try:
        theirs.bind(*parameters)
    except TypeError:
        shown = ", ".join(theirs.parameters)
        return f"{name}({shown}) does not take the contract's arguments {signature}"
    return None


def stub_definitions(source: str, names: Iterable[str]) -> set[tuple[str, int]]:
    """``(name, first line)`` of top-level functions named in ``names`` whose body is a stub."""
    names = set(names)
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return set()
    stubs = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name in names and _is_stub(node.body):
            first_line = node.decorator_list[0].lineno if node.decorator_list else node.lineno
            stubs.add((node.name, first_line))
    return stubs


def defined_functions(source: str, contract: Contract) -> set[str]:
    """The contract functions ``source`` defines at its top level with a body that is not a stub (no code runs)."""
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return set()
    names = set(contract.names)
    return {
        node.name
        for node in tree.body
        if isinstance(node, ast.FunctionDef) and node.name in names and not _is_stub(node.body)
    }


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


def bind_source(
    source: str,
    namespace: dict,
    contract: Contract,
    *,
    only: Iterable[str] | None = None,
    source_name: str,
) -> Listings:
    """Run ``source`` and bind its contract functions into the reference ``namespace`` (changed in place)."""
    module_globals = run_source(source, source_name)
    found, problems = submitted_functions(module_globals, source, contract)
    if only is not None:
        only = set(only)
        unknown = sorted(only - set(contract.names))
        if unknown:
            raise SubmissionError(
                f"{unknown[0]!r} is not a contract function; choose from {', '.join(contract.names)}"
            )
        found = {name: f for name, f in found.items() if name in only}
    # a stub of an earlier chapter's function (a starter that carries one) is no version of the student's own
    for name, _ in stub_definitions(source, contract.earlier):
        if inspect.isfunction(module_globals.get(name)):
            del module_globals[name]
    return bind_functions(
        found, namespace, contract, module_globals, problems=problems, source=source_name, own_earlier=only is None
    )


def bind_functions(
    functions: Mapping[str, Callable],
    namespace: dict,
    contract: Contract,
    module_globals: dict | None = None,
    *,
    problems: Mapping[str, str] | None = None,
    source: str = "the reference",
    own_earlier: bool = True,
) -> Listings:
    """The listings of ``namespace`` with ``functions`` (contract name -> callable) in place.

    ``module_globals`` is the submission's namespace: every contract name in
    it is set to the function now in force (or removed where there is none),
    so a submission calling a function it does not define reaches the
    reference's, where the reference holds one; every other reference
    function whose name the submission leaves free is added to it.  Of the
    functions an earlier chapter grades, the submission's own are in force
    everywhere where ``own_earlier``, and the reference's where not.
    """
    namespace.update(functions)
    context: dict = {}
    provided, own = [], []
    if module_globals is not None:
        for name in contract.earlier:
            f = module_globals.get(name)
            if name in namespace and inspect.isfunction(f) and f.__globals__ is module_globals:
                own.append(name)
                provided.append(name)  # a rebind (the step-through's recorder) reaches the module too
                if own_earlier:
                    namespace[name] = f
                else:
                    module_globals[name] = namespace[name]
        for name in contract.names:
            broken = module_globals.get(name) if name in (problems or {}) else None
            if name in namespace:
                module_globals[name] = _stand_in(broken, namespace[name], contract, context) or namespace[name]
            else:
                module_globals.pop(name, None)
        for name, f in namespace.items():
            if name not in module_globals and inspect.isfunction(f) and not name.startswith("_"):
                module_globals[name] = f
                provided.append(name)
    defined = tuple(n for n in contract.names if n in functions)
    return Listings(
        namespace, defined, dict(problems or {}), source, module_globals, contract.names, context, tuple(provided),
        tuple(own),
    )  # fmt: skip


def _stand_in(broken, reference: Callable, contract: Contract, context: dict) -> Callable | None:
    """The reference in place of a student's function whose only fault is a dropped scene or options.

    The student's other functions call it the way they wrote it; the stand-in
    takes those arguments by the student's parameter names and fills what was
    dropped from the task being run, so a signature mistake costs only the
    function that has it.  ``None`` where the student's parameters are not a
    subset of the contract's missing only scene or options.
    """
    try:
        theirs = inspect.signature(broken)
    except (TypeError, ValueError):
        return None
    name = getattr(reference, "__name__", "")
    if name not in contract.names:
        return None
    wanted = contract.parameters(name)
    given = tuple(theirs.parameters)
    if not set(given) <= set(wanted) or not set(wanted) - set(given) <= set(CONTEXT):
        return None

    @functools.wraps(reference)
    def stand_in(*args, **kwargs):
        values = theirs.bind(*args, **kwargs).arguments
        missing = [p for p in wanted if p not in values and p not in context]
        if missing:
            raise TypeError(f"{name}() is missing {', '.join(missing)} (the contract is {name}({', '.join(wanted)}))")
        return reference(*(values[p] if p in values else context[p] for p in wanted))

    return stand_in


def submission_line(tb, source_name: str) -> str:
    """``", line N"`` of the deepest traceback frame in the submission, or ``""``.

    Where a call at the file's top level led there, that line is named too:
    ``", line 2 (in canvas_to_viewport, called at line 5)"``.
    """
    frames = []
    while tb is not None:
        if tb.tb_frame.f_code.co_filename == source_name:
            frames.append((tb.tb_frame.f_code.co_name, tb.tb_lineno))
        tb = tb.tb_next
    if not frames:
        return ""
    name, line = frames[-1]
    if len(frames) > 1 and frames[0][0] == "<module>":
        return f", line {line} (in {name}, called at line {frames[0][1]})"
    return f", line {line}"
