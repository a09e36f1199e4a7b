"""Run a submission's tasks in a child process and read back validated answers.

The trusted side's only way to execute student code.  :func:`run_tasks`
sends the source and the tasks to :mod:`cgfs.teaching.child` inside the
sandbox (:mod:`cgfs.teaching.sandbox`), then decodes each reply line with
:func:`cgfs.teaching.tasks.decode`.  A child that dies (a timeout, the memory
limit, ``os._exit``, a crash) costs the task it was running; the tasks after
it run again in a fresh child, while the submission's time lasts.
"""

from __future__ import annotations

import json
import math
import pickle
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import sandbox
from .submission import CONTRACT
from .tasks import Answer, AnswerError, Task, decode

#: Seconds one task may take inside the child (its own timer).
TASK_SECONDS = 5.0
#: Fresh children started after one died, per submission.
MAX_RESTARTS = 12
#: Deaths of the child while running one function's tasks after which the rest of them are not run.
MAX_DEATHS_PER_FUNCTION = 2
#: Largest reply read from a child, in bytes.
MAX_REPLY_BYTES = 64_000_000


@dataclass
class RunResult:
    """What running a submission's tasks gave."""

    answers: dict[str, Answer]
    defined: dict = field(default_factory=dict)  #: target -> contract functions the submission implements
    problems: dict = field(default_factory=dict)  #: function -> why it cannot be used
    reuse: dict = field(default_factory=dict)  #: function -> why it is cgfs's own code (as the child saw it)
    sandbox: str = ""
    seconds: float = 0.0
    output: str = ""  #: the child's stdout/stderr, truncated; shown, never believed
    status: str = "ok"  #: worst child status: ok, error, timeout, memory


#: The child's first lines: import cgfs from where this process has it, then run the child.
_BOOT = "import sys; sys.path.insert(0, sys.argv.pop(1)); from cgfs.teaching.child import main; sys.exit(main())"


def child_command() -> list[str]:
    """The child's command line: this interpreter in isolated mode, importing this process's cgfs.

    Isolated mode ignores ``PYTHONPATH`` and the user's site folder, so the
    folder holding the cgfs package in use here is named explicitly (the
    sandbox makes the paths in the command line readable).
    """
    import cgfs

    return [sys.executable, "-I", "-c", _BOOT, str(Path(cgfs.__file__).resolve().parent.parent)]


def run_tasks(
    source: str,
    tasks: list[Task],
    limits: sandbox.Limits | None = None,
    *,
    task_seconds: float = TASK_SECONDS,
    slot: int = 0,
) -> RunResult:
    """Run ``tasks`` with the submission ``source``; every task gets an :class:`Answer`."""
    limits = limits or sandbox.Limits()
    order = _child_order(tasks)
    by_id = {task.id: task for task in tasks}
    result = RunResult(answers={})
    deadline = time.monotonic() + limits.timeout_s
    pending = list(order)
    deaths: dict = {}
    exhausted = "not run: the submission's time ran out"
    for attempt in range(MAX_RESTARTS + 1):
        remaining = deadline - time.monotonic()
        if not pending or remaining <= 0.5:
            break
        run_limits = _with_timeout(limits, remaining)
        request = pickle.dumps({"source": source, "tasks": [by_id[i] for i in pending], "task_seconds": task_seconds})
        outcome = sandbox.run(child_command(), request, run_limits, slot=slot)
        result.sandbox = outcome.sandbox
        result.seconds += outcome.seconds
        result.output += _output_excerpt(outcome)
        loaded = _read_replies(outcome.reply, by_id, result)
        pending = [i for i in pending if i not in result.answers]
        if not pending:
            break
        # The child died while running pending[0] (or while loading its target).
        status = outcome.status if outcome.status != "ok" else "crash"
        result.status = _worse(result.status, status)
        first = by_id[pending[0]]
        message = _death_message(outcome, status)
        deaths[first.target] = deaths.get(first.target, 0) + 1
        same_target = [i for i in pending if by_id[i].target == first.target]
        if first.target not in loaded:
            doomed, message = same_target, f"the file {message} while it was being loaded"
        else:
            doomed = [pending[0]]
        for task_id in doomed:
            result.answers[task_id] = Answer(False, error=message, status=status)
        if deaths[first.target] >= MAX_DEATHS_PER_FUNCTION:
            for task_id in same_target:
                result.answers.setdefault(
                    task_id,
                    Answer(
                        False,
                        error=f"not run: the process ended {deaths[first.target]} times in this function's "
                        f"checks (last: it {message})",
                        status=status,
                    ),
                )
        pending = [i for i in pending if i not in result.answers]
        if attempt == MAX_RESTARTS:
            exhausted = "not run: the submission's process ended too many times"
    for task_id in pending:
        timed_out = exhausted.endswith("time ran out")
        result.answers[task_id] = Answer(False, error=exhausted, status="timeout" if timed_out else "crash")
        result.status = _worse(result.status, "timeout" if timed_out else "crash")
    return result


def _child_order(tasks: list[Task]) -> list[str]:
    """Task ids in the order the child runs them: grouped by target, first-seen first."""
    groups: dict = {}
    for task in tasks:
        groups.setdefault(task.target, []).append(task.id)
    return [task_id for ids in groups.values() for task_id in ids]


def _read_replies(reply: bytes, by_id: dict, result: RunResult) -> set:
    """Decode reply lines into ``result``; the targets whose loading was reported."""
    loaded = set()
    for line in reply[:MAX_REPLY_BYTES].split(b"\n"):
        try:
            obj = json.loads(line, parse_constant=_constant)
        except (ValueError, RecursionError):
            continue
        if not isinstance(obj, dict) or not isinstance(obj.get("id"), str):
            continue
        task_id = obj["id"]
        if task_id.startswith("loaded:"):
            target = task_id[len("loaded:") :]
            loaded.add(None if target == "None" else target)
            defined, problems = obj.get("defined"), obj.get("problems")
            if isinstance(defined, list) and all(isinstance(d, str) for d in defined):
                result.defined[None if target == "None" else target] = tuple(defined)
            for given, kept in ((problems, result.problems), (obj.get("reuse"), result.reuse)):
                if isinstance(given, dict):
                    kept.update({k: v[:500] for k, v in given.items() if k in CONTRACT and isinstance(v, str)})
            continue
        task = by_id.get(task_id)
        if task is None or task_id in result.answers:  # unknown or repeated: the first answer stands
            continue
        result.answers[task_id] = _answer(task, obj)
    return loaded


def _answer(task: Task, obj: dict) -> Answer:
    seconds = obj.get("seconds")
    seconds = float(seconds) if type(seconds) in (int, float) and math.isfinite(seconds) else 0.0
    if obj.get("ok") is True:
        try:
            return Answer(True, decode(task, obj.get("value")), seconds=seconds)
        except AnswerError as exc:
            return Answer(False, error=str(exc), status="error", seconds=seconds)
    error = obj.get("error")
    status = obj.get("status")
    return Answer(
        False,
        error=error[:500] if isinstance(error, str) else "failed",
        status=status if status in ("error", "timeout", "not-implemented") else "error",
        seconds=seconds,
    )


def _constant(name: str):
    if name == "Infinity":
        return math.inf
    if name == "-Infinity":
        return -math.inf
    return _NotANumber()  # NaN: no shape accepts it


class _NotANumber:
    pass


def _death_message(outcome: sandbox.SandboxResult, status: str) -> str:
    if status == "timeout":
        return "ran out of time (the process was stopped)"
    if status == "memory":
        return "ran out of memory"
    if outcome.returncode is not None and outcome.returncode < 0:
        return f"was killed by signal {-outcome.returncode}"
    return f"ended the process (exit status {outcome.returncode})"


def _with_timeout(limits: sandbox.Limits, seconds: float) -> sandbox.Limits:
    from dataclasses import replace

    return replace(limits, timeout_s=min(limits.timeout_s, seconds))


def _output_excerpt(outcome: sandbox.SandboxResult) -> str:
    text = (outcome.stdout + outcome.stderr).strip()
    return text[:2000] + ("\n" if text else "")


_SEVERITY = ("ok", "error", "crash", "memory", "timeout")


def _worse(a: str, b: str) -> str:
    return a if _SEVERITY.index(a) >= _SEVERITY.index(b) else b
