"""The one-pixel step-through: every listing call behind one pixel, as a tree.

:func:`record_pixel` wraps the contract functions (and CanvasToViewport) of a
:class:`~cgfs.teaching.submission.Listings` with a recorder and traces the
pixel's primary ray exactly as :func:`cgfs.listing.render` does, so the
colour it ends with is the one ``cgfs render`` writes there.  Each node holds
the function, its arguments by the contract's names (``scene`` and
``options`` left out: they never change), its result and the calls it made.
Nodes are plain JSON values, so a child process can record a submission's
tree and the trusted side can read it with :func:`validate_tree`.

:func:`first_divergence` walks a submission's tree beside the reference's and
blames the first function whose own inputs matched but whose result, or the
arguments of a call it made, did not.  :func:`explain` turns a tree into the
indented text a student follows with the chapter open.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..canvas import quantize
from ..child.record import record_pixel as _record_pixel
from ..options import RenderOptions
from ..scene import AmbientLight, PointLight, Scene
from .submission import Listings, reference_listings
from .tasks import close
from .units import load_contract

# ---- Recording ----


def record_pixel(listings: Listings, scene: Scene, options: RenderOptions, column: int, row: int) -> dict:
    """Trace pixel ``(column, row)`` with ``listings`` and return its call tree (:mod:`cgfs.child.record`)."""
    return _record_pixel(listings, load_contract().contract, scene, options, column, row)


# ---- Comparing two trees ----


def first_divergence(reference: dict, submission: dict) -> dict | None:
    """The first place the submission's tree leaves the reference's, or ``None``.

    Returns ``{"function", "path", "expected", "got", "message"}``: the
    function to blame is the deepest one whose own arguments matched the
    reference's but whose result, or the arguments of a call it made, did
    not.  Calls are paired by function and arguments, not by position, so a
    submission that makes its calls in another order, or skips a call that
    changes nothing, is not blamed; differences within rounding do not count.
    """
    return _diverge(reference, submission, [])


def _diverge(ref: dict, sub: dict, path: list[str]) -> dict | None:
    here = path + [ref["function"]]
    unmatched_sub = list(sub["calls"])
    missing = []
    for ref_call in ref["calls"]:
        twin = next(
            (c for c in unmatched_sub if c["function"] == ref_call["function"] and _match(c["args"], ref_call["args"])),
            None,
        )
        if twin is None:
            missing.append(ref_call)
            continue
        unmatched_sub.remove(twin)
        if not _results_match(ref_call, twin):
            return _diverge(ref_call, twin, here) or _blame(ref_call, twin, here + [ref_call["function"]])
    if _results_match(ref, sub):
        return None
    for ref_call in missing:
        twin = next((c for c in unmatched_sub if c["function"] == ref_call["function"]), None)
        if twin is not None:
            differing = [k for k in ref_call["args"] if not _match(twin["args"].get(k), ref_call["args"][k])]
            shown = ", ".join(
                f"{k} = {_text(twin['args'].get(k))} (expected {_text(ref_call['args'][k])})" for k in differing
            )
            return {
                "function": ref["function"],
                "path": " > ".join(here),
                "expected": {k: ref_call["args"][k] for k in differing},
                "got": {k: twin["args"].get(k) for k in differing},
                "message": f"{ref['function']} called {ref_call['function']} with {shown}",
            }
    return _blame(ref, sub, here)


def _blame(ref: dict, sub: dict, here: list[str]) -> dict:
    if "error" in sub:
        message = f"{ref['function']} raised {sub['error']}; expected {_text(ref['result'])}"
    else:
        message = f"{ref['function']} returned {_text(sub['result'])}; expected {_text(ref['result'])}"
    return {
        "function": ref["function"],
        "path": " > ".join(here),
        "expected": ref["result"],
        "got": sub["result"],
        "message": message,
    }


def _results_match(ref: dict, sub: dict) -> bool:
    if "error" in sub or "error" in ref:
        return sub.get("error") == ref.get("error")
    a, b = ref["result"], sub["result"]
    if ref["function"] == "intersect_ray_sphere" and _is_numbers(a) and _is_numbers(b) and len(a) == len(b):
        return _match(sorted(a), sorted(b))  # the order of the roots changes nothing
    if (
        ref["function"] == "closest_intersection"
        and isinstance(a, list)
        and isinstance(b, list)
        and len(a) == len(b) == 2
        and a[0] is None
    ):
        return b[0] is None  # no hit: t does not matter
    return _match(a, b)


def _is_numbers(v) -> bool:
    return isinstance(v, list) and all(type(x) is float for x in v)


def _match(a, b) -> bool:
    if type(a) is float and type(b) is float:
        return close(a, b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_match(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_match(a[k], b[k]) for k in a)
    return a == b


# ---- Words ----


def _text(v) -> str:
    if type(v) is float:
        return "inf" if v == math.inf else "-inf" if v == -math.inf else f"{v:.6g}"
    if isinstance(v, dict) and "sphere" in v:
        return f"sphere {v['sphere']}"
    if isinstance(v, list):
        return "(" + ", ".join(_text(x) for x in v) + ")"
    return "None" if v is None else str(v)


def _interval(t_min, t_max, options: RenderOptions) -> str:
    left, right = ("[", "]") if options.interval.value == "closed" else ("(", ")")
    return f"t in {left}{_text(t_min)}, {_text(t_max)}{right}"


def explain(tree: dict, scene: Scene, options: RenderOptions) -> list[str]:
    """The tree as indented lines: rays, roots, hit, lights and shadows, reflections and mixes."""
    lines = []
    args = tree["args"]
    lines.append(f"pixel ({args['column']}, {args['row']}) = canvas ({_text(args['x'])}, {_text(args['y'])})")
    for node in tree["calls"]:
        if node["function"] == "canvas_to_viewport":
            lines.append(f"CanvasToViewport -> D = {_text(node['result'])}")
        elif node["function"] == "trace_ray":
            _explain_trace(node, scene, options, lines, "")
        else:
            _explain_raw(node, lines, "")
    lines.append(f"colour {_text(tree['result'])}")
    return lines


def _explain_trace(node: dict, scene: Scene, options: RenderOptions, lines: list, indent: str) -> None:
    a = node["args"]
    lines.append(
        f"{indent}TraceRay  O = {_text(a.get('O'))}  D = {_text(a.get('D'))}  "
        f"{_interval(a.get('t_min'), a.get('t_max'), options)}  depth {_text(a.get('recursion_depth'))}"
    )
    inner = indent + "  "
    hit = None
    for call in node["calls"]:
        f = call["function"]
        if f == "closest_intersection":
            hit = _explain_closest(call, scene, options, lines, inner, "ray")
        elif f == "compute_lighting":
            _explain_lighting(call, scene, options, lines, inner, hit)
        elif f == "reflect_ray":
            lines.append(f"{inner}reflected ray R = ReflectRay(-D, N) = {_text(call['result'])}")
        elif f == "trace_ray":
            _explain_trace(call, scene, options, lines, inner + "  ")
        else:
            _explain_raw(call, lines, inner)
    sphere = _sphere_of(hit, scene)
    if sphere is not None:
        lighting = next((c for c in node["calls"] if c["function"] == "compute_lighting"), None)
        reflected = next((c for c in node["calls"] if c["function"] == "trace_ray"), None)
        if lighting is not None and type(lighting["result"]) is float:
            local = [lighting["result"] * c for c in sphere.color]
            lines.append(
                f"{inner}local colour = {_text(lighting['result'])} x {_text(list(sphere.color))} = {_text(local)}"
            )
        if reflected is not None:
            r = sphere.reflective
            lines.append(f"{inner}mix: local x (1 - {r:g}) + reflected x {r:g} = {_text(node['result'])}")
        else:
            depth = a.get("recursion_depth")
            why = (
                "recursion limit reached"
                if type(depth) is float and depth <= 0
                else "not reflective"
                if sphere.reflective <= 0
                else "no reflection traced"
            )
            lines.append(f"{inner}no reflection ({why})")
    lines.append(f"{inner}-> {_text(node['result'])}")


def _explain_closest(call: dict, scene: Scene, options: RenderOptions, lines: list, indent: str, what: str):
    a = call["args"]
    roots = [c for c in call["calls"] if c["function"] == "intersect_ray_sphere"]
    lines.append(f"{indent}ClosestIntersection ({what})  {_interval(a.get('t_min'), a.get('t_max'), options)}")
    for c in roots:
        sphere = c["args"].get("sphere")
        lines.append(f"{indent}  {_sphere_name(sphere, scene)}: roots {_text(c['result'])}")
    result = call["result"]
    hit = result[0] if isinstance(result, list) and len(result) == 2 else None
    if hit is None:
        lines.append(f"{indent}  -> nothing hit")
    else:
        lines.append(f"{indent}  -> {_sphere_name(hit, scene)} at t = {_text(result[1])}")
    return hit


def _explain_lighting(call: dict, scene: Scene, options: RenderOptions, lines: list, indent: str, hit) -> None:
    a = call["args"]
    lines.append(f"{indent}hit point P = {_text(a.get('P'))}, normal N = {_text(a.get('N'))}")
    lines.append(f"{indent}ComputeLighting  V = {_text(a.get('V'))}  s = {_text(a.get('s'))}")
    inner = indent + "  "
    shadows = [c for c in call["calls"] if c["function"] == "closest_intersection"]
    P, N, V, s = (a.get(k) for k in ("P", "N", "V", "s"))
    numeric = all(_is_numbers(v) and len(v) == 3 for v in (P, N, V)) and type(s) is float
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            lines.append(f"{inner}ambient {light.intensity:g}: +{light.intensity:g}")
            continue
        if not numeric:
            continue
        if isinstance(light, PointLight):
            L = [light.position[k] - P[k] for k in range(3)]
            label = f"point light {light.intensity:g} at {_text(list(light.position))}"
        else:
            L = list(light.direction)
            label = f"directional light {light.intensity:g} along {_text(L)}"
        lines.append(f"{inner}{label}: L = {_text(L)}")
        shadow = next((c for c in shadows if _match(c["args"].get("D"), [float(x) for x in L])), None)
        if shadow is None:
            lines.append(f"{inner}  no shadow ray along this L")
        else:
            blocker = _explain_closest(shadow, scene, options, lines, inner + "  ", "shadow ray")
            if blocker is not None:
                lines.append(f"{inner}  blocked: this light adds nothing")
                continue
        diffuse, specular = _terms(light.intensity, P, N, V, s, L)
        lines.append(f"{inner}  diffuse +{diffuse:.6g}, specular +{specular:.6g}")
    lines.append(f"{inner}-> intensity {_text(call['result'])}")


def _terms(intensity, P, N, V, s, L) -> tuple[float, float]:
    """The diffuse and specular terms of one unblocked light, as listing 4.3 computes them."""
    from .. import listing

    dot = lambda u, v: u[0] * v[0] + u[1] * v[1] + u[2] * v[2]  # noqa: E731
    n_dot_l = dot(N, L)
    diffuse = intensity * n_dot_l / (math.sqrt(dot(N, N)) * math.sqrt(dot(L, L))) if n_dot_l > 0 else 0.0
    specular = 0.0
    if s != -1:
        R = listing.reflect_ray(tuple(L), tuple(N))
        r_dot_v = dot(R, V)
        if r_dot_v > 0:
            specular = intensity * math.pow(r_dot_v / (math.sqrt(dot(R, R)) * math.sqrt(dot(V, V))), s)
    return diffuse, specular


def _explain_raw(node: dict, lines: list, indent: str) -> None:
    args = ", ".join(f"{k} = {_text(v)}" for k, v in node["args"].items())
    lines.append(f"{indent}{node['function']}({args}) -> {_text(node['result'])}")
    for call in node["calls"]:
        _explain_raw(call, lines, indent + "  ")


def _sphere_of(hit, scene: Scene):
    if isinstance(hit, dict) and isinstance(hit.get("sphere"), int) and 0 <= hit["sphere"] < len(scene.spheres):
        return scene.spheres[hit["sphere"]]
    return None


def _sphere_name(ref, scene: Scene) -> str:
    sphere = _sphere_of(ref, scene)
    if sphere is None:
        return _text(ref)
    return f"sphere {ref['sphere']} ({_colour_name(sphere.color)}, r = {sphere.radius:g})"


def _colour_name(color) -> str:
    names = {
        (255, 0, 0): "red",
        (0, 255, 0): "green",
        (0, 0, 255): "blue",
        (255, 255, 0): "yellow",
        (255, 255, 255): "white",
        (0, 0, 0): "black",
    }
    return names.get(tuple(int(c) for c in color), f"colour {_text(list(color))}")


# ---- The step-through as a value ----


@dataclass
class PixelTrace:
    """One pixel's trace: the tree, its colour, and (with a submission) where it went wrong."""

    scene: Scene
    options: RenderOptions
    pixel: tuple[int, int]
    tree: dict
    submission_tree: dict | None = None
    divergence: dict | None = None
    submission_error: str | None = None

    @property
    def color(self) -> list[float]:
        return self.tree["result"]

    @property
    def rgb(self) -> list[int]:
        import numpy as np

        return [int(v) for v in quantize(np.array([[self.color]], dtype=float))[0, 0]]

    def lines(self) -> list[str]:
        return explain(self.tree, self.scene, self.options)

    def as_dict(self) -> dict:
        out = {
            "scene": self.scene.name,
            "pixel": list(self.pixel),
            "options": {
                "width": self.options.width,
                "height": self.options.height,
                "recursion_depth": self.options.recursion_depth,
                "shadow_epsilon": self.options.shadow_epsilon,
                "reflection_epsilon": self.options.reflection_epsilon,
                "interval": self.options.interval.value,
            },
            "color": self.color,
            "rgb": self.rgb,
            "tree": self.tree,
        }
        if self.submission_tree is not None or self.submission_error is not None:
            out["submission_tree"] = self.submission_tree
            out["first_divergence"] = self.divergence
            if self.submission_error:
                out["submission_error"] = self.submission_error
        return out

    def svg(self) -> str:
        from .traceview import trace_svg

        return trace_svg(self)

    def _repr_html_(self) -> str:
        from .traceview import trace_html

        return trace_html(self)


def trace(
    scene: Scene,
    column: int,
    row: int,
    options: RenderOptions | None = None,
    *,
    listings=None,
    submission: str | None = None,
    **overrides,
) -> PixelTrace:
    """Step through pixel ``(column, row)`` of ``scene``, for a notebook or a script.

    ``listings`` traces functions loaded in this process
    (:func:`~cgfs.teaching.submission.load_submission`) beside the reference;
    ``submission`` (a path) runs the student's file in a child process instead,
    as ``cgfs trace --submission`` does.  Either adds ``submission_tree`` and
    ``first_divergence``.
    """
    from ..options import resolve_options

    if options is None:
        options = resolve_options(scene, **overrides)
    tree = record_pixel(reference_listings(), scene, options, column, row)
    result = PixelTrace(scene, options, (column, row), tree)
    if listings is not None:
        result.submission_tree = record_pixel(listings, scene, options, column, row)
    elif submission is not None:
        result.submission_tree, result.submission_error = _trace_in_child(submission, scene, options, column, row)
    if result.submission_tree is not None:
        result.divergence = first_divergence(tree, result.submission_tree)
    return result


def _trace_in_child(path: str, scene: Scene, options: RenderOptions, column: int, row: int):
    from pathlib import Path

    from .runner import run_tasks
    from .submission import read_source
    from .tasks import Task

    task = Task("trace", "trace", scene, options, pixel=(column, row))
    answer = run_tasks(read_source(path), [task], source_name=Path(path).name).answers["trace"]
    if answer.ok:
        return answer.value, None
    return None, answer.error
