"""The one rule for what a graded function may return as a number or a vector, written once for both sides.

A **number** is any real number: an ``int`` or a ``float``, numpy's too
(``numpy.float64``, ``numpy.float32``, ``numpy.int64``), a ``Fraction``; it
is converted with ``float``.  A bool (Python's or numpy's), ``None``, a
complex number, a ``Decimal`` or a string is not a number, and NaN is not an
answer.

A **vector** (a point, a direction, a colour; the two roots are a pair) is a
sequence of exactly its length whose items are numbers: a tuple, a list, or
a one-dimensional numpy array of that length.

The child encodes every result by this rule (:mod:`cgfs.child.answers`), the
step-through records values by it (:mod:`cgfs.child.record`), and the
trusted side compares what comes back as plain floats; docs/teaching.md ("The
contract") states it for students.
"""

from __future__ import annotations

import numbers


def is_number(x) -> bool:
    """Whether ``x`` is a number by the rule: a real number that is not a bool."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def items(x, length: int) -> list | None:
    """The ``length`` items of ``x`` where it is a sequence the rule takes (tuple, list, 1-d numpy array), else None.

    numpy is never imported here: an array is known by its type's module and
    name, and read with ``tolist`` (which gives Python numbers).
    """
    if isinstance(x, (tuple, list)):
        return list(x) if len(x) == length else None
    kind = type(x)
    if kind.__module__ == "numpy" and kind.__name__ == "ndarray" and getattr(x, "shape", None) == (length,):
        return x.tolist()
    return None


def is_sequence(x) -> bool:
    """Whether ``x`` is a sequence the rule takes, of any length (for messages and the step-through)."""
    if isinstance(x, (tuple, list)):
        return True
    kind = type(x)
    return kind.__module__ == "numpy" and kind.__name__ == "ndarray" and len(getattr(x, "shape", ())) == 1
