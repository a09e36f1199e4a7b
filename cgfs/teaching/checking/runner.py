"""Run a submission's tasks in child processes and read back validated answers.

The trusted side's only way to execute student code.  :func:`run_tasks`
groups the tasks by the function they grade and runs each group in a child of
its own (:mod:`cgfs.child.main`), inside the sandbox
(:mod:`cgfs.teaching.isolation.sandbox`), one after the other, callees first
(:func:`cgfs.teaching.material.contract.rounds`): a child grading ``compute_lighting`` is
sent, as source text, the reference functions graded before it and none graded
after it, never ``compute_lighting`` itself or the helpers that compute it, and
it is gone, with everything it started, before the next child is given what it
lacked.  Only the image checks of a function that the whole pipeline must
surround run after every other answer is in, in children that hold the rest
of the reference.

Each reply is read through :func:`cgfs.child.protocol.read_replies`: one
answer per task asked, or the child's answers are void.  A status (timeout,
memory, crash) is what this process observed: the child's exit and resource
use (:func:`cgfs.teaching.isolation.sandbox.run`) and, for a task that the child gave
up on, the time between its replies as they arrived here.  A child that dies
costs the task it was running; the tasks after it run again in a fresh
child, while the submission's time lasts.
"""

from __future__ import annotations

import json
import signal
import time
from dataclasses import dataclass, field, replace

from ...child.binding import defined_functions
from ...child.protocol import read_replies
from ...child.wire import Task, tasks_to_wire
from ...safetext import visible
from ..isolation import child_runtime, sandbox
from ..material.contract import ChapterContract, load_contract, reference_units, rounds
from .answers import Answer, AnswerError, decode

#: Seconds one task may take inside the child (its own timer).
TASK_SECONDS = 5.0
#: Fresh children started after one died, per function graded.
MAX_RESTARTS = 12
#: Deaths of the child while running one function's tasks after which the rest of them are not run.
MAX_DEATHS_PER_FUNCTION = 2
#: Fresh children started again after a death the grader did not cause (an outside kill, a failed
#: set-up, a machine too busy), per function graded; then its checks are the grader's error.
GRADER_RETRIES = 2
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
    status: str = "ok"  #: worst status observed: ok, error, crash, memory, timeout, grader-error
    load_error: str = ""  #: why the file does not load, where it does not
    cpu_seconds: float = 0.0  #: CPU time the submission's children used (those the grader lost not counted)
    faults: list = field(default_factory=list)  #: why children the grader did not end were lost (for instructors)
    confinement: str = ""  #: the mechanisms that held the children (sandbox.confinement)


def run_tasks(
    source: str,
    tasks: list[Task],
    limits: sandbox.Limits | None = None,
    *,
    task_seconds: float = TASK_SECONDS,
    source_name: str = "submission.py",
    chapter: ChapterContract | None = None,
    modules: dict | None = None,
) -> RunResult:
    """Run ``tasks`` with the submission ``source``; every task gets an :class:`Answer`.

    ``modules`` (name -> text) are the hand-in's other files that ``source`` imports
    (:mod:`cgfs.child.own_modules` serves them in the child).

    ``limits.cpu_s`` is the CPU time the submission's children may use in
    all, ``limits.timeout_s`` their wall clock in all (a backstop);
    ``task_seconds`` the CPU time of one task, and of loading the file.
    """
    limits = limits or sandbox.Limits()
    chapter = chapter or load_contract()
    staged = child_runtime.stage()
    view = sandbox.View(staged.mounts)
    result = RunResult(answers={})
    budget = _Output()
    deadline = time.monotonic() + limits.timeout_s
    load_status = "error"
    # the whole pipeline's tasks ride with a function the file defines (units.rounds): parsed only for them
    defined = defined_functions(source, chapter.contract) if any(t.target is None for t in tasks) else set()
    for round_ in rounds(chapter, tasks, frozenset(defined)):
        target, group = round_.target, round_.tasks
        by_id = {t.id: t for t in group}
        pending = [t.id for t in group]
        if result.load_error:  # the file's top level is the same in every child: it was tried once
            for task_id in pending:
                result.answers[task_id] = Answer(False, error=f"the file does not load: {result.load_error}",
                                                 status=load_status)
            continue
        reference, withheld = reference_units(chapter, target, round_.holds), round_.withheld(chapter)
        deaths = faults = 0
        for _ in range(MAX_RESTARTS + GRADER_RETRIES + 1):
            cpu_left = limits.cpu_s - result.cpu_seconds
            wall_left = deadline - time.monotonic()
            if not pending or cpu_left <= 0.5 or wall_left <= 0.5:
                break
            request = {
                "source": source,
                "source_name": source_name,
                "modules": dict(modules or {}),
                "target": target,
                "contract": chapter.contract.to_wire(),
                "reference": reference,
                "withheld": withheld,
                "tasks": tasks_to_wire([by_id[i] for i in pending]),
                "task_seconds": task_seconds,
                "task_wall_seconds": task_seconds * sandbox.WALL_PER_CPU,
                "output_bytes": OUTPUT_PER_TASK,
            }
            used = replace(limits, cpu_s=cpu_left, timeout_s=wall_left)
            outcome = sandbox.run(staged.command(), json.dumps(request).encode("utf-8"), used, view=view)
            started = (time.monotonic() - outcome.seconds, 0.0)  # a child's cgroup is new: its CPU starts at 0
            result.sandbox = outcome.sandbox
            result.confinement = outcome.confinement
            result.seconds += outcome.seconds
            fault = outcome.status == "grader-fault"
            if not fault:  # a child the grader lost is not the student's time
                result.cpu_seconds += outcome.cpu_seconds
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
                load_status, text = _load_failure(replies, started, task_seconds)
                result.load_error = visible(text, 500)
                result.status = _worse(result.status, load_status if load_status != "error" else "ok")
                for task_id in pending:
                    result.answers[task_id] = Answer(False, error=f"the file does not load: {result.load_error}",
                                                     status=load_status)
                pending = []
                break
            if replies.loaded is not None:
                _read_loaded(replies.loaded, target, chapter, result)
            since = started
            for task_id in pending:
                if task_id in replies.answers:
                    obj, arrived = replies.answers[task_id]
                    answer = _answer(by_id[task_id], obj, _spent(since, arrived), task_seconds, chapter.contract)
                    result.answers[task_id] = replace(answer, output=budget.take(answer.output))
                    since = arrived
            pending = [i for i in pending if i not in result.answers]
            if not pending:
                break
            if fault:  # not the student's doing: the same tasks again, in a fresh child
                faults += 1
                result.faults.append(outcome.why)
                if faults > GRADER_RETRIES:
                    for task_id in pending:
                        result.answers[task_id] = Answer(False, error=f"not run: {GRADER_ERROR}", status="grader-error",
                                                         ran=False)
                    result.status = _worse(result.status, "grader-error")
                    pending = []
                    break
                continue
            # The child died while running pending[0] (or while loading the file).
            status = outcome.status if outcome.status != "ok" else "crash"
            result.status = _worse(result.status, status)
            message = _death_message(outcome, status, used)
            if replies.loaded is None:
                load_status = status
                result.load_error = f"it {message} while it was being loaded"
                for task_id in pending:
                    result.answers[task_id] = Answer(False, error=f"the file {message} while it was being loaded",
                                                     status=status)
                pending = []
                break
            result.answers[pending[0]] = Answer(False, error=message, status=status,
                                                seconds=time.monotonic() - since[0])  # fmt: skip
            deaths += 1
            pending = pending[1:]
            if deaths >= MAX_DEATHS_PER_FUNCTION:
                for task_id in pending:
                    result.answers[task_id] = Answer(
                        False,
                        error=f"not run: the process ended {deaths} times in this function's checks "
                        f"(last: it {message})",
                        status=status,
                        ran=False,
                    )
                pending = []
        for task_id in pending:
            out_of_cpu = result.cpu_seconds >= limits.cpu_s - 0.5
            out_of_wall = time.monotonic() >= deadline - 0.5
            if out_of_cpu or out_of_wall:
                why = (f"the submission's CPU time ran out ({limits.cpu_s:g} s in all)" if out_of_cpu else
                       f"the submission's wall-clock time ran out ({limits.timeout_s:g} s in all)")  # fmt: skip
                status = "timeout"
            else:
                why, status = "the submission's process ended too many times", "crash"
            result.answers[task_id] = Answer(False, error=f"not run: {why}", status=status, ran=False)
            result.status = _worse(result.status, status)
    return result


#: What a student is told of a check the grading machine could not run.
GRADER_ERROR = "this check could not be run (the grading machine stopped it, not your code); it will be run again"


def _spent(since: tuple, arrived: tuple) -> tuple[float, float | None]:
    """Wall-clock and CPU seconds (CPU where the job's cgroup counted it) between two replies."""
    cpu = None if since[1] is None or arrived[1] is None else arrived[1] - since[1]
    return arrived[0] - since[0], cpu


def _took_long(spent: tuple[float, float | None], limit: float) -> bool:
    """Whether a reply that says "timeout" came after the limit: CPU where it was counted, else wall clock.

    A child cannot pass this sooner than real: CPU time is the cgroup's, and
    the wall clock between two replies is never shorter than the CPU they took.
    """
    wall, cpu = spent
    return (cpu is not None and cpu >= 0.9 * limit) or wall >= limit


def _judged_timeout(reason: str, text: str, spent: tuple, limit: float) -> tuple[bool, str]:
    """Whether a reply that gave up was out of time by what this process saw, and its words to show.

    A child that says "timeout" sooner than the limit is not believed: its
    words get the time it really took.
    """
    if reason != "timeout":
        return False, text
    if _took_long(spent, limit):
        return True, text
    return False, f"{text} (it said so after {spent[0]:.2f} s)"


def _load_failure(replies, started: tuple, task_seconds: float) -> tuple[str, str]:
    """The status and the words of a file that did not load."""
    timed_out, text = _judged_timeout(replies.load_reason, replies.load_failed,
                                      _spent(started, replies.load_arrived), task_seconds)  # fmt: skip
    if timed_out:
        return "timeout", (f"its top level did not finish within the {task_seconds:g} s of CPU time loading may "
                           "take (a loop outside any function, or work that belongs under if __name__ == "
                           "\"__main__\":)")  # fmt: skip
    return "error", text


def _lines(outcome: sandbox.SandboxResult) -> list[tuple[bytes, tuple]]:
    """The reply's lines, each with ``(wall clock, job CPU)`` when its last byte arrived (CPU None if not counted)."""
    lines, start = [], 0
    times = list(outcome.reply_times) or [(len(outcome.reply), time.monotonic(), None)]
    k = 0
    reply = outcome.reply
    while True:
        end = reply.find(b"\n", start)
        if end < 0:
            if start < len(reply):
                lines.append((reply[start:], times[-1][1:]))
            return lines
        while k < len(times) - 1 and times[k][0] <= end:
            k += 1
        lines.append((reply[start:end], times[k][1:]))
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


def _answer(task: Task, obj: dict, spent: tuple, task_seconds: float, contract) -> Answer:
    seconds = spent[0]
    output = visible(obj.get("output", "") if isinstance(obj.get("output"), str) else "", OUTPUT_PER_TASK)
    if obj["type"] == "answer":
        try:
            value = decode(task, obj.get("value"), contract)
            return Answer(True, value, seconds=seconds, output=output)
        except AnswerError as exc:
            return Answer(False, error=str(exc), status="error", seconds=seconds, output=output)
    reason = obj.get("reason")
    text = visible(obj.get("message") if isinstance(obj.get("message"), str) else "failed", 500)
    timed_out, text = _judged_timeout(reason, text, spent, task_seconds)
    status = "timeout" if timed_out else "not-implemented" if reason == "not-implemented" else "error"
    # a task the child skipped after earlier ones ran out of time says nothing of the function (a child that
    # says so of a task it did run only loses the "start there" pointer to it)
    return Answer(False, error=text, status=status, seconds=seconds, output=output, ran=reason != "skipped")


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


def _death_message(outcome: sandbox.SandboxResult, status: str, limits: sandbox.Limits) -> str:
    """What ended the student's process, named by the limit it reached (never a bare signal number)."""
    if outcome.cause == "cpu":
        return f"used up its CPU time ({limits.cpu_s:.3g} s were left of the submission's; the process was stopped)"
    if outcome.cause == "wall" or status == "timeout":
        return (f"did not finish within {limits.timeout_s:.3g} s of wall-clock time while it waited or slept "
                "(the process was stopped)")
    if status == "memory":
        return f"ran out of memory (the limit is {limits.memory_mb} MB)"
    if outcome.cause == "crash":
        return f"crashed ({_SIGNAL_WORDS.get(-outcome.returncode, signal.Signals(-outcome.returncode).name)})"
    return f"ended the process (exit status {outcome.returncode})"


_SIGNAL_WORDS = {
    signal.SIGSEGV: "a segmentation fault, in native code such as ctypes or an extension",
    signal.SIGABRT: "it aborted",
    signal.SIGFPE: "an arithmetic fault in native code",
    signal.SIGBUS: "a bus error in native code",
    signal.SIGILL: "an illegal instruction",
    signal.SIGPIPE: "it wrote to a closed pipe",
}


_SEVERITY = ("ok", "error", "crash", "memory", "timeout", "grader-error")


def _worse(a: str, b: str) -> str:
    return a if _SEVERITY.index(a) >= _SEVERITY.index(b) else b


