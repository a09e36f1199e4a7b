"""Relations any number or vector can have to the expected one, whatever the function: the value's own slips.

Negated, scaled by one constant, its components in another order, rounded to
whole numbers, one component negated, scaled to length 1, a ray's O and D
swapped.  Each family takes the table of a function's failing cases (each a
:class:`~cgfs.teaching.material.chapter_helpers.Failure` with its parts) and
gives one sentence per case, or None where it does not hold on every one
(:func:`pointwise` makes such a family of a test of one case).
:mod:`.relations` adds them to each function's own families.
"""

from __future__ import annotations

import itertools
import math

from cgfs.teaching.checking.answers import close


def num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.6g}"


def vec(v) -> str:
    return "(" + ", ".join(num(c) for c in v) + ")"


def same_vec(a, b) -> bool:
    return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))


def pointwise(test):
    """A family that is a test of each case on its own."""

    def family(table, context):
        return [test(f, p) for f, p in table]

    return family


def constant_factor(values):
    """A family for a result scaled by one factor ``k`` on every case (``values(f, p)`` -> (expected, got) lists)."""

    def family(table, context):
        pairs = [values(f, p) for f, p in table]
        first = next(((e, g) for e, g in pairs if any(x != 0 for x in e)), None)
        if first is None:
            return None
        e, g = first
        j = max(range(len(e)), key=lambda i: abs(e[i]))
        k = g[j] / e[j]
        if not math.isfinite(k) or close(k, 1.0) or close(k, 0.0):
            return None
        if not all(same_vec([k * x for x in e], g) for e, g in pairs):
            return None
        return [f"your result is the reference's times {k:.6g}"] * len(pairs)

    return family


def as_list(x) -> list:
    return list(x) if isinstance(x, (tuple, list)) else [x]


def negated(f, p):
    e, g = as_list(f.expected), as_list(f.got)
    if any(x != 0 for x in e) and same_vec([-x for x in e], g):
        return "your result is the reference's negated"
    return None


def permuted(table, context):
    for order in itertools.permutations(range(3)):
        if order == (0, 1, 2):
            continue
        if all(
            not same_vec(f.expected, [f.expected[i] for i in order])
            and same_vec([f.expected[i] for i in order], f.got)
            for f, _ in table
        ):
            names = "xyz"
            shown = ", ".join(names[i] for i in order)
            return [f"your result has the reference's components in another order ({shown})"] * len(table)
    return None


def flat(value) -> list:
    """A result's numbers in order: a ray's O then D, a vector's components, a number alone."""
    if isinstance(value, (tuple, list)) and value and isinstance(value[0], (tuple, list)):
        return [x for part in value for x in part]
    return as_list(value)


def component_names(n: int) -> list[str]:
    return ["x", "y", "z"] if n == 3 else [f"{part}'s {c}" for part in ("O", "D") for c in "xyz"] if n == 6 else [
        f"component {k}" for k in range(n)]  # fmt: skip


def rounded(f, p):
    e, g = flat(f.expected), flat(f.got)
    if not all(math.isfinite(x) for x in e):
        return None
    for rounding, words in ((round, "rounded"), (math.floor, "rounded down"), (math.trunc, "cut")):
        whole = [float(rounding(x)) for x in e]
        if same_vec(whole, g) and not same_vec(whole, e):
            return f"your result is the reference's {vec(e)} {words} to whole numbers"
    return None


def one_negated(table, context):
    """A family: the same one component negated on every case (and not zero there)."""
    n = len(flat(table[0][0].expected))
    for k, name in enumerate(component_names(n)):
        def negated(values, k=k):
            return [-x if i == k else x for i, x in enumerate(values)]

        if all(flat(f.expected)[k] != 0 and same_vec(negated(flat(f.expected)), flat(f.got)) for f, _ in table):
            return [f"your result is the reference's with its {name} negated"] * len(table)
    return None


def normalized(f, p):
    """A vector (or a ray's D, its O right) scaled to length 1."""
    e, g = as_list(f.expected), as_list(f.got)
    if len(e) == 2 and isinstance(e[0], (tuple, list)):  # a ray (O, D)
        if not same_vec(e[0], g[0]):
            return None
        e, g, what = list(e[1]), list(g[1]), "D is the reference's D"
    else:
        what = "your result is the reference's"
    size = math.sqrt(sum(x * x for x in e))
    if size == 0 or close(size, 1.0) or not same_vec([x / size for x in e], g):
        return None
    return f"{what} {vec(e)} scaled to length 1 (its length is {num(size)})"


def swapped(f, p):
    e, g = f.expected, f.got
    if same_vec(e[0], e[1]) or not (same_vec(e[0], g[1]) and same_vec(e[1], g[0])):
        return None
    return "your O and D are the reference's D and O, swapped"
