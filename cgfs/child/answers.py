"""What a function's result becomes as an answer: the one rule for types, on both sides.

:func:`evaluate` runs a task with a set of bound functions and :func:`encode`
turns the result into plain JSON data of the shape the function's result kind
asks for.  The child runs both on the student's functions; the trusted side
runs the same two on the reference and on the catalogue's mistakes, so every
answer has one form.

The rule for numbers and vectors is :mod:`cgfs.child.values`, the same for a
direct call and for an image: any real number (numpy's included) converted
with ``float``, any tuple, list or one-dimensional numpy array of the right
length; anything else (``None``, a bool, a ``Decimal``, NaN) is an
:class:`AnswerError` that names its type.  In a render, every value the
graded function returns on the way is held to the same rule (:func:`checked`),
so an image check cannot accept what a direct check refuses.
"""

from __future__ import annotations

import base64
import functools
from array import array

from .contract import RENDER, Contract
from .values import is_number, is_sequence, items
from .wire import SphereRef, Task


class AnswerError(Exception):
    """A function's answer has the wrong shape or type; the message says how."""


def evaluate(listings, task: Task, contract: Contract):
    """Run ``task`` with the functions of ``listings`` (a :class:`~cgfs.child.binding.Listings`)."""
    if task.kind == "call":
        function = contract.function(task.function)
        given = iter(task.scene.spheres[a.index] if isinstance(a, SphereRef) else a for a in task.args)
        context = {"scene": task.scene, "options": task.options}
        args = [context[p] if p in context else next(given) for p in function.parameters]
        return listings.namespace[task.function](*args)
    if task.kind == "render":
        return listings.namespace[RENDER](task.scene, task.options)
    if task.kind == "trace":
        from .record import record_pixel

        return record_pixel(listings, contract, task.scene, task.options, *task.pixel)
    raise ValueError(f"unknown task kind {task.kind!r}")


def encode(task: Task, result, contract: Contract) -> object:
    """The JSON-ready form of ``result``; :class:`AnswerError` when it has the wrong shape."""
    if task.kind == "render":
        return encode_canvas(result, task.options.width, task.options.height)
    if task.kind == "trace":
        return result
    return encode_result(contract.function(task.function).result, result, task.scene)


def encode_result(kind: str, result, scene) -> object:
    """A graded function's ``result`` of result kind ``kind`` as JSON data."""
    if kind == "number":
        return _number(result, "the result")
    if kind == "vector":
        return _sequence(result, 3, "a vector of 3 numbers")
    if kind == "roots":
        return _sequence(result, 2, "the two roots (t1, t2)")
    if kind == "ray":  # (O, D): a point and a direction
        if not isinstance(result, (tuple, list)) or len(result) != 2:
            raise AnswerError(f"returned {describe(result)}; expected a ray (O, D): two vectors of 3 numbers")
        return [
            _sequence(result[0], 3, "O, a vector of 3 numbers"),
            _sequence(result[1], 3, "D, a vector of 3 numbers"),
        ]
    if kind == "hit":  # (sphere or None, t)
        if not isinstance(result, (tuple, list)) or len(result) != 2:
            raise AnswerError(f"returned {describe(result)}; expected (sphere, t), or (None, inf) for no hit")
        sphere, t = result
        if sphere is None:
            index = None
        else:
            index = next((k for k, s in enumerate(scene.spheres) if s is sphere), "foreign")
            if index == "foreign":
                raise AnswerError(f"returned {describe(sphere)} as the sphere; expected one of scene.spheres or None")
        return [index, _number(t, "t")]
    raise ValueError(f"unknown result kind {kind!r}")


def checked(f, kind: str, scene):
    """``f``, whose every return value must pass :func:`encode_result` (for renders)."""

    size = {"vector": 3, "roots": 2}.get(kind)

    @functools.wraps(f)
    def strict(*args, **kwargs):
        result = f(*args, **kwargs)
        if size is not None and type(result) is tuple and len(result) == size and _plain(result):
            return result  # the common case, without the messages' work
        encode_result(kind, result, scene)
        return result

    return strict


def _plain(values) -> bool:
    for v in values:
        if type(v) is not float or v != v:
            return False
    return True


def encode_canvas(canvas, width: int, height: int) -> str:
    """A float64 canvas of ``height x width x 3`` as base64 of its bytes (row-major)."""
    if isinstance(canvas, FlatCanvas):
        data = canvas.data
        shape = canvas.shape
    else:  # a numpy array, on the trusted side
        shape = tuple(getattr(canvas, "shape", ()))
        if str(getattr(canvas, "dtype", "")) != "float64":
            raise AnswerError(f"render gave a {getattr(canvas, 'dtype', type(canvas).__name__)} canvas")
        data = canvas.tobytes()
    if shape != (height, width, 3):
        raise AnswerError(f"render gave a {shape} canvas; expected ({height}, {width}, 3)")
    return base64.b64encode(bytes(data)).decode("ascii")


class FlatCanvas:
    """A black float64 canvas without numpy: what the child's ``render`` draws on.

    It offers what PutPixel uses, ``shape`` and ``canvas[row, column] = colour``,
    and holds the same bytes a numpy canvas would.
    """

    def __init__(self, width: int, height: int):
        self.shape = (height, width, 3)
        self.data = array("d", bytes(8 * 3 * width * height))

    def __setitem__(self, where, color):
        row, column = where
        height, width, _ = self.shape
        if not (0 <= row < height and 0 <= column < width):
            raise IndexError(where)
        k = 3 * (row * width + column)
        self.data[k : k + 3] = array("d", (float(color[0]), float(color[1]), float(color[2])))


def _number(x, what: str) -> float:
    if not is_number(x):
        raise AnswerError(f"{what} is {describe(x)}; expected a number (a float or an int, numpy's too)")
    x = float(x)
    if x != x:
        raise AnswerError(f"{what} is NaN")
    return x


def _sequence(x, n: int, what: str) -> list:
    found = items(x, n)
    if found is None:
        raise AnswerError(f"returned {describe(x)}; expected {what} (a tuple, a list or a numpy array)")
    return [_number(c, f"component {k}") for k, c in enumerate(found)]


def describe(x) -> str:
    """``a numpy.float32``, ``a tuple of length 2``, ``None``: a value's type, for messages."""
    kind = type(x)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__qualname__}"
    if is_sequence(x):
        return f"a {name} of length {len(x)}"
    return "None" if x is None else f"a {name}"
