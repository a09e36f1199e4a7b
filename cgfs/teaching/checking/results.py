"""What a check says: each check's result, a submission's report, and an image beside the reference's."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .runner import GRADER_ERROR


@dataclass(frozen=True)
class ImageComparison:
    """A student's image beside the reference's (8-bit, ``(H, W, 3)`` each)."""

    yours: np.ndarray = field(repr=False)
    reference: np.ndarray = field(repr=False)
    share: float  #: share of pixels that differ by more than one level
    first: tuple[int, int] | None  #: ``(column, row)`` of the first differing pixel
    scene: str = ""

    def difference(self) -> np.ndarray:
        """The difference map: differing pixels red on the reference's image darkened to grey."""
        mask = differing(self.yours, self.reference)
        grey = (0.3 * self.reference.mean(axis=2, keepdims=True)).astype(np.uint8).repeat(3, axis=2)
        grey[mask] = (255, 40, 40)
        return grey

    def side_by_side(self, scale: int = 3) -> np.ndarray:
        """yours | reference | difference (differing pixels red on grey), enlarged ``scale`` times."""
        gap = np.full((self.yours.shape[0], 2, 3), 255, dtype=np.uint8)
        strip = np.concatenate([self.yours, gap, self.reference, gap, self.difference()], axis=1)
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
    hint_kind: str = "hint"  #: "hint" (a mistake's hint, what to write) or "pointer" (what the check looks at)

    @property
    def hint_label(self) -> str:
        """How a page introduces ``hint``: "hint: " for a hint, nothing for words on what the check looks at."""
        return "hint: " if self.hint_kind == "hint" else ""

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
            "hint_kind": self.hint_kind,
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
    #: the file's own versions of earlier chapters' functions, checked on their chapters' checks (no points)
    own_helpers: list = field(default_factory=list)
    #: function -> what stopped some of its tasks (timeout, memory, crash), where something did
    troubles: dict = field(default_factory=dict)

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
            "loaded": self.loaded,
            "load_error": self.load_error,  #: why no check could run, said once (each check says "not run")
            "own_helpers": [h.as_dict() for h in self.own_helpers],
            "troubles": dict(self.troubles),
            "checks": [r.as_dict() for r in self.results],
        }

    def _repr_html_(self) -> str:
        from .report_views import report_html

        return report_html(self)



def differing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The pixels of two 8-bit images that differ by more than one level in some channel."""
    return (np.abs(a.astype(np.int16) - b.astype(np.int16)) > 1).any(axis=2)


def share(a: np.ndarray, b: np.ndarray) -> float:
    """The share of the pixels of two 8-bit images that differ (:func:`differing`)."""
    return float(differing(a, b).mean())


def compare_images(yours: np.ndarray, references: list[np.ndarray], scene: str) -> ImageComparison:
    """``yours`` beside the nearest of ``references`` (one per interval convention)."""
    reference = min(references, key=lambda r: share(yours, r))
    mask = differing(yours, reference)
    rows, columns = np.nonzero(mask)
    first = (int(columns[0]), int(rows[0])) if len(rows) else None
    return ImageComparison(yours, reference, float(mask.mean()), first, scene)
