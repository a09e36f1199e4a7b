"""The trusted answers: the reference's, and each catalogued mistake's, computed in this process once per key.

Every expected value, reference image, scene and mistaken listing a check
needs is computed here, never in a child, and kept for the life of the
:class:`TrustedAnswers` (so a batch computes each once, whichever of its
workers asks first).  Each cache is a :class:`Memo`: a ready value is read
without waiting; a key being computed is waited for by everyone else who
asks for it (a per-key future); and computations run one at a time, because
they share the chapter's namespaces of listings, which a traced pixel
rebinds while it records.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Hashable
from concurrent.futures import Future
from dataclasses import dataclass, replace

import numpy as np

from ...canvas import quantize
from ...interval import Interval
from ...model import CHAPTER_MODULES
from ...rendering import render_canvas
from ...scenefile import load_scene
from ..material.chapter import Chapter
from ..material.chapter_helpers import Knowledge
from ..material.mistakes import made
from ..material.student_file import reference_listings
from .answers import Answer, AnswerError, Task, decode, encode, evaluate, results_match
from .diagnosis import combinations


@dataclass(frozen=True)
class Outcome:
    """A computed answer in comparable form: a value, or the name of the exception raised."""

    ok: bool
    value: object = None
    error: str = ""


class Computing:
    """One computation at a time across the memos that share this, and which thread is in one."""

    def __init__(self):
        self.lock = threading.RLock()
        self.inside = threading.local()


class Memo:
    """Values computed once per key, shared by threads.

    :meth:`get` returns a ready value at once.  The first thread to ask for a
    missing key computes it, under ``computing`` (one computation at a time
    across every memo that shares it); any other thread asking for that key
    meanwhile waits for the same value.  A computation that raises leaves the
    key missing, and its waiters get the exception.  A computation may not
    ask any memo sharing ``computing`` for a missing key (it would wait for a
    thread that waits for the lock it holds): that is refused.
    """

    def __init__(self, computing: Computing):
        self._computing = computing
        self._done: dict = {}
        self._pending: dict[Hashable, Future] = {}
        self._lock = threading.Lock()  # held only to look up or publish a key, never while computing

    def get(self, key: Hashable, compute: Callable[[], object]):
        try:
            return self._done[key]
        except KeyError:
            pass
        with self._lock:
            if key in self._done:
                return self._done[key]
            future = self._pending.get(key)
            mine = future is None
            if mine:
                future = self._pending[key] = Future()
        if not mine:
            return future.result()
        inside = self._computing.inside
        if getattr(inside, "computing", False):
            with self._lock:
                del self._pending[key]
            future.set_exception(RuntimeError("refused: asked while computing"))
            raise RuntimeError(f"a trusted computation asked for another key ({key!r}) while computing")
        try:
            with self._computing.lock:
                inside.computing = True
                try:
                    value = compute()
                finally:
                    inside.computing = False
        except BaseException as exc:
            with self._lock:
                del self._pending[key]
            future.set_exception(exc)
            raise
        with self._lock:
            self._done[key] = value
            del self._pending[key]
        future.set_result(value)
        return value


class TrustedAnswers:
    """A chapter's reference, and its catalogued mistakes, answering tasks in this process."""

    def __init__(self, chapter: Chapter, knowledge: Knowledge):
        self.chapter = chapter
        self.contract = chapter.contract
        self.knowledge = knowledge
        self.reference = reference_listings(self.contract)
        #: whether the chapter's listings are the book's (the fast backend renders them as they do)
        self._book_model = set(self.contract.listings) <= set(CHAPTER_MODULES.values())
        self._computing = Computing()
        self._scenes = Memo(self._computing)
        self._listings = Memo(self._computing)  #: the reference with some mistakes made, by their ids
        self._outcomes = Memo(self._computing)
        self._images = Memo(self._computing)
        self._relation_memo: dict = {}  #: the expected values' parts and variants (relations)

    def scene(self, name: str):
        """The chapter's scene ``name``, read once."""
        return self._scenes.get(name, lambda: load_scene(self.chapter.scenes_dir / f"{name}.toml"))

    def combination(self, mistakes: tuple[str, ...]):
        """The reference's listings with ``mistakes`` made together, or None where they cannot be."""
        return self._listings.get("+".join(mistakes), lambda: made([self.chapter.mistake(m) for m in mistakes]))

    def outcome(self, who: str, listings, task: Task) -> Outcome:
        """``task`` answered by ``listings`` (the reference's, or those of the mistakes ``who``)."""
        key = (who, task.id, task.options.interval)
        return self._outcomes.get(key, lambda: evaluated(listings, task, self.contract.contract))

    def reference_outcomes(self, task: Task) -> list[Outcome]:
        """The reference's answer under the task's interval convention, then under the other one."""
        return [self.outcome("reference", self.reference, t) for t in both_conventions(task)]

    def reference_images(self, task: Task) -> list[np.ndarray]:
        """The reference's image of a render task, under each convention (quantized)."""
        return [self._images.get(("reference", t.id, t.options), lambda t=t: self._reference_image(t))
                for t in both_conventions(task)]  # fmt: skip

    def _reference_image(self, task: Task) -> np.ndarray:
        if self._book_model:  # the fast backend renders the book's models bit for bit, faster
            return quantize(render_canvas(task.scene, task.options, "fast"))
        return quantize(self.reference.render(task.scene, task.options))  # a chapter's own listings are the reference

    def image_outcome(self, who: str, listings, task: Task) -> Outcome:
        """The image ``listings`` (some mistakes made) render for a task, or the error they raise."""

        def render() -> Outcome:
            try:
                return Outcome(True, quantize(listings.render(task.scene, task.options)))
            except RecursionError:
                return Outcome(False, error="RecursionError")
            except Exception as exc:
                return Outcome(False, error=exc.__class__.__name__)

        return self._images.get((who, task.id, task.options), render)

    def relation(self, function: str, failures: list):
        """An exact relation between ``function``'s wrong answers and the expected values' parts, or None."""
        with self._computing.lock:  # the memo is shared, and the relations run the reference's functions
            return self.knowledge.relation(function, failures, self._relation_memo)

    def prepare(self, tasks: list[Task], stopped: Callable[[], bool]) -> None:
        """Compute the answers ``tasks`` will be judged against, ahead: the reference's, each mistake's alone,
        and the combinations a wrong function's diagnosis may try.  Stops early once ``stopped()``."""
        for task in tasks:
            if stopped():
                return
            if task.kind == "render":
                self.reference_images(task)
        for task in tasks:
            if stopped():
                return
            if task.kind != "call":
                continue
            self.reference_outcomes(task)
            for mistake in self.chapter.mistakes_of(task.function):
                listings = self.combination((mistake.id,))
                if listings is not None:
                    self.outcome(mistake.id, listings, task)
        for function in dict.fromkeys(t.target for t in tasks if t.target is not None):
            candidates = [m.id for m in self.chapter.mistakes_of(function)]
            for combo in combinations(candidates):
                if stopped():
                    return
                self.combination(combo)


def evaluated(listings, task: Task, contract) -> Outcome:
    """``task`` run with trusted ``listings`` in this process, as the child would answer it."""
    try:
        return Outcome(True, decode(task, encode(task, evaluate(listings, task, contract), contract), contract))
    except AnswerError as exc:
        return Outcome(False, error=f"AnswerError: {exc}")
    except RecursionError:
        return Outcome(False, error="RecursionError")
    except Exception as exc:
        return Outcome(False, error=exc.__class__.__name__)


def both_conventions(task: Task) -> list[Task]:
    """``task``, then the same task under the other interval convention."""
    other = Interval.OPEN if task.options.interval is Interval.CLOSED else Interval.CLOSED
    return [task, replace(task, options=replace(task.options, interval=other))]


def as_outcome(answer: Answer) -> Outcome:
    """A child's answer in the form trusted outcomes take (an error by its exception's name)."""
    if answer.ok:
        return Outcome(True, answer.value)
    return Outcome(False, error=answer.error.split(" ", 1)[0].rstrip(":") if answer.status == "error" else "")


def same(task: Task, a: Outcome, b: Outcome, kinds: dict) -> bool:
    """Whether two outcomes of ``task`` agree: equal results within rounding, or the same exception."""
    if a.ok and b.ok:
        return results_match(kinds[task.function], b.value, a.value)
    return not a.ok and not b.ok and bool(a.error) and a.error == b.error
