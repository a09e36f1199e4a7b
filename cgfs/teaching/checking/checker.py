"""Checks: a submission's functions against the reference, scored, with the mistake named.

One engine serves the student's ``cgfs check`` and the instructor's ``cgfs
grade``.  :class:`Checker` turns an exercise's manifest into tasks
(:mod:`cgfs.teaching.checking.answers`), runs them with the submission in a child
process (:mod:`cgfs.teaching.checking.runner`), and judges every answer itself:

- each function is scored **in isolation**: its tasks run with the
  submission's function and the reference's others, so a mistake costs points
  only where it is;
- an answer is right when it equals the reference's within rounding under
  either interval convention (the listing's closed one or the demos' open
  one); images may differ on a few pixels (silhouettes, shadow edges);
- a mistake is named only when the reference carrying it (or two or three
  mistakes of the function together) reproduces *every* answer the function
  gave, on every probe case and image, the passing ones included
  (:mod:`cgfs.teaching.checking.diagnosis`); it gives the hint, the feedback and the
  gradebook's ``mistakes``;
- otherwise an exact relation between the answers and the expected values'
  parts is stated where one holds on every failing case
  (the chapter's helpers, :mod:`cgfs.teaching.material.chapter_helpers`), or the smallest failing case is shown.

Expected answers, mistake answers and reference images are computed in this
process, never in the child, and kept for the life of the :class:`Checker`,
so a batch computes them once.

The :class:`Checker` coordinates; each step is a module of its own:
:mod:`.plan` (the tasks), :mod:`.runner` (the child), :mod:`.trusted` (the
expected answers), :mod:`.evidence` (the diagnosis), :mod:`.judging` (each
check's verdict) and :mod:`.results` (what comes back).
"""

from __future__ import annotations

import threading

from ...canvas import quantize
from ...child.binding import defined_functions
from ...safetext import visible
from ..isolation import sandbox
from ..isolation.sandbox import Limits
from ..material.chapter import Chapter, Exercise, load_chapter
from ..material.chapter_helpers import knowledge
from .answers import Task
from .evidence import Diagnostician
from .judging import Judge
from .own_helpers import EarlierChapters
from .plan import Plan, checks_of
from .results import CheckReport, CheckResult, ImageComparison, compare_images
from .reuse import static_reuse
from .runner import TASK_SECONDS, RunResult, run_tasks
from .trusted import TrustedAnswers

#: What may stop a function's tasks, as the report's ``troubles`` names it per function.
TROUBLES = ("timeout", "memory", "crash")


class Checker:
    """Runs a chapter's checks; keeps the trusted answers it computes between submissions.

    One Checker may be shared by the threads of a batch: its trusted answers
    (:class:`~.trusted.TrustedAnswers`) are computed once per key, whichever
    thread asks first.

    Parameters
    ----------
    chapter : Chapter, optional
        The material (default: the default chapter from the installed package).
    limits : Limits, optional
        The child process's limits (time, memory, processes, output).
    task_seconds : float, optional
        How long one task may run in the child before it is stopped as not finishing.
    """

    def __init__(
        self, chapter: Chapter | None = None, limits: Limits | None = None, task_seconds: float = TASK_SECONDS
    ):
        self.chapter = chapter or load_chapter()
        self.limits = limits or Limits()
        self.task_seconds = task_seconds
        self.contract = self.chapter.contract
        words = knowledge(self.contract)
        self.trusted = TrustedAnswers(self.chapter, words)
        self.plan = Plan(self.chapter, self.trusted)
        self.diagnostician = Diagnostician(self.chapter, self.trusted)
        self.judging = Judge(self.chapter, words, self.trusted, self.diagnostician)
        self.earlier = EarlierChapters(self.contract, lambda earlier: Checker(earlier, self.limits, self.task_seconds))

    def tasks(self, exercises: list[Exercise], integrated: bool = True) -> list[Task]:
        """Every task the child must run for ``exercises`` (plus the whole-pipeline image)."""
        return self.plan.tasks(exercises, integrated)

    def check(
        self,
        source: str,
        exercises: list[Exercise],
        *,
        name: str = "submission",
        file: str | None = None,
        integrated: bool = True,
        earlier: bool = True,
        modules: dict | None = None,
    ) -> CheckReport:
        """Run ``exercises``' checks on submission text ``source`` in a child process.

        ``name`` is the submission's name in the report; ``file`` the path of
        its ``.py`` file as the student knows it (default ``name``), which the
        ``cgfs trace`` commands in the messages name.  Where ``earlier``, the
        file's own versions of earlier chapters' functions are checked on
        their chapters' checks too (:mod:`.own_helpers`): notes, no points.
        ``modules`` (name -> text) are the hand-in's other files that ``source``
        imports, served to it in the child (:mod:`cgfs.child.own_modules`).
        """
        tasks = self.tasks(exercises, integrated)
        sandbox.preflight()  # bad environment input is one line, before any thread starts
        # The trusted answers need no submission: computed while the child runs, by a thread joined on every path,
        # for the functions the file writes out (a stub's are never judged; judging computes whatever is missing).
        stop = threading.Event()
        written = defined_functions(source, self.contract.contract)
        ahead = [t for t in tasks if t.target is None or t.target in written]
        ready = threading.Thread(target=self.prepare, args=(ahead, stop), daemon=True)
        ready.start()
        graded = (file or name).replace("\\", "/").rsplit("/", 1)[-1]
        try:
            run = run_tasks(
                source,
                tasks,
                self.limits,
                task_seconds=self.task_seconds,
                chapter=self.contract,
                source_name=graded if graded.endswith(".py") else "submission.py",
                modules=modules,
            )
        except BaseException:
            stop.set()  # nothing to judge: the answers computed ahead are not waited for
            raise
        finally:
            ready.join()
        run.reuse = {**static_reuse(source, self.contract), **run.reuse}
        report = self.judge(run, exercises, name=name, tasks=tasks, file=file)
        if earlier and report.loaded:
            report.own_helpers = self.earlier.check(source, name=name, file=file, modules=modules)
        return report

    def prepare(self, tasks: list[Task], stop: threading.Event | None = None) -> None:
        """Compute the trusted answers of ``tasks`` ahead of judging: the reference's, and each mistake's alone.

        Everything computed here is kept; :meth:`judge` computes whatever is
        missing itself, so calling this is never needed for correctness.  It
        stops early once the batch is interrupted (Ctrl-C), or ``stop`` is set,
        so as not to hold the grader while it writes what is done.
        """
        self.trusted.prepare(tasks, lambda: sandbox.interrupted() or (stop is not None and stop.is_set()))

    def judge(
        self, run: RunResult, exercises: list[Exercise], *, name: str, tasks: list[Task], file: str | None = None
    ) -> CheckReport:
        """Score a run's answers; every value in the report is computed here."""
        by_id = {t.id: t for t in tasks}
        specs = checks_of(exercises)
        file = name if file is None else file
        functions = list(dict.fromkeys(s.function for s in specs))
        diagnoses = {}
        lost = {t.target for t in tasks if run.answers.get(t.id) and run.answers[t.id].status == "grader-error"}
        for f in functions:
            own = [s for s in specs if s.function == f]
            if _usable(f, run) and f not in lost:  # a diagnosis explains every answer: all must be in
                diagnoses[f] = self.diagnostician.diagnose(f, own, run, by_id, file)
        results = [self.judging.check(spec, run, by_id, diagnoses.get(spec.function)) for spec in specs]
        integrated = None
        answer = run.answers.get("integrated")
        if answer is not None and answer.ok:
            task = by_id["integrated"]
            integrated = compare_images(quantize(answer.value), self.trusted.reference_images(task), task.scene.name)
        mistakes = [m for f in functions if f in diagnoses for m in diagnoses[f].named]
        troubles = {}
        for task in tasks:
            answer = run.answers.get(task.id)
            if task.target is not None and answer is not None and answer.status in TROUBLES:
                troubles.setdefault(task.target, answer.status)
        return CheckReport(
            name,
            results,
            mistakes,
            run.sandbox,
            run.seconds,
            visible(run.output),
            run.status,
            integrated,
            dict(run.problems),
            loaded=bool(run.defined) or run.status == "grader-error",
            load_error="" if run.defined else run.load_error,
            confinement=run.confinement,
            cpu_seconds=run.cpu_seconds,
            grader_error="; ".join(dict.fromkeys(run.faults)) if run.status == "grader-error" else "",
            troubles=troubles,
        )


def _usable(function: str, run: RunResult) -> bool:
    """Whether ``function``'s answers are the student's own to judge (not a problem or a stub).

    A note of reuse does not count here: the child held no implementation of the
    function but the student's, so its answers are the student's whatever the text says.
    """
    if not run.defined and run.load_error:  # the file did not load: nothing of it to judge
        return False
    return not run.problems.get(function) and function in run.defined.get(function, (function,))


__all__ = ["CheckReport", "CheckResult", "Checker", "ImageComparison"]
