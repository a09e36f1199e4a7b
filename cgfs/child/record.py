"""The step-through's recording: every recorded listing call behind one pixel, as a tree.

:func:`record_pixel` wraps the recorded functions of a
:class:`~cgfs.child.binding.Listings` with a recorder and traces the pixel's
primary ray with the listings' own main-loop body (``pixel_color``), so the colour it ends with is
the one ``cgfs render`` writes there.  Each node holds the function, its
arguments by the contract's names (``scene`` and ``options`` left out: they
never change), its result and the calls it made.  Nodes are plain JSON
values, so a child process can record a submission's tree and the trusted
side can read it back (:func:`cgfs.teaching.checking.answers.validate_tree`).
"""

from __future__ import annotations

from ..pixels import canvas_point
from ..scene import Sphere
from .contract import CONTEXT, PIXEL, Contract
from .values import is_number, is_sequence, items

#: Most nodes kept in one tree; a runaway recursion is cut there.
MAX_NODES = 20_000
#: Most calls kept one inside another (the book's deepest tree, recursion depth 10, is about 35 deep); the
#: calls below are run and not kept, so that every reader of a tree may walk it by recursion.
MAX_DEPTH = 64


def record_pixel(listings, contract: Contract, scene, options, column: int, row: int) -> dict:
    """Trace pixel ``(column, row)`` (0-based, from the top left) and return its call tree."""
    if not (0 <= column < options.width and 0 <= row < options.height):
        raise ValueError(f"pixel ({column}, {row}) is outside the {options.width}x{options.height} canvas")
    recorder = _Recorder(scene)
    originals = {
        name: listings.rebind(name, recorder.wrap(name, contract.parameters(name), listings.namespace[name]))
        for name in contract.recorded
        if name in listings.namespace
    }
    x, y = canvas_point(column, row, options.width, options.height)
    tree = {
        "function": "pixel",
        "args": {"column": column, "row": row, "x": x, "y": y},
        "result": None,
        "calls": recorder.root,
    }
    try:
        color = listings.namespace[PIXEL](x, y, scene, options)
        tree["result"] = plain(color, scene)
    except Exception as exc:  # a submission's function failed: the tree shows where
        tree["error"] = exc.__class__.__name__
    finally:
        for name, f in originals.items():
            listings.rebind(name, f)
    tree["truncated"] = recorder.count > MAX_NODES or recorder.cut
    return tree


class _Recorder:
    def __init__(self, scene):
        self.scene = scene
        self.root: list = []
        self.stack = [self.root]
        self.count = 0
        self.cut = False  #: calls deeper than MAX_DEPTH were run and not kept

    def wrap(self, name: str, parameters: tuple[str, ...], f):
        def recorded(*args, **kwargs):
            self.count += 1
            if self.count > MAX_NODES or len(self.stack) > MAX_DEPTH:
                self.cut = self.cut or len(self.stack) > MAX_DEPTH
                return f(*args, **kwargs)
            node = {"function": name, "args": self._args(parameters, args, kwargs), "result": None, "calls": []}
            self.stack[-1].append(node)
            self.stack.append(node["calls"])
            try:
                result = f(*args, **kwargs)
            except BaseException as exc:
                node["error"] = exc.__class__.__name__
                raise
            finally:
                self.stack.pop()
            node["result"] = plain(result, self.scene)
            return result

        recorded.__wrapped__ = f
        return recorded

    def _args(self, parameters, args, kwargs) -> dict:
        named = dict(zip(parameters, args))
        named.update(kwargs)
        return {k: plain(v, self.scene) for k, v in named.items() if k not in CONTEXT}


def plain(value, scene, depth: int = 0):
    """``value`` as JSON data: numbers, lists, ``{"sphere": index}``; anything else as a short text."""
    if value is None or type(value) is bool:
        return value
    if is_number(value):
        value = float(value)
        return value if value == value else "nan"
    if isinstance(value, Sphere):
        index = next((k for k, s in enumerate(scene.spheres) if s is value), -1)
        return {"sphere": index}
    if is_sequence(value) and depth < 3 and len(value) <= 16:
        return [plain(v, scene, depth + 1) for v in items(value, len(value))]
    return f"<{type(value).__name__}>"[:80]
