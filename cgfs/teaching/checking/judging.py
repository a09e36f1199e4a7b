"""Each check's verdict: its points, and a message and hint a student can act on.

A check is judged from its own answers and its function's diagnosis
(:mod:`.evidence`): a grader's failure gives no verdict and no points; a
function the submission does not define is "not implemented"; a wrong answer
is shown beside the expected one for the smallest failing case, with the
mistake named where the diagnosis names one, the exact relation where one
holds, or else a pointer to where the function goes wrong.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

from ...safetext import visible
from ..material.chapter import Chapter, CheckSpec
from ..material.chapter_helpers import Knowledge
from ..material.student_file import signature_text
from .answers import Answer, Task
from .diagnosis import needed
from .evidence import Diagnosis, Diagnostician, Evidence
from .plan import check_key, probe_tasks
from .results import CheckResult, compare_images
from .runner import RunResult
from .trusted import Outcome, TrustedAnswers

#: Most characters of what a submission printed shown under one check.
OUTPUT_LIMIT = 4000
#: A check's message when the file does not load (the load error itself is the report's, said once).
NOT_LOADED = "not run: the file does not load"


class Judge:
    """Turns a check's answers and its function's diagnosis into a :class:`~.results.CheckResult`."""

    def __init__(self, chapter: Chapter, knowledge: Knowledge, trusted: TrustedAnswers, diagnostician: Diagnostician):
        self.chapter = chapter
        self.contract = chapter.contract
        self.knowledge = knowledge
        self.trusted = trusted
        self.diagnostician = diagnostician

    def check(self, spec: CheckSpec, run: RunResult, by_id: dict, diagnosis: Diagnosis | None) -> CheckResult:
        """The result of one check of a run, with a note where the function's text reaches for cgfs's own."""
        return with_reuse_note(self._check(spec, run, by_id, diagnosis), run)

    def _check(self, spec: CheckSpec, run: RunResult, by_id: dict, diagnosis: Diagnosis | None) -> CheckResult:
        key = check_key(spec)
        own = [run.answers[t.id] for t in (probe_tasks(spec, by_id) if spec.image is None else [by_id[key]])]
        base = dict(
            name=spec.name,
            title=spec.title,
            function=spec.function,
            listing=spec.listing,
            exercise=spec.exercise,
            max_points=spec.points,
            visibility=spec.visibility,
            output=printed(own),
        )
        lost = next((a for a in own if a.status == "grader-error"), None)
        if lost is not None:  # the grader's failure: no verdict on the student's code, and no points counted
            return CheckResult(passed=False, message=lost.error, hint="", points=0.0, **base)
        if not run.defined and run.load_error:  # nothing of the file ran: said once, above the checks
            return CheckResult(passed=False, message=NOT_LOADED, hint="", hint_kind="", points=0.0, **base)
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
            return self._image(spec, evidence[0], own[0], diagnosis, base)
        return self._probe(spec, evidence, own, diagnosis, base)

    def _probe(
        self, spec: CheckSpec, evidence: list[Evidence], answers: list[Answer], diagnosis: Diagnosis, base: dict
    ) -> CheckResult:
        failing = [e for e in evidence if not e.passed]
        if not failing:
            return CheckResult(
                passed=True, message=f"right on {cases(len(evidence))}", hint="", points=spec.points, **base
            )
        item = min(failing, key=lambda e: e.size)
        case = self.chapter.probes.cases(spec.function, spec.probe)[item.case]
        answer = answers[evidence.index(item)]
        expected = self.trusted.reference_outcomes(item.task)[0]
        if answer.status == "timeout":
            message = f"for {case.where}: {answer.error}"
        elif item.student.ok:
            got = self.show(item.task, item.student)
            message = f"for {case.where}: expected {self.show(item.task, expected)}, got {got}"
        else:
            message = f"for {case.where}: {error_words(answer)}; expected {self.show(item.task, expected)}"
        named, relation = (), ""
        if diagnosis.named:
            if len(diagnosis.explanations) == 1:
                named = needed(diagnosis.named, failing, self.diagnostician.reproduces)
            named = named or diagnosis.named
            if len(diagnosis.named) > 1:
                titles = "; ".join(inline(self.chapter.mistake(m).title) for m in diagnosis.named)
                message += (
                    f". Every answer of your {spec.function} equals the reference's with these "
                    f"{len(diagnosis.named)} mistakes made together: {titles}"
                )
            hint = self.hint(named)
            message += self.alternatives(diagnosis)
        else:
            sentence = diagnosis.sentences.get(item.task.id)
            if sentence:
                message += f"; {sentence}"
                relation = diagnosis.relation.name
            message += self.alternatives(diagnosis)
            hint = self.pointer(spec, diagnosis, item)
            simplest = diagnosis.simplest
            if not sentence and diagnosis.image_failure is not None and simplest is not None and simplest.spec is spec:
                where, command = diagnosis.image_failure
                message += f". Your {spec.function} also changes {where}; step through it: {command}"
        return CheckResult(
            passed=False,
            message=message,
            hint=hint,
            hint_kind="hint" if named else "pointer",
            points=0.0,
            mistakes=named,
            relation=relation,
            where=case.where,
            **base,
        )

    def _image(self, spec: CheckSpec, item: Evidence, answer: Answer, diagnosis: Diagnosis, base: dict) -> CheckResult:
        limit = spec.image.max_differing
        if not answer.ok:
            return CheckResult(
                passed=False,
                points=0.0,
                hint=self.hint(diagnosis.named) if diagnosis.named else self.pointer(spec, diagnosis, item),
                hint_kind="hint" if diagnosis.named else "pointer",
                mistakes=diagnosis.named,
                message=f"rendering {spec.image.scene} with it: {error_words(answer)}",
                **base,
            )
        comparison = compare_images(item.student.value, self.trusted.reference_images(item.task), spec.image.scene)
        if item.passed:
            return CheckResult(
                passed=True,
                points=spec.points,
                hint="",
                image=comparison,
                message=f"{spec.image.scene}: {comparison.share:.2%} of the pixels differ (at most {limit:.1%} may)",
                **base,
            )
        where, command = self.diagnostician.image_pointer(item, diagnosis.file)
        message = (
            f"{comparison.share:.1%} of the pixels of {spec.image.scene} differ from the reference "
            f"(at most {limit:.1%} may); the first is {where}"
        )
        if diagnosis.named:
            titles = "; ".join(inline(self.chapter.mistake(m).title) for m in diagnosis.named)
            these = "this mistake" if len(diagnosis.named) == 1 else "these mistakes"
            message += f". Your image equals the reference's with {these}: {titles}"
            hint = self.hint(diagnosis.named)
        else:
            hint = self.pointer(spec, diagnosis, item)
        message += f". Step through that pixel: {command}"
        return CheckResult(
            passed=False,
            points=0.0,
            hint=hint,
            hint_kind="hint" if diagnosis.named else "pointer",
            image=comparison,
            mistakes=diagnosis.named,
            where=where,
            message=message,
            **base,
        )

    def hint(self, named: tuple[str, ...]) -> str:
        """The catalogue's hints of the mistakes ``named``."""
        return " ".join(self.chapter.mistake(m).hint for m in named)

    def alternatives(self, diagnosis: Diagnosis) -> str:
        """Words for explanations the checks cannot tell apart (only what they all hold is named)."""
        if len(diagnosis.explanations) < 2:
            return ""
        ways = "; ".join(
            " with ".join(inline(self.chapter.mistake(m).title) for m in combo) for combo in diagnosis.explanations
        )
        return f". Your answers equal the reference's with any one of these, which the checks cannot tell apart: {ways}"

    def pointer(self, spec: CheckSpec, diagnosis: Diagnosis, item: Evidence) -> str:
        """What this check looks at, and where the function goes wrong in a smaller case if elsewhere."""
        words = f"What this checks: {spec.description}" if spec.description else ""
        simplest = diagnosis.simplest
        if simplest is not None and simplest.spec is not spec and simplest.size < item.size:
            words += (
                f" Your {spec.function} already goes wrong in a smaller case, in the check "
                f"'{simplest.spec.title}': start there."
            )
        return words.strip()

    def show(self, task: Task, outcome: Outcome) -> str:
        """An answer in words: a hit as its sphere and t, a ray as O and D, a value with what it means."""
        if not outcome.ok:
            return f"an error ({outcome.error})"
        value = outcome.value
        kind = self.contract.kinds[task.function]
        if kind == "hit":
            index, t = value
            return "no sphere (None, inf)" if index is None else f"sphere {index} at t = {num(t)}"
        if kind == "ray":
            return "O = (" + ", ".join(map(num, value[0])) + "), D = (" + ", ".join(map(num, value[1])) + ")"
        shown = "(" + ", ".join(num(v) for v in value) + ")" if isinstance(value, tuple) else num(value)
        words = self.knowledge.describe_value(task.function, value)
        return f"{shown} {words}" if words else shown


def with_reuse_note(result: CheckResult, run: RunResult) -> CheckResult:
    """``result`` with a friendly note where the function's text reaches for cgfs's implementation.

    Only a word: the child held no implementation of the function but the student's.
    """
    note = run.reuse.get(result.function)
    if not note:
        return result
    note = f"{result.function} {note}; it was graded on what your own code computed"
    return replace(result, reuse=note, hint=f"Note: {note}. {result.hint}".strip())


def printed(answers: list[Answer]) -> str:
    """What the submission printed during ``answers``' tasks, joined, bounded and made visible."""
    return visible("".join(a.output for a in answers), OUTPUT_LIMIT)


def inline(title: str) -> str:
    """A title inside a sentence: ``The mix weights are swapped`` -> ``the mix ...``; ``D is ...`` stays."""
    first = title.split(" ", 1)[0]
    return title[0].lower() + title[1:] if len(first) > 1 and first[1:].islower() else title


def cases(n: int) -> str:
    return "the 1 case" if n == 1 else f"all {n} cases"


def error_words(answer: Answer) -> str:
    """A child's error in a sentence: "it raises NotImplementedError", "it raised ValueError: ..."."""
    if answer.status == "not-implemented":
        return "it raises NotImplementedError"
    if answer.status == "error" and re.match(r"[A-Z]\w*(Error|Exception|Exit|Interrupt)\b", answer.error):
        return f"it raised {answer.error}"
    return answer.error


def num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.10g}"
