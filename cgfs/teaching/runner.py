"""Run a submission's tasks in child processes and read back validated answers.

The trusted side's only way to execute student code.  :func:`run_tasks`
groups the tasks by the function they grade and runs each group in a child of
its own (:mod:`cgfs.child.main`), inside the sandbox
(:mod:`cgfs.teaching.sandbox`), one after the other: a child grading
``compute_lighting`` is sent the reference's other functions as source text,
never ``compute_lighting`` itself or the helpers that compute it
(:mod:`cgfs.teaching.units`), and it is gone, with everything it started,
before the next child is given what it lacked.

Each reply is read through :func:`cgfs.child.protocol.read_replies`: one
answer per task asked, or the child's answers are void.  A status (timeout,
memory, crash) is what this process observed: the child's exit and resource
use (:func:`cgfs.teaching.sandbox.run`) and, for a task that the child gave
up on, the time between its replies as they arrived here.  A child that dies
costs the task it was running; the tasks after it run again in a fresh
child, while the submission's time lasts.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace

from ..child.binding import defined_functions
from ..child.protocol import read_replies
from ..child.wire import Task, tasks_to_wire
from ..safetext import visible
from . import runtime, sandbox
from .tasks import Answer, AnswerError, decode
from .units import ChapterContract, load_contract, reference_units

#: Seconds one task may take inside the child (its own timer).
TASK_SECONDS = 5.0
#: Fresh children started after one died, per function graded.
MAX_RESTARTS = 12
#: Deaths of the child while running one function's tasks after which the rest of them are not run.
MAX_DEATHS_PER_FUNCTION = 2
#: What the submission printed that is kept: per task, and in all.
OUTPUT_PER_TASK = 4096
OUTPUT_IN_ALL = 65536


@dataclass
class RunResult:
    """What running a submission's tasks gave."""

    answers: dict[str, Answer]
    defined: dict = field(default_factory=dict)  #: target -> contract functions the submission implements
    problems: dict = field(default_factory=dict)  #: function -> why it cannot be used
    reuse: dict = field(default_factory=dict)  #: function -> a note that it looks like cgfs's own code
    sandbox: str = ""
    seconds: float = 0.0
    output: str = ""  #: what the children printed outside any task (loading, raw writes), bounded; shown only
    status: str = "ok"  #: worst status observed: ok, error, timeout, memory, crash
    load_error: str = ""  #: why the file does not load, where it does not


def run_tasks(
    source: str,
    tasks: list[Task],
    limits: sandbox.Limits | None = None,
    *,
    task_seconds: float = TASK_SECONDS,
    slot: int = 0,
    source_name: str = "submission.py",
    chapter: ChapterContract | None = None,
) -> RunResult:
    """Run ``tasks`` with the submission ``source``; every task gets an :class:`Answer`."""
    limits = limits or sandbox.Limits()
    chapter = chapter or load_contract()
    staged = runtime.stage()
    view = sandbox.View(staged.mounts)
    result = RunResult(answers={})
    budget = _Output()
    deadline = time.monotonic() + limits.timeout_s
    for target, group in _groups(source, tasks, chapter).items():
        by_id = {t.id: t for t in group}
        pending = [t.id for t in group]
        deaths = 0
        for _ in range(MAX_RESTARTS + 1):
            remaining = deadline - time.monotonic()
            if not pending or remaining <= 0.5:
                break
            request = {
                "source": source,
                "source_name": source_name,
                "target": target,
                "contract": chapter.contract.to_wire(),
                "reference": reference_units(chapter, target),
                "tasks": tasks_to_wire([by_id[i] for i in pending]),
                "task_seconds": task_seconds,
                "output_bytes": OUTPUT_PER_TASK,
            }
            outcome = sandbox.run(
                staged.command(),
                json.dumps(request).encode("utf-8"),
                replace(limits, timeout_s=min(limits.timeout_s, remaining)),
                slot=slot,
                view=view,
            )
            started = time.monotonic() - outcome.seconds
            result.sandbox = outcome.sandbox
            result.seconds += outcome.seconds
            result.output += budget.take(_process_output(outcome))
            replies = read_replies(_lines(outcome), set(pending))
            if replies.broken:
                void = f"void: the process's replies broke the protocol ({replies.broken})"
                for task_id in pending:
                    result.answers[task_id] = Answer(False, error=void, status="error")
                result.status = _worse(result.status, "error")
                pending = []
                break
            result.output += budget.take(replies.load_output)
            if replies.load_failed is not None:
                result.load_error = visible(replies.load_failed, 500)
                for task_id in pending:
                    result.answers[task_id] = Answer(False, error=f"the file does not load: {result.load_error}",
                                                     status="error")
                pending = []
                break
            if replies.loaded is not None:
                _read_loaded(replies.loaded, target, chapter, result)
            since = started
            for task_id in pending:
                if task_id in replies.answers:
                    obj, arrived = replies.answers[task_id]
                    answer = _answer(by_id[task_id], obj, arrived - since, task_seconds, chapter.contract)
                    result.answers[task_id] = replace(answer, output=budget.take(answer.output))
                    since = arrived
            pending = [i for i in pending if i not in result.answers]
            if not pending:
                break
            # The child died while running pending[0] (or while loading the file).
            status = outcome.status if outcome.status != "ok" else "crash"
            result.status = _worse(result.status, status)
            message = _death_message(outcome, status)
            if replies.loaded is None:
                result.load_error = f"it {message} while it was being loaded"
                for task_id in pending:
                    result.answers[task_id] = Answer(False, error=f"the file {message} while it was being loaded",
                                                     status=status)
                pending = []
                break
            result.answers[pending[0]] = Answer(False, error=message, status=status, seconds=time.monotonic() - since)
            deaths += 1
            pending = pending[1:]
            if deaths >= MAX_DEATHS_PER_FUNCTION:
                for task_id in pending:
                    result.answers[task_id] = Answer(
                        False,
                        error=f"not run: the process ended {deaths} times in this function's checks "
                        f"(last: it {message})",
                        status=status,
                    )
                pending = []
        for task_id in pending:
            exhausted = time.monotonic() >= deadline - 0.5
            why = "the submission's time ran out" if exhausted else "the submission's process ended too many times"
            status = "timeout" if exhausted else "crash"
            result.answers[task_id] = Answer(False, error=f"not run: {why}", status=status)
            result.status = _worse(result.status, status)
    return result


def _groups(source: str, tasks: list[Task], chapter: ChapterContract) -> dict:
    """Tasks by the child that runs them: one child per graded function, first seen first.

    The whole pipeline's tasks (target ``None``, never scored) ride in the
    last child whose function the file plainly defines, which holds every
    reference function but that one; where the file defines none, they get a
    child of their own.
    """
    groups: dict = {}
    for task in tasks:
        groups.setdefault(task.target, []).append(task)
    if None in groups and len(groups) > 1:
        defined = defined_functions(source, chapter.contract)
        host = next((t for t in reversed(list(groups)) if t in defined), None)
        if host is not None:
            groups[host] = groups[host] + groups.pop(None)
    return groups


def _lines(outcome: sandbox.SandboxResult) -> list[tuple[bytes, float]]:
    """The reply's lines, each with the time its last byte arrived."""
    lines, start = [], 0
    times = list(outcome.reply_times) or [(len(outcome.reply), time.monotonic())]
    k = 0
    reply = outcome.reply
    while True:
        end = reply.find(b"\n", start)
        if end < 0:
            if start < len(reply):
                lines.append((reply[start:], times[-1][1]))
            return lines
        while k < len(times) - 1 and times[k][0] <= end:
            k += 1
        lines.append((reply[start:end], times[k][1]))
        start = end + 1


def _read_loaded(obj: dict, target, chapter: ChapterContract, result: RunResult) -> None:
    names = set(chapter.contract.names)
    defined = obj.get("defined")
    if isinstance(defined, list) and all(isinstance(d, str) and d in names for d in defined):
        result.defined[target] = tuple(defined)
    else:
        result.defined[target] = ()
    problems = obj.get("problems")
    if isinstance(problems, dict):
        result.problems.update(
            {k: visible(v, 500) for k, v in problems.items() if k in names and isinstance(v, str)}
        )


def _answer(task: Task, obj: dict, seconds: float, task_seconds: float, contract) -> Answer:
    output = visible(obj.get("output", "") if isinstance(obj.get("output"), str) else "", OUTPUT_PER_TASK)
    if obj["type"] == "answer":
        try:
            value = decode(task, obj.get("value"), contract)
            return Answer(True, value, seconds=seconds, output=output)
        except AnswerError as exc:
            return Answer(False, error=str(exc), status="error", seconds=seconds, output=output)
    reason = obj.get("reason")
    text = visible(obj.get("message") if isinstance(obj.get("message"), str) else "failed", 500)
    if seconds >= task_seconds:  # what this process saw, whatever the child called it
        status = "timeout"
    elif reason == "not-implemented":
        status = "not-implemented"
    else:
        status = "error"
        if reason == "timeout":  # the child says so, but it answered sooner than the limit
            text = f"{text} (it said so after {seconds:.2f} s)"
    return Answer(False, error=text, status=status, seconds=seconds, output=output)


def _process_output(outcome: sandbox.SandboxResult) -> str:
    text = (outcome.stdout + outcome.stderr).strip()
    return visible(text, 2000) + ("\n" if text else "")


class _Output:
    """The bound on what a submission's output may take in all (:data:`OUTPUT_IN_ALL`)."""

    def __init__(self):
        self.left = OUTPUT_IN_ALL

    def take(self, text: str) -> str:
        if len(text) <= self.left:
            self.left -= len(text)
            return text
        kept, self.left = text[: self.left], 0
        return kept + ("\n[more output not kept: the submission printed over 64 KB]" if text else "")


def _death_message(outcome: sandbox.SandboxResult, status: str) -> str:
    if status == "timeout":
        return "ran out of time (the process was stopped)"
    if status == "memory":
        return "ran out of memory"
    if outcome.returncode is not None and outcome.returncode < 0:
        return f"was killed by signal {-outcome.returncode}"
    return f"ended the process (exit status {outcome.returncode})"


_SEVERITY = ("ok", "error", "crash", "memory", "timeout")


def _worse(a: str, b: str) -> str:
    return a if _SEVERITY.index(a) >= _SEVERITY.index(b) else b


