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
  (:mod:`cgfs.teaching.relations`), or the smallest failing case is shown.

Expected answers, mistake answers and reference images are computed here,
never in the child, and kept for the life of the :class:`Checker`, so a
batch computes them once.
"""

from __future__ import annotations

import math
import re
import shlex
import threading
from dataclasses import dataclass, field, replace

import numpy as np

from ...canvas import quantize
from ...interval import Interval
from ...model import CHAPTER_MODULES
from ...options import resolve_options
from ...rendering import render_canvas
from ...safetext import visible
from ...scenefile import load_scene
from ..isolation import sandbox
from ..isolation.sandbox import Limits
from ..material.chapter import Chapter, CheckSpec, Exercise, ImageSetup, load_chapter
from ..material.chapter_helpers import Failure, Relation, knowledge
from ..material.mistakes import made
from ..material.probes import PROBE_OPTIONS
from ..material.student_file import contract_parameters, reference_listings, signature_text
from .answers import Answer, AnswerError, Task, decode, encode, evaluate, results_match
from .diagnosis import combinations, explanations, needed
from .reuse import static_reuse
from .runner import GRADER_ERROR, TASK_SECONDS, RunResult, run_tasks

#: The whole-pipeline image shown beside the checks: scene, side, recursion depth.
#: Most characters of what a submission printed shown under one check.
OUTPUT_LIMIT = 4000


@dataclass(frozen=True)
class ImageComparison:
    """A student's image beside the reference's (8-bit, ``(H, W, 3)`` each)."""

    yours: np.ndarray = field(repr=False)
    reference: np.ndarray = field(repr=False)
    share: float  #: share of pixels that differ by more than one level
    first: tuple[int, int] | None  #: ``(column, row)`` of the first differing pixel
    scene: str = ""

    def side_by_side(self, scale: int = 3) -> np.ndarray:
        """yours | reference | difference (differing pixels red on grey), enlarged ``scale`` times."""
        mask = _differing(self.yours, self.reference)
        grey = (0.3 * self.reference.mean(axis=2, keepdims=True)).astype(np.uint8).repeat(3, axis=2)
        grey[mask] = (255, 40, 40)
        gap = np.full((self.yours.shape[0], 2, 3), 255, dtype=np.uint8)
        strip = np.concatenate([self.yours, gap, self.reference, gap, grey], axis=1)
        return strip.repeat(scale, axis=0).repeat(scale, axis=1)


@dataclass(frozen=True)
class CheckResult:
    """One check's outcome, in words a student can act on."""

    name: str
    title: str
    function: str
    listing: str
    exercise: str
    passed: bool
    message: str
    hint: str
    points: float
    max_points: float
    visibility: str = "visible"
    not_implemented: bool = False
    reuse: str = ""  #: a note that the function's text names cgfs's implementation (it changes no points)
    mistakes: tuple[str, ...] = ()
    where: str = ""
    image: ImageComparison | None = None
    output: str = ""  #: what the submission printed during this check's tasks (bounded, made visible)
    relation: str = ""  #: the exact relation between its answers and the expected ones stated in the message

    def as_dict(self) -> dict:
        return {
            "name": self.title,
            "check": self.name,
            "exercise": self.exercise,
            "function": self.function,
            "listing": self.listing,
            "passed": self.passed,
            "not_implemented": self.not_implemented,
            "reuse": self.reuse,
            "message": self.message,
            "hint": self.hint,
            "where": self.where,
            "mistakes": list(self.mistakes),
            "points": self.points,
            "max_points": self.max_points,
            "visibility": self.visibility,
            "relation": self.relation,
            "output": self.output,
        }


@dataclass
class CheckReport:
    """Every check of one submission, plus what the run saw."""

    submission: str
    results: list[CheckResult]
    mistakes: list[str]
    sandbox: str
    seconds: float
    output: str
    status: str  #: ok, or the worst thing the child did: error, crash, memory, timeout; or grader-error
    integrated: ImageComparison | None = None
    problems: dict = field(default_factory=dict)
    loaded: bool = True  #: whether the file loaded at all (False: a syntax error, an exit or a crash at import)
    load_error: str = ""  #: why it did not load, when it did not (the child's words, shown escaped)
    confinement: str = ""  #: the mechanisms that held its children (uid lease, cgroup, rlimits)
    cpu_seconds: float = 0.0  #: CPU time its children used (0 where the sandbox could not count it)
    grader_error: str = ""  #: why the grader could not run some of its checks (status grader-error), for instructors

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def score(self) -> float:
        return sum(r.points for r in self.results)

    @property
    def max_score(self) -> float:
        return sum(r.max_points for r in self.results)

    @property
    def lost(self) -> int:
        """Checks the grading machine could not run (status grader-error): no verdict on the student's code."""
        return sum(r.message == f"not run: {GRADER_ERROR}" for r in self.results)

    def points_by_function(self) -> dict[str, float]:
        points = {}
        for r in self.results:
            points[r.function] = points.get(r.function, 0.0) + r.points
        return points

    def as_dict(self) -> dict:
        return {
            "submission": self.submission,
            "passed": self.passed,
            "score": self.score,
            "max_score": self.max_score,
            "mistakes": list(self.mistakes),
            "sandbox": self.sandbox,
            "status": self.status,
            "seconds": round(self.seconds, 3),
            "checks": [r.as_dict() for r in self.results],
        }

    def _repr_html_(self) -> str:
        from .report_views import report_html

        return report_html(self)


@dataclass(frozen=True)
class _Outcome:
    """A computed answer in comparable form: a value, or the name of the exception raised."""

    ok: bool
    value: object = None
    error: str = ""


@dataclass(frozen=True)
class _Evidence:
    """One answer the student's function gave: a probe case or an image, right or wrong."""

    spec: CheckSpec
    task: Task
    student: _Outcome  #: for an image, the quantized image
    passed: bool
    case: int = 0  #: the probe case's number within its check
    size: int = 0  #: spheres and lights of the case's scene: "smallest" means fewest
    cost: int = 0  #: a guess at the work one call takes (size times the recursion it may go through)


@dataclass
class _Diagnosis:
    """What the checker makes of one function's answers."""

    function: str
    evidence: list[_Evidence]
    explanations: list[tuple[str, ...]] = field(default_factory=list)
    named: tuple[str, ...] = ()  #: the mistakes every explanation holds
    file: str = ""  #: the submission's file as the student names it (for ``cgfs trace``)
    relation: Relation | None = None
    sentences: dict = field(default_factory=dict)  #: task id -> the relation's words for that failing case
    image_failure: tuple | None = None  #: (where, trace command) of the first failing image

    @property
    def failing(self) -> list[_Evidence]:
        return [e for e in self.evidence if not e.passed]

    @property
    def simplest(self) -> _Evidence | None:
        """The smallest failing probe case: fewest spheres and lights, then the first."""
        probes = [e for e in self.failing if e.task.kind == "call"]
        return min(probes, key=lambda e: e.size) if probes else None


class Checker:
    """Runs a chapter's checks; keeps the trusted answers it computes between submissions.

    Parameters
    ----------
    chapter : Chapter, optional
        The material (default: chapter 4 from the installed package).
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
        self._knowledge = knowledge(self.contract)
        self._reference = reference_listings(self.contract)
        #: whether the chapter's listings are the book's (the fast backend renders them as they do)
        self._book_model = set(self.contract.listings) <= set(CHAPTER_MODULES.values())
        self._mistake_listings: dict = {}
        self._outcomes: dict = {}
        self._images: dict = {}
        self._scenes: dict = {}
        self._relation_memo: dict = {}  #: the expected values' parts and variants (relations)
        self._conventions: dict = {}  #: task id -> the task under its convention, then under the other
        #: Held while a trusted answer, image, scene or mistake's listings is computed: the caches above are
        #: shared by the preparing thread, the judging one and every worker of a batch, and a namespace of
        #: listings is rebound while a pixel is traced, so one computation runs at a time, each key once.
        self._trusted = threading.RLock()

    # ---- Planning ----

    def tasks(self, exercises: list[Exercise], integrated: bool = True) -> list[Task]:
        """Every task the child must run for ``exercises`` (plus the whole-pipeline image)."""
        tasks = []
        for spec in _checks(exercises):
            tasks += self._spec_tasks(spec)
        if integrated and self.contract.integrated is not None:
            tasks.append(self._integrated_task())
        return tasks

    def _spec_tasks(self, spec: CheckSpec) -> list[Task]:
        key = _key(spec)
        if spec.image is not None:
            scene, options = self._image_setup(spec.image)
            return [Task(key, "render", scene, options, target=spec.function)]
        cases = self.chapter.probes.cases(spec.function, spec.probe)
        return [
            Task(
                f"{key}#{k}",
                "call",
                case.scene,
                case.options or PROBE_OPTIONS,
                target=spec.function,
                function=spec.function,
                args=case.args,
            )
            for k, case in enumerate(cases)
        ]

    def _integrated_task(self) -> Task:
        image = self.contract.integrated
        scene_name, side, depth = image.scene, image.size, image.recursion_depth
        scene = self._scene(scene_name)
        options = resolve_options(scene, width=side, height=side, recursion_depth=depth)
        return Task("integrated", "render", scene, options, target=None)

    def _image_setup(self, image: ImageSetup):
        """The scene and options of an image check: the scene file's own defaults, then the manifest's."""
        scene = self._scene(image.scene)
        options = resolve_options(
            scene,
            width=image.size,
            height=image.size,
            recursion_depth=image.recursion_depth,
            shadow_epsilon=image.shadow_epsilon,
            reflection_epsilon=image.reflection_epsilon,
        )
        return scene, options

    def _scene(self, name: str):
        with self._trusted:
            if name not in self._scenes:
                self._scenes[name] = load_scene(self.chapter.scenes_dir / f"{name}.toml")
            return self._scenes[name]

    # ---- Running ----

    def check(
        self,
        source: str,
        exercises: list[Exercise],
        *,
        name: str = "submission",
        file: str | None = None,
        integrated: bool = True,
    ) -> CheckReport:
        """Run ``exercises``' checks on submission text ``source`` in a child process.

        ``name`` is the submission's name in the report; ``file`` the path of
        its ``.py`` file as the student knows it (default ``name``), which the
        ``cgfs trace`` commands in the messages name.
        """
        tasks = self.tasks(exercises, integrated)
        # The trusted answers need no submission: compute them while the child runs.
        sandbox.preflight()  # bad environment input is one line, before any thread starts
        stop = threading.Event()
        ready = threading.Thread(target=self.prepare, args=(tasks, stop), daemon=True)
        ready.start()
        graded = (file or name).replace("\\", "/").rsplit("/", 1)[-1]
        try:
            run = self._run(source, tasks, graded)
        except BaseException:
            stop.set()  # nothing to judge: the answers computed ahead are not waited for
            raise
        finally:
            ready.join()
        run.reuse = {**static_reuse(source, self.contract), **run.reuse}
        return self.judge(run, exercises, name=name, tasks=tasks, file=file)

    def _run(self, source: str, tasks: list[Task], graded: str) -> RunResult:
        return run_tasks(
            source,
            tasks,
            self.limits,
            task_seconds=self.task_seconds,
            chapter=self.contract,
            source_name=graded if graded.endswith(".py") else "submission.py",
        )

    def prepare(self, tasks: list[Task], stop: threading.Event | None = None) -> None:
        """Compute the trusted answers of ``tasks`` ahead of judging: the reference's, and each mistake's alone.

        Everything computed here is kept; :meth:`judge` computes whatever is
        missing itself, so calling this is never needed for correctness.  It
        stops early once the batch is interrupted (Ctrl-C), or ``stop`` is set,
        so as not to hold the grader while it writes what is done.
        """

        def stopped() -> bool:
            return sandbox.interrupted() or (stop is not None and stop.is_set())

        for task in tasks:
            if stopped():
                return
            if task.kind == "render":
                self._reference_images(task)
        for task in tasks:
            if stopped():
                return
            if task.kind != "call":
                continue
            self._reference_outcomes(task)
            for mistake in self.chapter.mistakes_of(task.function):
                listings = self._combination((mistake.id,))
                if listings is not None:
                    self._outcome(mistake.id, listings, task)
        # The combinations a wrong function's diagnosis may try, made (compiled) ahead.
        for function in dict.fromkeys(t.target for t in tasks if t.target is not None):
            candidates = [m.id for m in self.chapter.mistakes_of(function)]
            for combo in combinations(candidates):
                if stopped():
                    return
                self._combination(combo)

    def judge(
        self, run: RunResult, exercises: list[Exercise], *, name: str, tasks: list[Task], file: str | None = None
    ) -> CheckReport:
        """Score a run's answers; every value in the report is computed here."""
        by_id = {t.id: t for t in tasks}
        specs = _checks(exercises)
        file = name if file is None else file
        functions = list(dict.fromkeys(s.function for s in specs))
        diagnoses = {}
        lost = {t.target for t in tasks if run.answers.get(t.id) and run.answers[t.id].status == "grader-error"}
        for f in functions:
            own = [s for s in specs if s.function == f]
            if self._usable(f, run) and f not in lost:  # a diagnosis explains every answer: all must be in
                diagnoses[f] = self._diagnose(f, own, run, by_id, file)
        results = [
            _with_reuse_note(self._judge_spec(spec, run, by_id, diagnoses.get(spec.function)), run) for spec in specs
        ]
        integrated = None
        answer = run.answers.get("integrated")
        if answer is not None and answer.ok:
            task = by_id["integrated"]
            integrated = _compare_images(quantize(answer.value), self._reference_images(task), task.scene.name)
        mistakes = [m for f in functions if f in diagnoses for m in diagnoses[f].named]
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
        )

    def _usable(self, function: str, run: RunResult) -> bool:
        """Whether ``function``'s answers are the student's own to judge (not a problem or a stub).

        A note of reuse does not count here: the child held no implementation of the
        function but the student's, so its answers are the student's whatever the text says.
        """
        return not run.problems.get(function) and function in run.defined.get(function, (function,))

    # ---- Diagnosis ----

    def _diagnose(self, function: str, specs: list[CheckSpec], run: RunResult, by_id: dict, file: str) -> _Diagnosis:
        """Every answer of ``function``, and what explains the wrong ones (:mod:`cgfs.teaching.checking.diagnosis`)."""
        evidence = []
        for spec in specs:
            if spec.image is not None:
                evidence.append(self._image_evidence(spec, by_id[_key(spec)], run.answers[_key(spec)]))
                continue
            cases = self.chapter.probes.cases(spec.function, spec.probe)
            for k, task in enumerate(_probe_tasks(spec, by_id)):
                outcome = _as_outcome(run.answers[task.id])
                passed = any(
                    _same(task, outcome, right, self.contract.kinds) for right in self._reference_outcomes(task)
                )
                evidence.append(
                    _Evidence(spec, task, outcome, passed, k, _size(cases[k].scene), _cost(task, self.contract))
                )
        diagnosis = _Diagnosis(function, evidence, file=file)
        if not diagnosis.failing:
            return diagnosis
        first_image = next((e for e in diagnosis.failing if e.task.kind == "render" and e.student.ok), None)
        if first_image is not None:
            diagnosis.image_failure = self._image_pointer(first_image, file)
        # The telling and cheap answers first: failing probes, small scenes, then the rest, images last.
        ordered = sorted(evidence, key=lambda e: (e.task.kind == "render", e.passed, e.cost))
        candidates = [m.id for m in self.chapter.mistakes_of(function)]
        diagnosis.explanations = explanations(candidates, ordered, self._reproduces)
        if diagnosis.explanations:
            common = set.intersection(*(set(e) for e in diagnosis.explanations))
            diagnosis.named = tuple(m for m in candidates if m in common)
        if not diagnosis.named:
            failures = [
                Failure(e.task, self._reference_outcomes(e.task)[0].value, e.student.value)
                for e in diagnosis.failing
                if e.task.kind == "call" and e.student.ok and self._reference_outcomes(e.task)[0].ok
            ]
            if failures and len(failures) == len([e for e in diagnosis.failing if e.task.kind == "call"]):
                with self._trusted:  # the memo is shared, and the relations run the reference's functions
                    diagnosis.relation = self._knowledge.relation(function, failures, self._relation_memo)
                if diagnosis.relation is not None:
                    diagnosis.sentences = {f.task.id: s for f, s in zip(failures, diagnosis.relation.sentences)}
        return diagnosis

    def _image_evidence(self, spec: CheckSpec, task: Task, answer: Answer) -> _Evidence:
        if not answer.ok:
            return _Evidence(spec, task, _as_outcome(answer), False, size=_IMAGE, cost=_IMAGE)
        yours = quantize(answer.value)
        share = min(_share(yours, r) for r in self._reference_images(task))
        passed = share <= spec.image.max_differing
        return _Evidence(spec, task, _Outcome(True, yours), passed, size=_IMAGE, cost=_IMAGE)

    def _image_pointer(self, item: _Evidence, file: str) -> tuple[str, str]:
        """Where a failing image first differs, and the ``cgfs trace`` command that steps through it."""
        comparison = _compare_images(item.student.value, self._reference_images(item.task), item.spec.image.scene)
        column, row = comparison.first
        options = item.task.options
        where = f"pixel ({column}, {row}) of {item.spec.image.scene} at {options.width}x{options.height}"
        # the flags that change what the scene file gives cgfs trace, and no others
        given = resolve_options(item.task.scene, width=options.width, height=options.height)
        flags = [f"--size {options.width}x{options.height}"]
        if options.recursion_depth != given.recursion_depth:
            flags.append(f"--recursion-depth {options.recursion_depth}")
        if options.shadow_epsilon != given.shadow_epsilon:
            flags.append(f"--shadow-epsilon {options.shadow_epsilon:g}")
        if options.reflection_epsilon != given.reflection_epsilon:
            flags.append(f"--reflection-epsilon {options.reflection_epsilon:g}")
        if options.interval is not given.interval:
            flags.append(f"--interval {options.interval.value}")
        command = (
            f"cgfs trace {item.spec.image.scene} --pixel {column},{row} {' '.join(flags)} "
            f"--submission {shlex.quote(visible(file, newlines=False))}"
        )
        return where, command

    def _reproduces(self, mistakes: tuple[str, ...], item: _Evidence) -> bool:
        """Whether the reference with ``mistakes`` made gives the student's answer ``item``."""
        key = "+".join(mistakes)
        listings = self._combination(mistakes)
        if listings is None:
            return False
        if item.task.kind == "render":
            limit = item.spec.image.max_differing
            for t in self._both(item.task):
                theirs = self._image_outcome(key, listings, t)
                if item.student.ok and theirs.ok and _share(theirs.value, item.student.value) <= limit:
                    return True
                if not item.student.ok and not theirs.ok and item.student.error == theirs.error != "":
                    return True
            return False
        for t in self._both(item.task):
            theirs = self._outcome(key, listings, t)
            if _same(t, item.student, theirs, self.contract.kinds):
                return True
            if theirs.error == "RecursionError":  # an endless recursion ends no other way under the other convention
                return False
        return False

    def _combination(self, mistakes: tuple[str, ...]):
        key = "+".join(mistakes)
        with self._trusted:
            if key not in self._mistake_listings:
                self._mistake_listings[key] = made([self.chapter.mistake(m) for m in mistakes])
            return self._mistake_listings[key]

    # ---- Results ----

    def _judge_spec(self, spec: CheckSpec, run: RunResult, by_id: dict, diagnosis: _Diagnosis | None) -> CheckResult:
        key = _key(spec)
        own = [run.answers[t.id] for t in (_probe_tasks(spec, by_id) if spec.image is None else [by_id[key]])]
        base = dict(
            name=spec.name,
            title=spec.title,
            function=spec.function,
            listing=spec.listing,
            exercise=spec.exercise,
            max_points=spec.points,
            visibility=spec.visibility,
            output=_printed(own),
        )
        lost = next((a for a in own if a.status == "grader-error"), None)
        if lost is not None:  # the grader's failure: no verdict on the student's code, and no points counted
            return CheckResult(passed=False, message=lost.error, hint="", points=0.0, **base)
        problem = run.problems.get(spec.function)
        if problem:
            return CheckResult(
                passed=False,
                message=problem,
                points=0.0,
                hint=f"Define it as {signature_text(spec.function, self.contract)}.",
                **base,
            )
        if diagnosis is None:
            return CheckResult(
                passed=False,
                not_implemented=True,
                points=0.0,
                message=f"not implemented: the submission does not define {spec.function} "
                "(or it still raises NotImplementedError)",
                hint=f"Write {signature_text(spec.function, self.contract)}; see the exercise's README.",
                **base,
            )
        evidence = [e for e in diagnosis.evidence if e.spec is spec]
        if spec.image is not None:
            return self._judge_image(spec, evidence[0], own[0], diagnosis, base)
        return self._judge_probe(spec, evidence, own, diagnosis, base)

    def _judge_probe(
        self, spec: CheckSpec, evidence: list[_Evidence], answers: list[Answer], diagnosis: _Diagnosis, base: dict
    ) -> CheckResult:
        failing = [e for e in evidence if not e.passed]
        if not failing:
            return CheckResult(
                passed=True, message=f"right on {_cases(len(evidence))}", hint="", points=spec.points, **base
            )
        item = min(failing, key=lambda e: e.size)
        case = self.chapter.probes.cases(spec.function, spec.probe)[item.case]
        answer = answers[evidence.index(item)]
        expected = self._reference_outcomes(item.task)[0]
        if answer.status == "timeout":
            message = f"for {case.where}: {answer.error}"
        elif item.student.ok:
            got = self._show(item.task, item.student)
            message = f"for {case.where}: expected {self._show(item.task, expected)}, got {got}"
        else:
            message = f"for {case.where}: {_error_words(answer)}; expected {self._show(item.task, expected)}"
        named, relation = (), ""
        if diagnosis.named:
            named = needed(diagnosis.named, failing, self._reproduces) if len(diagnosis.explanations) == 1 else ()
            named = named or diagnosis.named
            if len(diagnosis.named) > 1:
                titles = "; ".join(_inline(self.chapter.mistake(m).title) for m in diagnosis.named)
                message += (
                    f". Every answer of your {spec.function} equals the reference's with these "
                    f"{len(diagnosis.named)} mistakes made together: {titles}"
                )
            hint = self._hint(spec, named)
            message += self._alternatives(diagnosis)
        else:
            sentence = diagnosis.sentences.get(item.task.id)
            if sentence:
                message += f"; {sentence}"
                relation = diagnosis.relation.name
            message += self._alternatives(diagnosis)
            hint = self._pointer(spec, diagnosis, item)
            simplest = diagnosis.simplest
            if not sentence and diagnosis.image_failure is not None and simplest is not None and simplest.spec is spec:
                where, command = diagnosis.image_failure
                message += f". Your {spec.function} also changes {where}; step through it: {command}"
        return CheckResult(
            passed=False,
            message=message,
            hint=hint,
            points=0.0,
            mistakes=named,
            relation=relation,
            where=case.where,
            **base,
        )

    def _judge_image(
        self, spec: CheckSpec, item: _Evidence, answer: Answer, diagnosis: _Diagnosis, base: dict
    ) -> CheckResult:
        limit = spec.image.max_differing
        if not answer.ok:
            return CheckResult(
                passed=False,
                points=0.0,
                hint=self._hint(spec, diagnosis.named) if diagnosis.named else self._pointer(spec, diagnosis, item),
                mistakes=diagnosis.named,
                message=f"rendering {spec.image.scene} with it: {_error_words(answer)}",
                **base,
            )
        comparison = _compare_images(item.student.value, self._reference_images(item.task), spec.image.scene)
        if item.passed:
            return CheckResult(
                passed=True,
                points=spec.points,
                hint="",
                image=comparison,
                message=f"{spec.image.scene}: {comparison.share:.2%} of the pixels differ (at most {limit:.1%} may)",
                **base,
            )
        where, command = self._image_pointer(item, diagnosis.file)
        message = (
            f"{comparison.share:.1%} of the pixels of {spec.image.scene} differ from the reference "
            f"(at most {limit:.1%} may); the first is {where}"
        )
        if diagnosis.named:
            titles = "; ".join(_inline(self.chapter.mistake(m).title) for m in diagnosis.named)
            these = "this mistake" if len(diagnosis.named) == 1 else "these mistakes"
            message += f". Your image equals the reference's with {these}: {titles}"
            hint = self._hint(spec, diagnosis.named)
        else:
            hint = self._pointer(spec, diagnosis, item)
        message += f". Step through that pixel: {command}"
        return CheckResult(
            passed=False,
            points=0.0,
            hint=hint,
            image=comparison,
            mistakes=diagnosis.named,
            where=where,
            message=message,
            **base,
        )

    def _hint(self, spec: CheckSpec, named: tuple[str, ...]) -> str:
        return " ".join(self.chapter.mistake(m).hint for m in named)

    def _alternatives(self, diagnosis: _Diagnosis) -> str:
        """Words for explanations the checks cannot tell apart (only what they all hold is named)."""
        if len(diagnosis.explanations) < 2:
            return ""
        ways = "; ".join(
            " with ".join(_inline(self.chapter.mistake(m).title) for m in combo) for combo in diagnosis.explanations
        )
        return f". Your answers equal the reference's with any one of these, which the checks cannot tell apart: {ways}"

    def _pointer(self, spec: CheckSpec, diagnosis: _Diagnosis, item: _Evidence) -> str:
        """What this check looks at, and where the function goes wrong in a smaller case if elsewhere."""
        words = f"What this checks: {spec.description}" if spec.description else ""
        simplest = diagnosis.simplest
        if simplest is not None and simplest.spec is not spec and simplest.size < item.size:
            words += (
                f" Your {spec.function} already goes wrong in a smaller case, in the check "
                f"'{simplest.spec.title}': start there."
            )
        return words.strip()

    def _show(self, task: Task, outcome: _Outcome) -> str:
        if not outcome.ok:
            return f"an error ({outcome.error})"
        value = outcome.value
        kind = self.contract.kinds[task.function]
        if kind == "hit":
            index, t = value
            return "no sphere (None, inf)" if index is None else f"sphere {index} at t = {_num(t)}"
        if kind == "ray":
            return "O = (" + ", ".join(map(_num, value[0])) + "), D = (" + ", ".join(map(_num, value[1])) + ")"
        shown = "(" + ", ".join(_num(v) for v in value) + ")" if isinstance(value, tuple) else _num(value)
        words = self._knowledge.describe_value(task.function, value)
        return f"{shown} {words}" if words else shown

    # ---- Trusted answers ----

    def _reference_outcomes(self, task: Task) -> list[_Outcome]:
        """The reference's answer under the task's interval convention, then under the other one."""
        return [self._outcome("reference", self._reference, t) for t in self._both(task)]

    def _both(self, task: Task) -> list[Task]:
        with self._trusted:
            if task.id not in self._conventions or self._conventions[task.id][0] is not task:
                self._conventions[task.id] = _both_conventions(task)
            return self._conventions[task.id]

    def _outcome(self, who: str, listings, task: Task) -> _Outcome:
        key = (who, task.id, task.options.interval)
        with self._trusted:
            if key not in self._outcomes:
                self._outcomes[key] = _evaluated(listings, task, self.contract.contract)
            return self._outcomes[key]

    def _reference_images(self, task: Task) -> list[np.ndarray]:
        images = []
        for t in _both_conventions(task):
            key = ("reference", t.id, t.options)
            with self._trusted:
                if key not in self._images:
                    if self._book_model:  # the fast backend renders the book's models bit for bit, faster
                        canvas = render_canvas(t.scene, t.options, "fast")
                    else:  # a chapter of listings of its own: they are the reference
                        canvas = self._reference.render(t.scene, t.options)
                    self._images[key] = quantize(canvas)
                images.append(self._images[key])
        return images

    def _image_outcome(self, who: str, listings, task: Task) -> _Outcome:
        key = (who, task.id, task.options)
        with self._trusted:
            if key not in self._images:
                try:
                    self._images[key] = _Outcome(True, quantize(listings.render(task.scene, task.options)))
                except RecursionError:
                    self._images[key] = _Outcome(False, error="RecursionError")
                except Exception as exc:
                    self._images[key] = _Outcome(False, error=exc.__class__.__name__)
            return self._images[key]


def _evaluated(listings, task: Task, contract) -> _Outcome:
    """``task`` run with trusted ``listings`` in this process, as the child would answer it."""
    try:
        return _Outcome(True, decode(task, encode(task, evaluate(listings, task, contract), contract), contract))
    except AnswerError as exc:
        return _Outcome(False, error=f"AnswerError: {exc}")
    except RecursionError:
        return _Outcome(False, error="RecursionError")
    except Exception as exc:
        return _Outcome(False, error=exc.__class__.__name__)


# ---- Comparisons ----


#: The size and cost of an image: more than any probe case's.
_IMAGE = 1 << 30


def _size(scene) -> int:
    return len(scene.spheres) + len(scene.lights)


def _cost(task: Task, chapter) -> int:
    """Spheres and lights, times one plus the recursion depth the call is given (if its function takes one)."""
    parameters = contract_parameters(task.function, chapter)
    depth = task.args[parameters.index("recursion_depth")] if "recursion_depth" in parameters else 0
    return _size(task.scene) * (1 + max(0, int(depth)))


def _with_reuse_note(result: CheckResult, run: RunResult) -> CheckResult:
    """``result`` with a friendly note where the function's text reaches for cgfs's implementation.

    Only a word: the child held no implementation of the function but the student's.
    """
    note = run.reuse.get(result.function)
    if not note:
        return result
    note = f"{result.function} {note}; it was graded on what your own code computed"
    return replace(result, reuse=note, hint=f"Note: {note}. {result.hint}".strip())


def _key(spec: CheckSpec) -> str:
    return f"{spec.exercise}/{spec.function}/{spec.name}"


def _probe_tasks(spec: CheckSpec, by_id: dict) -> list[Task]:
    """The call tasks of a probe check, in case order (none for an image check)."""
    return [t for t in by_id.values() if t.id.startswith(_key(spec) + "#")]


def _checks(exercises: list[Exercise]) -> list[CheckSpec]:
    return [spec for e in exercises for spec in e.checks]


def _both_conventions(task: Task) -> list[Task]:
    """``task``, then the same task under the other interval convention."""
    other = Interval.OPEN if task.options.interval is Interval.CLOSED else Interval.CLOSED
    return [task, replace(task, options=replace(task.options, interval=other))]


def _as_outcome(answer: Answer) -> _Outcome:
    if answer.ok:
        return _Outcome(True, answer.value)
    return _Outcome(False, error=answer.error.split(" ", 1)[0].rstrip(":") if answer.status == "error" else "")


def _same(task: Task, a: _Outcome, b: _Outcome, kinds: dict) -> bool:
    if a.ok and b.ok:
        return results_match(kinds[task.function], b.value, a.value)
    return not a.ok and not b.ok and bool(a.error) and a.error == b.error


def _differing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (np.abs(a.astype(np.int16) - b.astype(np.int16)) > 1).any(axis=2)


def _share(a: np.ndarray, b: np.ndarray) -> float:
    return float(_differing(a, b).mean())


def _compare_images(yours: np.ndarray, references: list[np.ndarray], scene: str) -> ImageComparison:
    reference = min(references, key=lambda r: _share(yours, r))
    mask = _differing(yours, reference)
    rows, columns = np.nonzero(mask)
    first = (int(columns[0]), int(rows[0])) if len(rows) else None
    return ImageComparison(yours, reference, float(mask.mean()), first, scene)


# ---- Words ----


def _printed(answers: list[Answer]) -> str:
    """What the submission printed during ``answers``' tasks, joined, bounded and made visible."""
    return visible("".join(a.output for a in answers), OUTPUT_LIMIT)


def _inline(title: str) -> str:
    """A title inside a sentence: ``The mix weights are swapped`` -> ``the mix ...``; ``D is ...`` stays."""
    first = title.split(" ", 1)[0]
    return title[0].lower() + title[1:] if len(first) > 1 and first[1:].islower() else title


def _cases(n: int) -> str:
    return "the 1 case" if n == 1 else f"all {n} cases"


def _error_words(answer: Answer) -> str:
    if answer.status == "not-implemented":
        return "it raises NotImplementedError"
    if answer.status == "error" and re.match(r"[A-Z]\w*(Error|Exception|Exit|Interrupt)\b", answer.error):
        return f"it raised {answer.error}"
    return answer.error


def _num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.10g}"


__all__ = ["CheckReport", "CheckResult", "Checker", "ImageComparison"]
