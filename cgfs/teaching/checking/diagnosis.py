"""Which catalogued mistakes explain a function's answers: all of them, not one check's.

A diagnosis is a claim about the student's code, so it is made only when it
explains every answer that function gave: every probe case and every image of
every check the run holds, the passing ones included.  :func:`explanations`
tries each catalogued mistake of the function, then every pair, then every
triple (while there are few enough), and stops at the smallest size that
explains everything: a pair is named only when no single mistake does, and
each of its mistakes is then needed.

The evidence is judged by a ``reproduces(mistakes, item)`` callable that the
checker supplies (it holds the trusted answers); the search asks it about the
items most likely to rule a combination out first, so most combinations cost
one or two calls.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

#: Largest number of mistakes named together.
MAX_TOGETHER = 3
#: Combinations of one size tried at most; a larger size is skipped ("where that stays cheap").
MAX_COMBINATIONS = 400


def explanations(
    candidates: Sequence[str],
    evidence: Sequence[object],
    reproduces: Callable[[tuple[str, ...], object], bool],
    *,
    most: int = MAX_TOGETHER,
) -> list[tuple[str, ...]]:
    """The smallest sets of ``candidates`` that reproduce every item of ``evidence``.

    Parameters
    ----------
    candidates : sequence of str
        Catalogued mistakes of one function, in catalogue order.
    evidence : sequence
        What the student's function gave, ordered cheapest and most telling first.
    reproduces : callable
        ``reproduces(mistakes, item)``: whether the reference with ``mistakes``
        made gives ``item``'s answer (False when they cannot be made together).
    most : int
        Largest set tried.

    Returns
    -------
    list of tuple of str
        Every set of the smallest size that explains all of ``evidence``
        (usually one), or an empty list.
    """
    for size in range(1, most + 1):
        if math.comb(len(candidates), size) > MAX_COMBINATIONS:
            break
        found = [
            combo
            for combo in itertools.combinations(candidates, size)
            if all(reproduces(combo, item) for item in evidence)
        ]
        if found:
            return found
    return []


def combinations(candidates: Sequence[str], most: int = MAX_TOGETHER) -> list[tuple[str, ...]]:
    """Every set :func:`explanations` may try, in its order (to make them ahead of time)."""
    out = []
    for size in range(1, most + 1):
        if math.comb(len(candidates), size) > MAX_COMBINATIONS:
            break
        out += itertools.combinations(candidates, size)
    return out


def needed(explanation: tuple[str, ...], items: Sequence[object], reproduces) -> tuple[str, ...]:
    """The mistakes of ``explanation`` without which ``items`` are no longer reproduced (all, if none is)."""
    if len(explanation) == 1:
        return explanation
    kept = tuple(
        m for m in explanation if not all(reproduces(tuple(x for x in explanation if x != m), item) for item in items)
    )
    return kept or explanation


__all__ = ["MAX_COMBINATIONS", "MAX_TOGETHER", "combinations", "explanations", "needed"]
