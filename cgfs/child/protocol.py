"""The messages of the reply pipe: one JSON object a line, each with a ``type``.

Child to grader, in this order:

``{"type": "loaded", "defined": [...], "problems": {name: text}, "output": text}``
    the file ran; which contract functions it defines, and those it defines
    unusably.  Or, instead, ``{"type": "load-failed", "message": text, "reason": reason, "output": text}``.
``{"type": "answer", "id": task id, "value": data, "output": text}``
    a task's result, as :func:`cgfs.child.answers.encode` writes it.
``{"type": "failed", "id": task id, "reason": reason, "message": text, "output": text}``
    a task that gave no result; ``reason`` is one of :data:`REASONS`.

The grader believes none of it beyond "these are my function's values": a
reason or a message is shown, never scored, and a run's status (timeout,
memory, crash) is what the grader observed itself.  One message per task id:
a second one, or an id that was not asked for, voids every answer of that
child (:func:`read_replies`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

#: Why a task gave no result, as the child says it (shown, not believed).
REASONS = ("exception", "not-implemented", "bad-result", "timeout", "skipped")
#: Longest message or output kept from one reply message.
MAX_TEXT = 4096


def message(kind: str, **fields) -> str:
    """One reply line (child side)."""
    return json.dumps({"type": kind, **fields}) + "\n"  # inf is Infinity; NaN never gets here (answers)


@dataclass
class Replies:
    """What one child's reply pipe said, read strictly (grader side)."""

    loaded: dict | None = None  #: the "loaded" message, or None
    load_failed: str | None = None  #: the "load-failed" message's text
    load_reason: str = ""  #: the reason it gave (one of REASONS, else ""): shown, and checked against the clock
    load_arrived: object = None  #: when the "loaded" or "load-failed" message arrived
    load_output: str = ""
    answers: dict = field(default_factory=dict)  #: task id -> (message dict, arrival time)
    broken: str | None = None  #: why the child's replies are void, if they are


def read_replies(lines: list[tuple[bytes, object]], asked: set[str]) -> Replies:
    """Parse ``(line, arrival)`` pairs; any breach of the protocol sets ``broken``.

    An arrival is kept as it is given, with the message it came with (the
    grader gives the wall clock and the job's CPU time then).
    """
    replies = Replies()
    for line, arrived in lines:
        if not line.strip():
            continue
        try:
            obj = json.loads(line, parse_constant=_constant)
        except (ValueError, RecursionError):
            replies.broken = "a reply line is not JSON"
            break
        kind = obj.get("type") if isinstance(obj, dict) else None
        if kind in ("loaded", "load-failed"):
            if replies.loaded is not None or replies.load_failed is not None or replies.answers:
                replies.broken = "the child said twice whether the file loaded"
                break
            if kind == "loaded":
                replies.loaded = obj
            else:
                replies.load_failed = _text(obj.get("message")) or "the file does not load"
                replies.load_reason = obj.get("reason") if obj.get("reason") in REASONS else ""
            replies.load_arrived = arrived
            replies.load_output = _text(obj.get("output"))
            continue
        if kind not in ("answer", "failed") or not isinstance(obj.get("id"), str):
            replies.broken = f"a reply of unknown type {str(kind)[:40]!r}"
            break
        task_id = obj["id"]
        if replies.loaded is None:
            replies.broken = "an answer before the file was reported loaded"
            break
        if task_id not in asked:
            replies.broken = f"an answer for a task that was not asked for ({task_id[:60]!r})"
            break
        if task_id in replies.answers:
            replies.broken = f"a second answer for task {task_id[:60]!r}"
            break
        replies.answers[task_id] = (obj, arrived)
    if replies.broken:
        replies.answers = {}
    return replies


def _text(value) -> str:
    return value[:MAX_TEXT] if isinstance(value, str) else ""


class NotANumber:
    """What a NaN in a reply becomes: no answer shape accepts it."""


def _constant(name: str):
    if name == "Infinity":
        return math.inf
    if name == "-Infinity":
        return -math.inf
    return NotANumber()
