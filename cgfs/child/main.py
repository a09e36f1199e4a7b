"""The child's loop: read the request, bind the submission, run the tasks, reply.

Started by the sandbox as ``python -I -S -c BOOT RUNTIME [PATH...]``
(:data:`cgfs.teaching.isolation.child_runtime.BOOT`): isolated mode, no site packages, and a
``sys.path`` of the staged runtime folder (this package and the student API)
and the folders holding numpy.  It reads one JSON request from standard input
(written by the trusted side), builds the reference namespace from the
reference's source text it holds (every listing function but the one graded),
runs the submission in it, and writes one message per task to the reply pipe
whose descriptor is ``$CGFS_REPLY_FD`` (:mod:`cgfs.child.protocol`).

What the submission prints during a task is captured, up to a bound, and sent
with that task's message to be shown.  Each task, and loading the file, has
a time limit of its own: a CPU-time interval timer (``ITIMER_PROF``, so a
busy machine does not make a task slow), with a wall-clock one as a
backstop for a task that sleeps or blocks, each raising a ``BaseException``
that ``except Exception`` does not swallow; the sandbox's limits stand
behind them.
"""

from __future__ import annotations
import __future__

import builtins
import io
import json
import os
import signal
import sys
import traceback

from .answers import AnswerError, FlatCanvas, checked, encode, evaluate
from .binding import SubmissionError, bind_source
from .contract import Contract
from .own_modules import install as install_modules
from .protocol import MAX_TEXT, message
from .wire import tasks_from_wire

#: Tasks that may run out of time before the rest are skipped.
MAX_TIMEOUTS = 2


class TaskTimeout(BaseException):
    """Raised in the student's code when a task runs past its time."""


def main() -> int:
    reply = os.fdopen(int(os.environ["CGFS_REPLY_FD"]), "w", encoding="utf-8", closefd=True)
    request = json.loads(sys.stdin.buffer.read().decode("utf-8"))
    sys.stdin.close()
    sys.stdin = _NoInput()
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 3000))
    signal.signal(signal.SIGPROF, _on_alarm)
    signal.signal(signal.SIGALRM, _on_alarm)

    def write(kind: str, **fields) -> None:
        reply.write(message(kind, **fields))
        reply.flush()

    contract = Contract.from_wire(request["contract"])
    tasks = tasks_from_wire(request["tasks"])
    target = request["target"]
    seconds = request["task_seconds"]
    limit = _Limit(seconds, request.get("task_wall_seconds", seconds))
    source, source_name, reference = request["source"], request["source_name"], request["reference"]
    withheld = request.get("withheld", {})
    capture = _Capture(request.get("output_bytes", MAX_TEXT))
    install_modules(request.get("modules", {}))  # the hand-in's other files that the graded one imports
    del request

    def bind(only):
        namespace = reference_namespace(reference)
        namespace.update({name: _withheld(name, words) for name, words in withheld.items()})
        namespace["new_canvas"] = FlatCanvas  # the child draws without numpy
        with capture:
            return bind_source(source, namespace, contract, only=only, source_name=source_name)

    try:
        with limit:
            listings = bind(None if target is None else [target])
    except TaskTimeout as exc:
        write("load-failed", reason="timeout", message=f"its top level {exc.args[0]}", output=capture.text())
        return 0
    except BaseException as exc:  # SubmissionError, or SystemExit and friends while loading
        write("load-failed", reason="exception", message=_load_error(exc, source_name), output=capture.text())
        return 0
    write("loaded", defined=list(listings.defined), problems=dict(listings.problems), output=capture.text())

    # Tasks of the whole pipeline (target None) may ride along in the child of a function the file defines:
    # bound a second time, with all of the file's functions, among the same reference functions.
    whole = listings if target is None else None
    timeouts = 0
    for task in tasks:
        if timeouts >= MAX_TIMEOUTS:
            skipped = f"not run: {MAX_TIMEOUTS} earlier checks ran out of time"
            write("failed", id=task.id, reason="skipped", message=skipped, output="")
            continue
        if task.target is not None and task.target not in listings.defined:
            write("failed", id=task.id, reason="not-implemented", output="",
                  message=f"not implemented: {task.target} is not defined (or still raises NotImplementedError)")
            continue
        bound = listings
        if task.target is None:
            if whole is None:
                try:
                    with limit:
                        whole = bind(None)
                except BaseException as exc:
                    write("failed", id=task.id, reason="exception", message=_load_error(exc, source_name),
                          output=capture.text())
                    continue
            bound = whole
        kind, fields = _run(bound, contract, task, limit, capture, source_name)
        timeouts += fields.get("reason") == "timeout"
        write(kind, id=task.id, output=capture.text(), **fields)
    return 0


class GradedLater(Exception):
    """A call of a reference function this child is not sent: it is graded after the one this child grades."""


def _withheld(name: str, words: str):
    """What stands for a withheld reference function: a call of it says which functions may be called."""

    def withheld(*args, **kwargs):
        raise GradedLater(words)

    withheld.__name__ = withheld.__qualname__ = name
    return withheld


def _load_error(exc: BaseException, source_name: str) -> str:
    return str(exc) if isinstance(exc, SubmissionError) else exception_text(exc, source_name)


def reference_namespace(reference: dict) -> dict:
    """The reference's functions that this child may hold, run from their source text.

    ``reference["modules"]`` lists, per listing module, its preamble (imports
    and constants) and its functions' source, each padded to its own line
    numbers so that a traceback names the listing's lines.
    """
    namespace = {"__builtins__": builtins}
    flags = __future__.annotations.compiler_flag
    for module in reference["modules"]:
        namespace["__name__"] = module["name"]
        namespace["__package__"] = module["package"]
        filename = f"<{module['name']}>"
        exec(compile(module["preamble"], filename, "exec", flags=flags, dont_inherit=True), namespace)
        for _, text in module["functions"]:
            exec(compile(text, filename, "exec", flags=flags, dont_inherit=True), namespace)
    return namespace


def _run(listings, contract: Contract, task, limit: _Limit, capture, source_name: str) -> tuple[str, dict]:
    strict = None
    if task.kind == "render" and task.target is not None:
        kind = contract.function(task.target).result
        strict = listings.rebind(task.target, checked(listings.namespace[task.target], kind, task.scene))
    listings.context.update(scene=task.scene, options=task.options)
    try:
        with limit, capture:
            value = encode(task, evaluate(listings, task, contract), contract)
        return "answer", {"value": value}
    except TaskTimeout as exc:
        return "failed", {"reason": "timeout", "message": exc.args[0]}
    except AnswerError as exc:
        return "failed", {"reason": "bad-result", "message": str(exc)}
    except NotImplementedError:
        return "failed", {"reason": "not-implemented", "message": "raises NotImplementedError"}
    except RecursionError:
        return "failed", {"reason": "exception", "message": "RecursionError: the recursion never ended"}
    except BaseException as exc:
        return "failed", {"reason": "exception", "message": exception_text(exc, source_name)}
    finally:
        if strict is not None:
            listings.rebind(task.target, strict)


class _Limit:
    """A block's time limits: ``cpu`` seconds of CPU time, and ``wall`` seconds of wall clock as a backstop."""

    running: _Limit  #: the limit whose block runs now (one at a time): the alarm's words name it

    def __init__(self, cpu: float, wall: float):
        self.cpu, self.wall = cpu, max(cpu, wall)

    def __enter__(self):
        _Limit.running = self
        signal.setitimer(signal.ITIMER_PROF, self.cpu)
        signal.setitimer(signal.ITIMER_REAL, self.wall)
        return self

    def __exit__(self, *exc):
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.setitimer(signal.ITIMER_REAL, 0)
        return False


_LIMIT_WORDS = {
    signal.SIGPROF: "did not finish within {cpu:g} s of CPU time",
    signal.SIGALRM: "did not finish within {wall:g} s of wall-clock time (it waited or slept)",
}


def _on_alarm(signum, frame):
    limit = _Limit.running
    raise TaskTimeout(_LIMIT_WORDS[signum].format(cpu=limit.cpu, wall=limit.wall))


def exception_text(exc: BaseException, source_name: str) -> str:
    """``ZeroDivisionError at line 12 (in trace_ray): float division by zero``, naming the student's line."""
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r})"
    line = ""
    for frame, lineno in traceback.walk_tb(exc.__traceback__):
        if frame.f_code.co_filename == source_name:
            line = f" at line {lineno} (in {frame.f_code.co_name})"
    try:
        text = str(exc)
    except BaseException:  # a __str__ that raises
        text = ""
    return f"{exc.__class__.__name__}{line}" + (f": {text[:300]}" if text else "")


class _Capture:
    """``sys.stdout`` and ``sys.stderr`` into one bounded buffer while a task runs."""

    def __init__(self, limit: int):
        self.limit = limit
        self.sink = _Sink(limit)

    def __enter__(self):
        self.saved = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = self.sink
        return self

    def __exit__(self, *exc):
        sys.stdout, sys.stderr = self.saved
        return False

    def text(self) -> str:
        """What was captured since the last call (and how much was dropped)."""
        text = self.sink.text()
        self.sink = _Sink(self.limit)
        return text


class _Sink(io.TextIOBase):
    def __init__(self, limit: int):
        self.limit = limit
        self.parts: list[str] = []
        self.kept = 0
        self.dropped = 0

    def writable(self) -> bool:
        return True

    def write(self, text) -> int:
        text = str(text)
        room = max(0, self.limit - self.kept)
        self.parts.append(text[:room])
        self.kept += min(room, len(text))
        self.dropped += max(0, len(text) - room)
        return len(text)

    def text(self) -> str:
        text = "".join(self.parts)
        return text + (f"\n[{self.dropped} more characters of output not kept]" if self.dropped else "")


class _NoInput(io.TextIOBase):
    """Standard input while grading: reading it (``input()``) raises an EOFError that explains."""

    MESSAGE = (
        "input() waits for the keyboard, and a graded file has none: the checks call your functions "
        'directly, so remove the input() calls (or put them under if __name__ == "__main__":)'
    )

    def readable(self) -> bool:
        return True

    def readline(self, size=-1) -> str:
        raise EOFError(self.MESSAGE)

    read = readline
