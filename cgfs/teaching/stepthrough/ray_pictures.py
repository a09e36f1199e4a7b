"""Pictures of a pixel's ray tree: an SVG from the camera and from above, and the HTML around it.

The rays come from the reference's tree, as the chapter's helpers find them
(:mod:`cgfs.teaching.material.chapter_helpers`): the camera ray and each
reflected ray up to where it hits, and each shadow ray, drawn to its light
when it gets there and to its blocker when it does not.
With a submission traced beside it, the submission's own rays are drawn over
them, dashed: where the two agree the dashes lie on the reference's line,
where they part the dashed ray goes its own way.
"""

from __future__ import annotations

import base64

from ...canvas import encode_png
from ...report import Markup, escape, note, paragraph, preformatted
from ...safetext import visible
from ...scene import PointLight

#: Colours of the ray kinds, also used in the legend.
RAY_COLOURS = {
    "camera ray": "#ffffff",
    "reflection": "#22d3ee",
    "shadow ray, reaches its light": "#facc15",
    "shadow ray, blocked": "#ef4444",
}
#: How the submission's rays are drawn over the reference's.
YOURS = {"label": "your rays (dashed)", "colour": "#e879f9", "dash": "5,4"}
_PANEL = 360


def ray_segments(trace) -> tuple[list, list | None]:
    """The rays of a trace's reference tree and of its submission's, as the chapter's helpers find them."""
    from ..material.chapter_helpers import knowledge
    from ..material.contract import load_contract

    helpers = knowledge(trace.chapter or load_contract())
    yours = helpers.ray_segments(trace.submission_tree) if trace.submission_tree is not None else None
    return helpers.ray_segments(trace.tree), yours


def trace_svg(trace) -> str:
    """Two panels side by side: the rendered image with the rays over it, and the scene from above.

    With a submission traced (``trace.submission_tree``), its rays are drawn
    over the reference's in a second style (:data:`YOURS`).
    """
    segments, yours = ray_segments(trace)
    camera = _camera_panel(trace, segments, yours or [])
    above = _above_panel(trace, segments, yours or [])
    keys = [(kind, colour, "") for kind, colour in RAY_COLOURS.items()]
    if yours is not None:
        keys.append((YOURS["label"], YOURS["colour"], YOURS["dash"]))
    legend = "".join(
        f'<g transform="translate({12 + 190 * (k % 4)},{_PANEL + 40 + 16 * (k // 4)})">'
        + (
            f'<line x2="14" y1="-2" y2="-2" stroke="{colour}" stroke-width="2" stroke-dasharray="{dash}"/>'
            if dash
            else f'<rect width="14" height="4" y="-4" fill="{colour}" stroke="#555" stroke-width="0.5"/>'
        )
        + f'<text x="20" font-size="11" fill="#222">{escape(kind)}</text></g>'
        for k, (kind, colour, dash) in enumerate(keys)
    )
    width = 2 * _PANEL + 30
    height = _PANEL + 50 + 16 * ((len(keys) - 1) // 4)
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{max(width, 780)}" height="{height}" '
        f'font-family="sans-serif">'
        f'<text x="10" y="14" font-size="12">from the camera</text>'
        f'<text x="{_PANEL + 30}" y="14" font-size="12">from above (x right, z into the scene)</text>'
        f'<g transform="translate(10,18)">{camera}</g>'
        f'<g transform="translate({_PANEL + 20},18)">{above}</g>{legend}</svg>'
    )


def _stroke(kind: str, yours: bool) -> str:
    if yours:
        return f'stroke="{YOURS["colour"]}" stroke-width="1.6" stroke-dasharray="{YOURS["dash"]}"'
    return f'stroke="{RAY_COLOURS[kind]}" stroke-width="2"'


def _camera_panel(trace, segments, yours) -> str:
    from ...canvas import quantize
    from ...rendering import render_canvas

    options, scene = trace.options, trace.scene
    pixels = quantize(render_canvas(scene, options, "fast"))
    side = _PANEL
    scale = side / max(options.width, options.height)
    w, h = options.width * scale, options.height * scale
    parts = [
        f'<image width="{w:.1f}" height="{h:.1f}" preserveAspectRatio="none" '
        f'href="{png_data(pixels)}" style="image-rendering:pixelated"/>'
    ]

    import numpy as np

    # Into the camera's frame first (listing 5-1 turns D by the rotation R, so a point Q is seen at R^-1 (Q - O)).
    to_camera = np.linalg.inv(np.array(scene.camera_rotation, dtype=float))
    origin = np.array(scene.camera_position, dtype=float)

    def project(Q):
        q = to_camera @ (np.array(Q, dtype=float) - origin)
        if q[2] <= 1e-3:
            return None
        x = q[0] * scene.projection_distance / q[2] * options.width / scene.viewport_width
        y = q[1] * scene.projection_distance / q[2] * options.height / scene.viewport_height
        return ((options.width / 2 + x) * scale, (options.height / 2 - y) * scale)

    drawn = [(kind, A, B, False) for kind, A, B in segments] + [(kind, A, B, True) for kind, A, B in yours]
    for kind, A, B, mine in drawn:
        points = [project(tuple(A[k] + (B[k] - A[k]) * u / 24 for k in range(3))) for u in range(25)]
        points = [p for p in points if p is not None and abs(p[0]) < 4 * side and abs(p[1]) < 4 * side]
        if len(points) >= 2:
            path = " ".join(f"{x:.1f},{y:.1f}" for x, y in points)
            parts.append(f'<polyline points="{path}" fill="none" {_stroke(kind, mine)}/>')
    column, row = trace.pixel
    parts.append(
        f'<rect x="{column * scale:.1f}" y="{row * scale:.1f}" width="{max(scale, 3):.1f}" '
        f'height="{max(scale, 3):.1f}" fill="none" stroke="#f0f" stroke-width="1.5"/>'
    )
    return f'<svg width="{side}" height="{side}" overflow="hidden">{"".join(parts)}</svg>'


def _above_panel(trace, segments, yours) -> str:
    scene = trace.scene
    small = [s for s in scene.spheres if s.radius < 100]
    xs = [scene.camera_position[0]] + [p[0] for _, a, b in segments for p in (a, b)]
    zs = [scene.camera_position[2]] + [p[2] for _, a, b in segments for p in (a, b)]
    for s in small:
        xs += [s.center[0] - s.radius, s.center[0] + s.radius]
        zs += [s.center[2] - s.radius, s.center[2] + s.radius]
    lights = [light for light in scene.lights if isinstance(light, PointLight)]
    xs += [light.position[0] for light in lights]
    zs += [light.position[2] for light in lights]
    x0, x1, z0, z1 = min(xs), max(xs), min(zs), max(zs)
    span = max(x1 - x0, z1 - z0, 1.0) * 1.1
    cx, cz = (x0 + x1) / 2, (z0 + z1) / 2
    k = _PANEL / span

    def at(x, z):
        return ((x - cx) * k + _PANEL / 2, _PANEL / 2 - (z - cz) * k)

    parts = [f'<rect width="{_PANEL}" height="{_PANEL}" fill="#1e293b"/>']
    for s in small:
        x, y = at(s.center[0], s.center[2])
        fill = "#{:02x}{:02x}{:02x}".format(*tuple(int(min(255, max(0, c))) for c in s.color))
        parts.append(
            f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{s.radius * k:.1f}" fill="{fill}" fill-opacity="0.55" '
            f'stroke="#ddd" stroke-width="0.5"/>'
        )
    for light in lights:
        x, y = at(light.position[0], light.position[2])
        parts.append(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="5" fill="#facc15"/>')
    drawn = [(kind, A, B, False) for kind, A, B in segments] + [(kind, A, B, True) for kind, A, B in yours]
    for kind, A, B, mine in drawn:
        (ax, ay), (bx, by) = at(A[0], A[2]), at(B[0], B[2])
        if max(abs(ax), abs(ay), abs(bx), abs(by)) > 1e6:
            continue  # a submission's ray far outside the picture
        parts.append(f'<line x1="{ax:.1f}" y1="{ay:.1f}" x2="{bx:.1f}" y2="{by:.1f}" {_stroke(kind, mine)}/>')
    x, y = at(scene.camera_position[0], scene.camera_position[2])
    parts.append(f'<path d="M{x - 6:.1f},{y + 8:.1f} L{x:.1f},{y - 4:.1f} L{x + 6:.1f},{y + 8:.1f} Z" fill="#fff"/>')
    return f'<svg width="{_PANEL}" height="{_PANEL}" overflow="hidden">{"".join(parts)}</svg>'


def trace_html(trace) -> str:
    """The tree as text, the divergence if any, and the picture: for Jupyter (built with :mod:`cgfs.report`)."""
    r, g, b = trace.rgb
    swatch = Markup(  # our own three numbers, not text from anywhere else
        f'<svg width="14" height="14" style="vertical-align:middle"><rect width="13" height="13" x="0.5" y="0.5" '
        f'fill="rgb({r},{g},{b})" stroke="#888"/></svg>'
    )
    colour = [round(c, 4) for c in trace.color]
    parts = [
        paragraph(
            f"pixel {trace.pixel[0]}, {trace.pixel[1]} of {trace.scene.name}: colour {colour} ",
            swatch,
            f" rgb {[r, g, b]}",
        )
    ]
    if trace.divergence is not None:
        parts.append(paragraph(f"first divergence in {trace.divergence['path']}: {trace.divergence['message']}"))
    elif trace.submission_tree is not None:
        parts.append(paragraph(trace.agreement()))
    if trace.submission_error:
        parts.append(paragraph(visible(trace.submission_error)))
    if trace.submission_output:
        parts += [note("what your code printed while it was traced:"), preformatted(trace.submission_output)]
    parts += [preformatted("\n".join(trace.lines())), Markup(trace_svg(trace))]
    return "<div>" + "".join(parts) + "</div>"


def png_data(pixels) -> str:
    """8-bit RGB ``pixels`` as a ``data:`` URI of a PNG, for a page or an SVG that carries its images."""
    return "data:image/png;base64," + base64.b64encode(encode_png(pixels)).decode("ascii")
