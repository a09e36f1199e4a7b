"""What a set of exercises asks a submission's child to compute: the tasks, their ids, their cost.

Each check of a manifest becomes tasks (:class:`~cgfs.teaching.checking.answers.Task`): a probe check one
call per case of its probe, an image check one render of its scene; the
chapter's whole-pipeline image is one more render.  A task's id names its
check (``exercise/function/check``, and ``#k`` for a probe's case ``k``), so
answers are matched to checks by id alone.
"""

from __future__ import annotations

from ...options import resolve_options
from ..material.chapter import Chapter, CheckSpec, Exercise
from ..material.contract import ImageSetup
from ..material.probes import PROBE_OPTIONS
from ..material.student_file import contract_parameters
from .answers import Task
from .trusted import TrustedAnswers

#: The size and cost of an image: more than any probe case's.
IMAGE = 1 << 30


class Plan:
    """The tasks of a chapter's checks, with the chapter's scenes read once (:class:`TrustedAnswers`)."""

    def __init__(self, chapter: Chapter, trusted: TrustedAnswers):
        self.chapter = chapter
        self.contract = chapter.contract
        self.trusted = trusted

    def tasks(self, exercises: list[Exercise], integrated: bool = True) -> list[Task]:
        """Every task the child must run for ``exercises`` (plus the whole-pipeline image)."""
        tasks = []
        for spec in checks_of(exercises):
            tasks += self.spec_tasks(spec)
        if integrated and self.contract.integrated is not None:
            tasks.append(self.integrated_task())
        return tasks

    def spec_tasks(self, spec: CheckSpec) -> list[Task]:
        """One check's tasks: a render for an image check, a call per case for a probe check."""
        key = check_key(spec)
        if spec.image is not None:
            scene, options = self.image_setup(spec.image)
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

    def integrated_task(self) -> Task:
        """The whole-pipeline image the report shows beside the checks (it scores nothing)."""
        scene, options = self.image_setup(self.contract.integrated)
        return Task("integrated", "render", scene, options, target=None)

    def image_setup(self, image: ImageSetup):
        """The scene and options of an image check: the scene file's own defaults, then the manifest's."""
        scene = self.trusted.scene(image.scene)
        options = resolve_options(
            scene,
            width=image.size,
            height=image.size,
            recursion_depth=image.recursion_depth,
            shadow_epsilon=image.shadow_epsilon,
            reflection_epsilon=image.reflection_epsilon,
        )
        return scene, options


def check_key(spec: CheckSpec) -> str:
    """The id of a check's task (an image check), or the prefix of its tasks' ids (a probe check)."""
    return f"{spec.exercise}/{spec.function}/{spec.name}"


def probe_tasks(spec: CheckSpec, by_id: dict) -> list[Task]:
    """The call tasks of a probe check, in case order (none for an image check)."""
    return [t for t in by_id.values() if t.id.startswith(check_key(spec) + "#")]


def checks_of(exercises: list[Exercise]) -> list[CheckSpec]:
    """Every check of ``exercises``, in manifest order."""
    return [spec for e in exercises for spec in e.checks]


def size(scene) -> int:
    """Spheres and lights: "the smallest case" is the one with fewest."""
    return len(scene.spheres) + len(scene.lights)


def cost(task: Task, chapter) -> int:
    """Spheres and lights, times one plus the recursion depth the call is given (if its function takes one)."""
    parameters = contract_parameters(task.function, chapter)
    depth = task.args[parameters.index("recursion_depth")] if "recursion_depth" in parameters else 0
    return size(task.scene) * (1 + max(0, int(depth)))
