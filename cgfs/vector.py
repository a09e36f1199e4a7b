"""Three-component vectors as plain tuples, for the listing backend.

The chapter's pseudocode writes vector arithmetic with operators.  Python
tuples have no such operators, so each operation is one small function.  The
order of the floating-point operations inside each function is part of the
contract: the fast backend performs exactly the same operations, in the same
order, so that both produce the same bits.
"""

import math

Vec3 = tuple[float, float, float]


def add(a: Vec3, b: Vec3) -> Vec3:
    """``a + b``."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def subtract(a: Vec3, b: Vec3) -> Vec3:
    """``a - b``."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(k: float, v: Vec3) -> Vec3:
    """``k * v`` for a scalar ``k``."""
    return (k * v[0], k * v[1], k * v[2])


def dot(a: Vec3, b: Vec3) -> float:
    """``<a, b>``, summed left to right."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def length(v: Vec3) -> float:
    """``|v| = sqrt(<v, v>)``."""
    return math.sqrt(dot(v, v))
