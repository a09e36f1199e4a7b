"""The evidence a function's answers give, and the diagnosis made from all of it at once.

A function's evidence is every answer it gave, on every probe case and
image of its checks, each marked right or wrong against the reference's
(under either interval convention).  The diagnosis names a catalogued
mistake only where the reference with it made (or with two or three of the
function's mistakes made together) gives every one of those answers
(:mod:`.diagnosis`); otherwise it looks for an exact relation between the
wrong answers and the expected values' parts, and it points at the first
pixel of a failing image with the ``cgfs trace`` command that steps through it.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field

from ...canvas import quantize
from ...options import resolve_options
from ...safetext import visible
from ..material.chapter import Chapter, CheckSpec
from ..material.chapter_helpers import Failure, Relation
from .answers import Answer, Task
from .diagnosis import explanations
from .plan import IMAGE, check_key, cost, probe_tasks, size
from .results import compare_images, share
from .runner import RunResult
from .trusted import Outcome, TrustedAnswers, as_outcome, both_conventions, same


@dataclass(frozen=True)
class Evidence:
    """One answer the student's function gave: a probe case or an image, right or wrong."""

    spec: CheckSpec
    task: Task
    student: Outcome  #: for an image, the quantized image
    passed: bool
    case: int = 0  #: the probe case's number within its check
    size: int = 0  #: spheres and lights of the case's scene: "smallest" means fewest
    cost: int = 0  #: a guess at the work one call takes (size times the recursion it may go through)
    ran: bool = True  #: False: the task never ran, so it says nothing of the function


@dataclass
class Diagnosis:
    """What the checker makes of one function's answers."""

    function: str
    evidence: list[Evidence]
    explanations: list[tuple[str, ...]] = field(default_factory=list)
    named: tuple[str, ...] = ()  #: the mistakes every explanation holds
    file: str = ""  #: the submission's file as the student names it (for ``cgfs trace``)
    relation: Relation | None = None
    sentences: dict = field(default_factory=dict)  #: task id -> the relation's words for that failing case
    image_failure: tuple | None = None  #: (where, trace command) of the first failing image

    @property
    def failing(self) -> list[Evidence]:
        return [e for e in self.evidence if not e.passed]

    @property
    def simplest(self) -> Evidence | None:
        """The smallest failing probe case that ran: fewest spheres and lights, then the first."""
        probes = [e for e in self.failing if e.task.kind == "call" and e.ran]
        return min(probes, key=lambda e: e.size) if probes else None


class Diagnostician:
    """Reads a function's answers against the trusted ones, and says which mistakes explain them."""

    def __init__(self, chapter: Chapter, trusted: TrustedAnswers):
        self.chapter = chapter
        self.contract = chapter.contract
        self.trusted = trusted

    def diagnose(self, function: str, specs: list[CheckSpec], run: RunResult, by_id: dict, file: str) -> Diagnosis:
        """Every answer of ``function``, and what explains the wrong ones (:mod:`.diagnosis`)."""
        evidence = []
        for spec in specs:
            if spec.image is not None:
                evidence.append(self.image_evidence(spec, by_id[check_key(spec)], run.answers[check_key(spec)]))
                continue
            cases = self.chapter.probes.cases(spec.function, spec.probe)
            for k, task in enumerate(probe_tasks(spec, by_id)):
                answer = run.answers[task.id]
                outcome = as_outcome(answer)
                passed = any(
                    same(task, outcome, right, self.contract.kinds) for right in self.trusted.reference_outcomes(task)
                )
                weight = size(cases[k].scene), cost(task, self.contract)
                evidence.append(Evidence(spec, task, outcome, passed, k, *weight, ran=answer.ran))
        diagnosis = Diagnosis(function, evidence, file=file)
        if not diagnosis.failing:
            return diagnosis
        first_image = next((e for e in diagnosis.failing if e.task.kind == "render" and e.student.ok), None)
        if first_image is not None:
            diagnosis.image_failure = self.image_pointer(first_image, file)
        # The telling and cheap answers first: failing probes, small scenes, then the rest, images last.
        ordered = sorted(evidence, key=lambda e: (e.task.kind == "render", e.passed, e.cost))
        candidates = [m.id for m in self.chapter.mistakes_of(function)]
        diagnosis.explanations = explanations(candidates, ordered, self.reproduces)
        if diagnosis.explanations:
            common = set.intersection(*(set(e) for e in diagnosis.explanations))
            diagnosis.named = tuple(m for m in candidates if m in common)
        if not diagnosis.named:
            failures = [
                Failure(e.task, self.trusted.reference_outcomes(e.task)[0].value, e.student.value)
                for e in diagnosis.failing
                if e.task.kind == "call" and e.student.ok and self.trusted.reference_outcomes(e.task)[0].ok
            ]
            if failures and len(failures) == len([e for e in diagnosis.failing if e.task.kind == "call"]):
                diagnosis.relation = self.trusted.relation(function, failures)
                if diagnosis.relation is not None:
                    diagnosis.sentences = {f.task.id: s for f, s in zip(failures, diagnosis.relation.sentences)}
        return diagnosis

    def image_evidence(self, spec: CheckSpec, task: Task, answer: Answer) -> Evidence:
        """An image check's answer: right where few enough pixels differ from the reference's."""
        if not answer.ok:
            return Evidence(spec, task, as_outcome(answer), False, size=IMAGE, cost=IMAGE)
        yours = quantize(answer.value)
        differ = min(share(yours, r) for r in self.trusted.reference_images(task))
        passed = differ <= spec.image.max_differing
        return Evidence(spec, task, Outcome(True, yours), passed, size=IMAGE, cost=IMAGE)

    def image_pointer(self, item: Evidence, file: str) -> tuple[str, str]:
        """Where a failing image first differs, and the ``cgfs trace`` command that steps through it."""
        comparison = compare_images(item.student.value, self.trusted.reference_images(item.task), item.spec.image.scene)
        column, row = comparison.first
        options = item.task.options
        where = f"pixel ({column}, {row}) of {item.spec.image.scene} at {options.width}x{options.height}"
        # the flags that change what the scene file gives cgfs trace, and no others
        given = resolve_options(item.task.scene, width=options.width, height=options.height)
        flags = [f"--size {options.width}x{options.height}"]
        # a chapter's own flags only: one whose listings have no recursion (chapters 2 and 3) takes no depth
        reflects = any("recursion_depth" in f.parameters for f in self.contract.contract.functions)
        if reflects and options.recursion_depth != given.recursion_depth:
            flags.append(f"--recursion-depth {options.recursion_depth}")
        if options.shadows and options.shadow_epsilon != given.shadow_epsilon:
            flags.append(f"--shadow-epsilon {options.shadow_epsilon:g}")
        if reflects and options.reflection_epsilon != given.reflection_epsilon:
            flags.append(f"--reflection-epsilon {options.reflection_epsilon:g}")
        if options.interval is not given.interval:
            flags.append(f"--interval {options.interval.value}")
        command = (
            f"cgfs trace {item.spec.image.scene} --pixel {column},{row} {' '.join(flags)} "
            f"--submission {shlex.quote(visible(file, newlines=False))}"
        )
        return where, command

    def reproduces(self, mistakes: tuple[str, ...], item: Evidence) -> bool:
        """Whether the reference with ``mistakes`` made gives the student's answer ``item``."""
        key = "+".join(mistakes)
        listings = self.trusted.combination(mistakes)
        if listings is None:
            return False
        if item.task.kind == "render":
            limit = item.spec.image.max_differing
            for t in both_conventions(item.task):
                theirs = self.trusted.image_outcome(key, listings, t)
                if item.student.ok and theirs.ok and share(theirs.value, item.student.value) <= limit:
                    return True
                if not item.student.ok and not theirs.ok and item.student.error == theirs.error != "":
                    return True
            return False
        for t in both_conventions(item.task):
            theirs = self.trusted.outcome(key, listings, t)
            if same(t, item.student, theirs, self.contract.kinds):
                return True
            if theirs.error == "RecursionError":  # an endless recursion ends no other way under the other convention
                return False
        return False
