"""Checks: a submission's functions against the reference, scored, with the mistake named.

One engine serves the student's ``cgfs check`` and the instructor's ``cgfs
grade``.  :class:`Checker` turns an exercise's manifest into tasks
(:mod:`cgfs.teaching.tasks`), runs them with the submission in a child
process (:mod:`cgfs.teaching.runner`), and judges every answer itself:

- each function is scored **in isolation**: its tasks run with the
  submission's function and the reference's others, so a mistake costs points
  only where it is;
- an answer is right when it equals the reference's within rounding under
  either interval convention (the listing's closed one or the demos' open
  one); images may differ on a few pixels (silhouettes, shadow edges);
- a wrong answer is compared with the answers of the reference carrying each
  catalogued mistake of that function; the mistakes whose answers it equals
  give the hint, the feedback and the gradebook's ``mistakes``.

Expected answers, mistake answers and reference images are computed here,
never in the child, and kept for the life of the :class:`Checker`, so a
batch computes them once.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace

import numpy as np

from ..canvas import quantize
from ..chapters import scenes_dir
from ..interval import Interval
from ..options import RenderOptions, resolve_options
from ..rendering import render_canvas
from ..scenefile import load_scene
from .material import Chapter, CheckSpec, Exercise, ImageSetup, load_chapter
from .reuse import static_reuse
from .runner import TASK_SECONDS, RunResult, run_tasks
from .sandbox import Limits
from .submission import CONTRACT, reference_listings, signature_text
from .tasks import Answer, AnswerError, Task, answers_match, decode, encode, evaluate

#: Options of probe calls that do not set their own.
PROBE_OPTIONS = RenderOptions(width=64, height=64)
#: The whole-pipeline image shown beside the checks: scene, side, recursion depth.
INTEGRATED = ("official-reflections-demo", 64, 3)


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
    status: str  #: ok, or the worst thing the child did: error, crash, memory, timeout
    integrated: ImageComparison | None = None
    problems: dict = field(default_factory=dict)
    loaded: bool = True  #: whether the file loaded at all (False: a syntax error, an exit or a crash at import)
    load_error: str = ""  #: why it did not load, when it did not (the child's words, shown escaped)

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def score(self) -> float:
        return sum(r.points for r in self.results)

    @property
    def max_score(self) -> float:
        return sum(r.max_points for r in self.results)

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
        from .views import report_html

        return report_html(self)


@dataclass(frozen=True)
class _Outcome:
    """A computed answer in comparable form: a value, or the name of the exception raised."""

    ok: bool
    value: object = None
    error: str = ""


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

    def __init__(self, chapter: Chapter | None = None, limits: Limits | None = None,
                 task_seconds: float = TASK_SECONDS):
        self.chapter = chapter or load_chapter()
        self.limits = limits or Limits()
        self.task_seconds = task_seconds
        self._reference = reference_listings()
        self._mistake_listings = {}
        self._outcomes: dict = {}
        self._images: dict = {}
        self._scenes: dict = {}

    # ---- Planning ----

    def tasks(self, exercises: list[Exercise], integrated: bool = True) -> list[Task]:
        """Every task the child must run for ``exercises`` (plus the whole-pipeline image)."""
        tasks = []
        for spec in _checks(exercises):
            tasks += self._spec_tasks(spec)
        if integrated:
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
        scene_name, side, depth = INTEGRATED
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
        if name not in self._scenes:
            self._scenes[name] = load_scene(scenes_dir(self.chapter.name) / f"{name}.toml")
        return self._scenes[name]

    # ---- Running ----

    def check(
        self,
        source: str,
        exercises: list[Exercise],
        *,
        name: str = "submission",
        integrated: bool = True,
        slot: int = 0,
        source_name: str | None = None,
    ) -> CheckReport:
        """Run ``exercises``' checks on submission text ``source`` in a child process.

        ``source_name`` is the file name messages give (default: ``name``'s, where it is a ``.py`` file).
        """
        tasks = self.tasks(exercises, integrated)
        if source_name is None:
            source_name = name.replace("\\", "/").rsplit("/", 1)[-1] if name.endswith(".py") else "submission.py"
        run = run_tasks(
            source, tasks, self.limits, task_seconds=self.task_seconds, slot=slot, source_name=source_name
        )
        run.reuse = {**static_reuse(source), **run.reuse}
        return self.judge(run, exercises, name=name, tasks=tasks)

    def judge(self, run: RunResult, exercises: list[Exercise], *, name: str, tasks: list[Task]) -> CheckReport:
        """Score a run's answers; every value in the report is computed here."""
        by_id = {t.id: t for t in tasks}
        specs = _checks(exercises)
        consistent = {f: self._consistent_mistakes(f, specs, run, by_id) for f in {s.function for s in specs}}
        results = [self._judge_spec(spec, run, by_id, consistent[spec.function], name) for spec in specs]
        integrated = None
        answer = run.answers.get("integrated")
        if answer is not None and answer.ok:
            task = by_id["integrated"]
            integrated = _compare_images(quantize(answer.value), self._reference_images(task), task.scene.name)
        mistakes = _named_mistakes(results)
        return CheckReport(
            name,
            results,
            mistakes,
            run.sandbox,
            run.seconds,
            run.output,
            run.status,
            integrated,
            dict(run.problems),
            loaded=bool(run.defined),
            load_error="" if run.defined else run.load_error,
        )

    def _consistent_mistakes(self, function: str, specs: list[CheckSpec], run: RunResult, by_id: dict) -> set:
        """The catalogued mistakes of ``function`` whose answers equal the student's on every probe."""
        tasks = [t for spec in specs if spec.function == function for t in _probe_tasks(spec, by_id)]
        student = [_as_outcome(run.answers[t.id]) for t in tasks]
        if not tasks or all(any(_same(t, s, r) for r in self._reference_outcomes(t)) for t, s in zip(tasks, student)):
            return set()
        return {
            m.id
            for m in self.chapter.mistakes_of(function)
            if all(any(_same(t, s, o) for o in self._mistake_outcomes(m.id, t)) for t, s in zip(tasks, student))
        }

    def _judge_spec(self, spec: CheckSpec, run: RunResult, by_id: dict, consistent: set, name: str) -> CheckResult:
        result = self._judge_answers(spec, run, by_id, consistent, name)
        note = run.reuse.get(spec.function)
        if note:  # a friendly word only: the child held no implementation of this function but the student's
            note = f"{spec.function} {note}; it was graded on what your own code computed"
            return replace(result, reuse=note, hint=f"Note: {note}. {result.hint}".strip())
        return result

    def _judge_answers(self, spec: CheckSpec, run: RunResult, by_id: dict, consistent: set, name: str) -> CheckResult:
        base = dict(
            name=spec.name,
            title=spec.title,
            function=spec.function,
            listing=spec.listing,
            exercise=spec.exercise,
            max_points=spec.points,
            visibility=spec.visibility,
        )
        problem = run.problems.get(spec.function)
        if problem:
            return CheckResult(
                passed=False, message=problem, points=0.0, hint=f"Define it as {signature_text(spec.function)}.", **base
            )
        if spec.function not in run.defined.get(spec.function, (spec.function,)):
            return CheckResult(
                passed=False,
                not_implemented=True,
                points=0.0,
                message=f"not implemented: the submission does not define {spec.function} "
                "(or it still raises NotImplementedError)",
                hint=f"Write {signature_text(spec.function)}; see the exercise's README.",
                **base,
            )
        key = _key(spec)
        if spec.image is not None:
            return self._judge_image(spec, by_id[key], run.answers[key], base, consistent, name)
        tasks = _probe_tasks(spec, by_id)
        return self._judge_probe(spec, tasks, [run.answers[t.id] for t in tasks], base, consistent)

    def _judge_probe(
        self, spec: CheckSpec, tasks: list[Task], answers: list[Answer], base: dict, consistent: set
    ) -> CheckResult:
        cases = self.chapter.probes.cases(spec.function, spec.probe)
        student = [_as_outcome(a) for a in answers]
        failing = None
        for k, (task, outcome) in enumerate(zip(tasks, student)):
            if not any(_same(task, outcome, right) for right in self._reference_outcomes(task)):
                failing = k
                break
        if failing is None:
            return CheckResult(
                passed=True, message=f"right on {_cases(len(tasks))}", hint="", points=spec.points, **base
            )
        # Which catalogued mistakes give exactly these answers (and differ from the reference)?
        matched = []
        for mistake in self.chapter.mistakes_of(spec.function):
            answers_of_mistake = [self._mistake_outcomes(mistake.id, t) for t in tasks]
            same_everywhere = all(
                any(_same(t, s, m) for m in ms) for t, s, ms in zip(tasks, student, answers_of_mistake)
            )
            if same_everywhere:
                matched.append(mistake.id)
        matched = _prefer(matched, consistent)
        task, outcome, case = tasks[failing], student[failing], cases[failing]
        expected = self._reference_outcomes(task)[0]
        if answers[failing].status == "timeout":
            message = f"for {case.where}: {answers[failing].error}"
        elif outcome.ok:
            message = f"for {case.where}: expected {_show(task, expected)}, got {_show(task, outcome)}"
        else:
            message = f"for {case.where}: {_error_words(answers[failing])}; expected {_show(task, expected)}"
        return CheckResult(
            passed=False,
            message=message,
            hint=self._hint(spec, matched),
            points=0.0,
            mistakes=tuple(matched),
            where=case.where,
            **base,
        )

    def _judge_image(
        self, spec: CheckSpec, task: Task, answer: Answer, base: dict, consistent: set, name: str
    ) -> CheckResult:
        limit = spec.image.max_differing
        if not answer.ok:
            return CheckResult(
                passed=False,
                points=0.0,
                hint=self._hint(spec, []),
                message=f"rendering {spec.image.scene} with it: {_error_words(answer)}",
                **base,
            )
        yours = quantize(answer.value)
        comparison = _compare_images(yours, self._reference_images(task), spec.image.scene)
        if comparison.share <= limit:
            return CheckResult(
                passed=True,
                points=spec.points,
                hint="",
                image=comparison,
                message=f"{spec.image.scene}: {comparison.share:.2%} of the pixels differ (at most {limit:.1%} may)",
                **base,
            )
        candidates = [m.id for m in self.chapter.mistakes_of(spec.function) if not consistent or m.id in consistent]
        matched = [m for m in candidates if self._mistake_image_matches(m, task, yours, limit)]
        column, row = comparison.first
        where = f"pixel ({column}, {row}) of {spec.image.scene} at {task.options.width}x{task.options.height}"
        message = (
            f"{comparison.share:.1%} of the pixels of {spec.image.scene} differ from the reference "
            f"(at most {limit:.1%} may); the first is {where}"
        )
        if matched:
            titles = "; ".join(self.chapter.mistake(m).title.lower() for m in matched)
            message += f". Your image equals the reference's with this mistake: {titles}"
        options = task.options
        message += (
            f". Step through that pixel: cgfs trace {spec.image.scene} --pixel {column},{row} "
            f"--size {options.width}x{options.height} --recursion-depth {options.recursion_depth} "
            f"--shadow-epsilon {options.shadow_epsilon:g} --reflection-epsilon {options.reflection_epsilon:g} "
            f"--interval {options.interval.value} --submission {name}"
        )
        return CheckResult(
            passed=False,
            points=0.0,
            hint=self._hint(spec, matched),
            image=comparison,
            mistakes=tuple(matched),
            where=where,
            message=message,
            **base,
        )

    def _hint(self, spec: CheckSpec, matched: list[str]) -> str:
        if matched:
            return " Or: ".join(self.chapter.mistake(m).hint for m in matched)
        return f"What this checks: {spec.description}" if spec.description else ""

    # ---- Trusted answers ----

    def _reference_outcomes(self, task: Task) -> list[_Outcome]:
        """The reference's answer under the task's interval convention, then under the other one."""
        return [self._outcome("reference", self._reference, t) for t in _both_conventions(task)]

    def _mistake_outcomes(self, mistake_id: str, task: Task) -> list[_Outcome]:
        listings = self._mistake(mistake_id)
        return [self._outcome(mistake_id, listings, t) for t in _both_conventions(task)]

    def _mistake(self, mistake_id: str):
        if mistake_id not in self._mistake_listings:
            self._mistake_listings[mistake_id] = self.chapter.mistake(mistake_id).listings()
        return self._mistake_listings[mistake_id]

    def _outcome(self, who: str, listings, task: Task) -> _Outcome:
        key = (who, task.id, task.options.interval)
        if key not in self._outcomes:
            try:
                self._outcomes[key] = _Outcome(True, decode(task, encode(task, evaluate(listings, task))))
            except AnswerError as exc:
                self._outcomes[key] = _Outcome(False, error=f"AnswerError: {exc}")
            except RecursionError:
                self._outcomes[key] = _Outcome(False, error="RecursionError")
            except Exception as exc:
                self._outcomes[key] = _Outcome(False, error=exc.__class__.__name__)
        return self._outcomes[key]

    def _reference_images(self, task: Task) -> list[np.ndarray]:
        images = []
        for t in _both_conventions(task):
            key = ("reference", t.id, t.options)
            if key not in self._images:
                self._images[key] = quantize(render_canvas(t.scene, t.options, "fast"))
            images.append(self._images[key])
        return images

    def _mistake_image_matches(self, mistake_id: str, task: Task, yours: np.ndarray, limit: float) -> bool:
        reference = self._reference_images(task)
        for t in _both_conventions(task):
            key = (mistake_id, t.id, t.options)
            if key not in self._images:
                try:
                    self._images[key] = quantize(self._mistake(mistake_id).render(t.scene, t.options))
                except Exception:
                    self._images[key] = None
            image = self._images[key]
            if image is None:
                continue
            if _share(image, yours) <= limit and min(_share(image, r) for r in reference) > limit:
                return True
        return False


# ---- Comparisons ----


def _key(spec: CheckSpec) -> str:
    return f"{spec.exercise}/{spec.function}/{spec.name}"


def _probe_tasks(spec: CheckSpec, by_id: dict) -> list[Task]:
    """The call tasks of a probe check, in case order (none for an image check)."""
    return [t for t in by_id.values() if t.id.startswith(_key(spec) + "#")]


def _prefer(matched: list[str], consistent: set) -> list[str]:
    """The matches that agree with every probe of the function, when there are such; else all."""
    return [m for m in matched if m in consistent] or matched


def _checks(exercises: list[Exercise]) -> list[CheckSpec]:
    return [spec for e in exercises for spec in e.checks]


def _both_conventions(task: Task) -> list[Task]:
    other = Interval.OPEN if task.options.interval is Interval.CLOSED else Interval.CLOSED
    return [task, replace(task, options=replace(task.options, interval=other))]


def _as_outcome(answer: Answer) -> _Outcome:
    if answer.ok:
        return _Outcome(True, answer.value)
    return _Outcome(False, error=answer.error.split(" ", 1)[0].rstrip(":") if answer.status == "error" else "")


def _same(task: Task, a: _Outcome, b: _Outcome) -> bool:
    if a.ok and b.ok:
        return answers_match(task, b.value, a.value)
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


def _named_mistakes(results: list[CheckResult]) -> list[str]:
    """The mistakes the failed checks point at, most evidence first."""
    counts: dict[str, int] = {}
    for r in results:
        for m in r.mistakes:
            counts[m] = counts.get(m, 0) + 1
    return sorted(counts, key=lambda m: -counts[m])


# ---- Words ----


def _cases(n: int) -> str:
    return "the 1 case" if n == 1 else f"all {n} cases"


def _error_words(answer: Answer) -> str:
    if answer.status == "not-implemented":
        return "it raises NotImplementedError"
    if answer.status == "error" and re.match(r"[A-Z]\w*(Error|Exception|Exit|Interrupt)\b", answer.error):
        return f"it raised {answer.error}"
    return answer.error


def _show(task: Task, outcome: _Outcome) -> str:
    if not outcome.ok:
        return f"an error ({outcome.error})"
    value = outcome.value
    kind = {"intersect_ray_sphere": "roots", "closest_intersection": "hit"}.get(task.function, "")
    if kind == "hit":
        index, t = value
        return "no sphere (None, inf)" if index is None else f"sphere {index} at t = {_num(t)}"
    if isinstance(value, tuple):
        return "(" + ", ".join(_num(v) for v in value) + ")"
    return _num(value)


def _num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.10g}"


__all__ = ["CONTRACT", "CheckReport", "CheckResult", "Checker", "ImageComparison"]
