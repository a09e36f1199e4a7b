"""How the step-through tells each of the raytracer's listing functions, and the rays a tree holds.

``EXPLAIN`` maps a recorded function to the words for one call of it; each
explainer writes through the engine's :class:`cgfs.teaching.stepthrough.pixel_trace.Writer`
(``w.add`` a line, ``w.explain`` a nested call, ``w.text`` a value).  One
set serves chapters 2 to 5: a TraceRay that searches the spheres itself
(listings 2-4 and 3-3) shows the roots it tried; one that asks
ClosestIntersection (4.1, 4.4) shows that call; lighting, shadow rays and
reflections appear where the chapter's functions make those calls.
:func:`ray_segments` finds the same rays for the trace's drawing.
"""

from __future__ import annotations

import itertools
import math

from cgfs.scene import AmbientLight, PointLight

from .terms import clamped, lighting_terms


def _canvas_to_viewport(node: dict, w, indent: str) -> None:
    w.add(f"{indent}CanvasToViewport -> D = {w.text(node['result'])}", node)


def _camera_ray(node: dict, w, indent: str) -> None:
    result = node["result"]
    O, D = result if isinstance(result, list) and len(result) == 2 else (None, None)
    w.add(f"{indent}camera ray: O = {w.text(O)} (the camera's position), D = {w.text(D)}", node, indent + "  ")
    for call in node["calls"]:
        w.explain(call, indent + "  ")
    if node["calls"]:
        w.add(f"{indent}  D = camera rotation x the viewport point = {w.text(D)}")


def _trace_ray(node: dict, w, indent: str) -> None:
    a = node["args"]
    depth = f"  depth {w.text(a.get('recursion_depth'))}" if "recursion_depth" in a else ""
    w.add(
        f"{indent}TraceRay  O = {w.text(a.get('O'))}  D = {w.text(a.get('D'))}  "
        f"{w.interval(a.get('t_min'), a.get('t_max'))}{depth}",
        node,
        indent + "  ",
    )
    inner = indent + "  "
    hit = None
    roots = [c for c in node["calls"] if c["function"] == "intersect_ray_sphere"]
    for call in node["calls"]:
        f = call["function"]
        if f == "closest_intersection":
            hit = _closest(call, w, inner, "ray")
        elif f == "intersect_ray_sphere":
            _roots(call, w, inner)
        elif f == "reflect_ray":
            w.add(f"{inner}reflected ray R = ReflectRay(-D, N) = {w.text(call['result'])}", call, inner)
        elif f == "trace_ray":
            w.explain(call, inner + "  ")
        else:
            w.explain(call, inner)
        if f == "intersect_ray_sphere" and call is roots[-1]:
            hit = _nearest(roots, a, w, inner)
    sphere = w.sphere_of(hit)
    if sphere is not None and "recursion_depth" in a:
        lighting = next((c for c in node["calls"] if c["function"] == "compute_lighting"), None)
        reflected = next((c for c in node["calls"] if c["function"] == "trace_ray"), None)
        if lighting is not None and type(lighting["result"]) is float:
            local = [lighting["result"] * c for c in sphere.color]
            w.add(
                f"{inner}local colour = {w.text(lighting['result'])} x {w.text(list(sphere.color))} = {w.text(local)}"
            )
        if reflected is not None:
            r = sphere.reflective
            w.add(f"{inner}mix: local x (1 - {r:g}) + reflected x {r:g} = {w.text(node['result'])}")
        else:
            depth = a.get("recursion_depth")
            why = (
                "recursion limit reached"
                if type(depth) is float and depth <= 0
                else "not reflective"
                if sphere.reflective <= 0
                else "no reflection traced"
            )
            w.add(f"{inner}no reflection ({why})")
    elif sphere is not None:
        lighting = next((c for c in node["calls"] if c["function"] == "compute_lighting"), None)
        if lighting is not None and type(lighting["result"]) is float:
            w.add(f"{inner}colour = {w.text(lighting['result'])} x {w.text(list(sphere.color))}")
        elif lighting is None:
            w.add(f"{inner}colour: the sphere's own, unlit")
    elif roots:
        w.add(f"{inner}nothing hit: the background")
    w.add(f"{inner}-> {w.text(node['result'])}")


def _roots(call: dict, w, indent: str) -> None:
    sphere = call["args"].get("sphere")
    w.add(f"{indent}{_sphere_name(sphere, w)}: roots {w.text(call['result'])}", call, indent + "  ")


def _nearest(roots: list[dict], args: dict, w, indent: str):
    """The nearest root within the interval among TraceRay's own IntersectRaySphere calls (listing 2-4)."""
    t_min, t_max = args.get("t_min"), args.get("t_max")
    if type(t_min) is not float or type(t_max) is not float:
        return None
    best = None
    for call in roots:
        result = call["result"]
        if not (isinstance(result, list) and all(type(t) is float for t in result)):
            continue
        for t in result:
            if w.options.interval.contains(t, t_min, t_max) and (best is None or t < best[1]):
                best = (call["args"].get("sphere"), t)
    if best is not None:
        w.add(f"{indent}nearest in the interval: {_sphere_name(best[0], w)} at t = {w.text(best[1])}")
        return best[0]
    return None


def _closest(call: dict, w, indent: str, what: str = "ray"):
    a = call["args"]
    roots = [c for c in call["calls"] if c["function"] == "intersect_ray_sphere"]
    w.add(f"{indent}ClosestIntersection ({what})  {w.interval(a.get('t_min'), a.get('t_max'))}", call, indent + "  ")
    for c in roots:
        _roots(c, w, indent + "  ")
    result = call["result"]
    hit = result[0] if isinstance(result, list) and len(result) == 2 else None
    if hit is None:
        w.add(f"{indent}  -> nothing hit")
    else:
        w.add(f"{indent}  -> {_sphere_name(hit, w)} at t = {w.text(result[1])}")
    return hit


def _closest_call(call: dict, w, indent: str) -> None:
    _closest(call, w, indent)


def _compute_lighting(call: dict, w, indent: str) -> None:
    a = call["args"]
    w.add(f"{indent}hit point P = {w.text(a.get('P'))}, normal N = {w.text(a.get('N'))}")
    w.add(f"{indent}ComputeLighting  V = {w.text(a.get('V'))}  s = {w.text(a.get('s'))}", call, indent + "  ")
    inner = indent + "  "
    shadows = [c for c in call["calls"] if c["function"] == "closest_intersection"]
    reflections = [c for c in call["calls"] if c["function"] == "reflect_ray"]
    P, N, V, s = (a.get(k) for k in ("P", "N", "V", "s"))
    numeric = all(_numbers(v) for v in (P, N, V)) and type(s) is float
    terms = lighting_terms(w.reference, tuple(P), tuple(N), tuple(V), s, w.scene, w.options) if numeric else []
    checks_shadows = "closest_intersection" in w.reference.namespace and "shadow_ray" in w.reference.namespace
    lit = iter(shadows)  # chapter 4 casts one shadow ray per point or directional light, in the scene's order
    for light, term in itertools.zip_longest(w.scene.lights, terms):
        if light is None:
            break
        if isinstance(light, AmbientLight):
            w.add(f"{inner}ambient {light.intensity:g}: +{light.intensity:g}")
            continue
        if isinstance(light, PointLight):
            label = f"point light {light.intensity:g} at {w.text(list(light.position))}"
        else:
            label = f"directional light {light.intensity:g} along {w.text(list(light.direction))}"
        if checks_shadows:
            shadow = next(lit, None)
            if shadow is None:
                w.add(f"{inner}{label}: no shadow ray")
                continue
            w.add(f"{inner}{label}: L = {w.text(shadow['args'].get('D'))}")
            if _closest(shadow, w, inner + "  ", "shadow ray") is not None:
                w.add(f"{inner}  blocked: this light adds nothing")
                continue
        else:
            w.add(f"{inner}{label}")
        if term is not None:
            w.add(f"{inner}  diffuse +{term.diffuse:.6g}, specular +{term.specular:.6g}")
    for c in reflections:
        if c is w.marked:
            w.add(f"{inner}ReflectRay(L, N) = {w.text(c['result'])}", c, inner)
    w.add(f"{inner}-> intensity {w.text(call['result'])}")


def _reflect_ray(call: dict, w, indent: str) -> None:
    w.add(
        f"{indent}ReflectRay(R = {w.text(call['args'].get('R'))}, N = {w.text(call['args'].get('N'))}) "
        f"= {w.text(call['result'])}",
        call,
        indent,
    )


def _numbers(v) -> bool:
    return isinstance(v, list) and len(v) == 3 and all(type(x) is float for x in v)


def _sphere_name(ref, w) -> str:
    sphere = w.sphere_of(ref)
    if sphere is None:
        return w.text(ref)
    return f"sphere {ref['sphere']} ({_colour_name(sphere.color, w)}, r = {sphere.radius:g})"


def _colour_name(color, w) -> str:
    names = {
        (255, 0, 0): "red",
        (0, 255, 0): "green",
        (0, 0, 255): "blue",
        (255, 255, 0): "yellow",
        (255, 255, 255): "white",
        (0, 0, 0): "black",
    }
    return names.get(tuple(int(c) for c in color), f"colour {w.text(list(color))}")


#: The step-through's words for each recorded function of chapters 2 to 5.
EXPLAIN = {
    "canvas_to_viewport": _canvas_to_viewport,
    "camera_ray": _camera_ray,
    "trace_ray": _trace_ray,
    "closest_intersection": _closest_call,
    "intersect_ray_sphere": _roots,
    "compute_lighting": _compute_lighting,
    "reflect_ray": _reflect_ray,
}


def describe_value(function: str, value) -> str:
    """Words after a TraceRay colour outside 0..255: the canvas clamps it, TraceRay does not."""
    if function == "trace_ray" and isinstance(value, tuple) and len(value) == 3 and clamped(value) != value:
        shown = ", ".join(f"{c:.10g}" for c in clamped(value))
        return f"(a colour; the canvas clamps it to ({shown}))"
    return ""


# ---- The rays of a tree, for the drawing ----


def ray_segments(tree: dict) -> list[tuple[str, tuple, tuple]]:
    """``(kind, start, end)`` of every ray in a call tree (the reference's or a submission's)."""
    segments = []

    def walk(node, kind):
        if node["function"] == "trace_ray":
            O, D = node["args"].get("O"), node["args"].get("D")
            reach = _reach(node)
            if _vec(O) and _vec(D) and reach is not None:
                reach = reach if reach is not False else 20.0 / max(_length(D), 1e-12)
                segments.append((kind, tuple(O), _along(O, D, reach)))
            for call in node["calls"]:
                if call["function"] == "compute_lighting":
                    shadows(call)
                elif call["function"] == "trace_ray":
                    walk(call, "reflection")
        else:
            for call in node["calls"]:
                walk(call, kind)

    def shadows(lighting):
        P = lighting["args"].get("P")
        if not _vec(P):
            return
        for call in lighting["calls"]:
            if call["function"] != "closest_intersection" or not _vec(call["args"].get("D")):
                continue
            L, t_max = call["args"]["D"], call["args"].get("t_max")
            sphere, t = call["result"] if isinstance(call["result"], list) else (None, None)
            if sphere is not None:
                segments.append(("shadow ray, blocked", tuple(P), _along(P, L, t)))
            else:
                reach = 1.0 if t_max == 1.0 else 4.0 / max(_length(L), 1e-12)
                segments.append(("shadow ray, reaches its light", tuple(P), _along(P, L, reach)))

    walk(tree, "camera ray")
    return [(kind, a, b) for kind, a, b in segments if all(math.isfinite(c) for c in a + b)]


def _reach(node: dict):
    """How far a TraceRay's ray goes: the hit's t, ``False`` for a miss, ``None`` when the tree does not say."""
    hit = next((c for c in node["calls"] if c["function"] == "closest_intersection"), None)
    if hit is not None:
        sphere, t = hit["result"] if isinstance(hit["result"], list) and len(hit["result"]) == 2 else (None, None)
        return t if sphere is not None and type(t) is float else False
    t_min, t_max = node["args"].get("t_min"), node["args"].get("t_max")
    roots = [
        t
        for c in node["calls"]
        if c["function"] == "intersect_ray_sphere" and isinstance(c["result"], list)
        for t in c["result"]
        if type(t) is float and type(t_min) is float and type(t_max) is float and t_min <= t <= t_max
    ]
    if not any(c["function"] == "intersect_ray_sphere" for c in node["calls"]):
        return None
    return min(roots) if roots else False


def _vec(v) -> bool:
    return isinstance(v, (list, tuple)) and len(v) == 3 and all(type(x) is float for x in v)


def _length(v) -> float:
    return math.sqrt(sum(c * c for c in v))


def _along(O, D, t) -> tuple:
    return tuple(o + t * d for o, d in zip(O, D))
