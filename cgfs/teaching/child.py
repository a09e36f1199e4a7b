"""The child process that runs a submission: ``python -I -m cgfs.teaching.child``.

It reads one pickled request from standard input (written by the trusted
side; nothing the submission wrote can reach it), runs the submission's
functions on the tasks it holds, and writes one JSON line per task to the
reply pipe whose descriptor is in ``CGFS_REPLY_FD``.  Standard output and
standard error belong to the student's ``print`` and are never read as
answers.

Each task gets a time limit of its own (an interval timer raising a
``BaseException`` that ordinary ``except Exception`` does not swallow); the
runner's process limits stand behind it for code that defeats the timer.
Lines are written as tasks finish, so when the process dies the runner knows
which task killed it and can carry on with the rest in a new child.
"""

from __future__ import annotations

import io
import json
import os
import pickle
import signal
import sys
import time
import traceback

from .reuse import runtime_reuse
from .submission import SOURCE_NAME, SubmissionError, bind_source
from .tasks import AnswerError, encode, evaluate

#: Tasks of one function that may run out of time before the rest of its tasks are skipped.
MAX_TIMEOUTS = 2


class TaskTimeout(BaseException):
    """Raised in the student's code when a task runs past its time."""


def main() -> int:
    reply = os.fdopen(int(os.environ["CGFS_REPLY_FD"]), "w", encoding="utf-8", closefd=True)
    request = pickle.load(sys.stdin.buffer)
    sys.stdin.close()
    sys.stdin = _NoKeyboard()  # input() then says why it cannot work, not "I/O operation on closed file"
    write = _writer(reply)
    signal.signal(signal.SIGALRM, _on_alarm)
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 3000))

    by_target: dict = {}
    for task in request["tasks"]:
        by_target.setdefault(task.target, []).append(task)
    for target, tasks in by_target.items():
        try:
            listings = bind_source(request["source"], only=None if target is None else [target])
        except BaseException as exc:  # SubmissionError, or SystemExit and friends while loading
            text = str(exc) if isinstance(exc, SubmissionError) else _exception_text(exc)
            for task in tasks:
                write({"id": task.id, "ok": False, "status": "error", "error": f"the file does not load: {text}"})
            continue
        timeouts = 0
        own = {name: listings.namespace[name] for name in listings.defined}
        write(
            {
                "id": f"loaded:{target}",
                "defined": list(listings.defined),
                "problems": dict(listings.problems),
                "reuse": runtime_reuse(own),
            }
        )
        for task in tasks:
            if timeouts >= MAX_TIMEOUTS:
                write(
                    {
                        "id": task.id,
                        "ok": False,
                        "status": "timeout",
                        "error": f"not run: {MAX_TIMEOUTS} earlier checks of this function ran out of time",
                    }
                )
                continue
            answer = _run(listings, task, request["task_seconds"])
            timeouts += answer.get("status") == "timeout"
            write(answer)
    return 0


def _run(listings, task, seconds: float) -> dict:
    start = time.perf_counter()
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        value = encode(task, evaluate(listings, task))
        answer = {"id": task.id, "ok": True, "value": value}
    except TaskTimeout:
        answer = {"id": task.id, "ok": False, "status": "timeout", "error": f"did not finish within {seconds:g} s"}
    except AnswerError as exc:
        answer = {"id": task.id, "ok": False, "status": "error", "error": str(exc)}
    except NotImplementedError:
        answer = {"id": task.id, "ok": False, "status": "not-implemented", "error": "raises NotImplementedError"}
    except RecursionError:
        answer = {"id": task.id, "ok": False, "status": "error", "error": "RecursionError: the recursion never ended"}
    except BaseException as exc:
        answer = {"id": task.id, "ok": False, "status": "error", "error": _exception_text(exc)}
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    answer["seconds"] = time.perf_counter() - start
    return answer


class _NoKeyboard(io.TextIOBase):
    """Standard input while grading: reading it (``input()``) raises an EOFError that explains."""

    MESSAGE = (
        "input() waits for the keyboard, and a graded file has none: the checks call your functions "
        'directly, so remove the input() calls (or put them under if __name__ == "__main__":)'
    )

    def readable(self) -> bool:
        return True

    def read(self, size=-1):
        raise EOFError(self.MESSAGE)

    def readline(self, size=-1):
        raise EOFError(self.MESSAGE)


def _on_alarm(signum, frame):
    raise TaskTimeout


def _exception_text(exc: BaseException) -> str:
    """``ZeroDivisionError at line 12: float division by zero``, naming the student's line."""
    if isinstance(exc, SystemExit):
        return f"called sys.exit({exc.code!r})"
    line = ""
    for frame, lineno in traceback.walk_tb(exc.__traceback__):
        if frame.f_code.co_filename == SOURCE_NAME:
            line = f" at line {lineno} (in {frame.f_code.co_name})"
    message = str(exc)
    return f"{exc.__class__.__name__}{line}" + (f": {message[:300]}" if message else "")


def _writer(reply):
    def write(obj: dict) -> None:
        reply.write(json.dumps(obj) + "\n")
        reply.flush()

    return write


if __name__ == "__main__":
    sys.exit(main())
