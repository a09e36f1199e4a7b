"""A cgfs scene as a Mitsuba 3 scene: a plain dictionary, and XML.

The translation is the same for both reference modes; only the integrator
differs (see :mod:`cgfs.reference.matched` and :mod:`cgfs.reference.physical`).
``docs/mitsuba-mapping.md`` derives every choice made here.

Camera
    A ``perspective`` sensor at ``scene.camera_position`` with horizontal
    ``fov = 2 atan(Vw / 2d)``.  Mitsuba's camera frame is right-handed with
    local ``+x`` to the *left* of the image; the book's frame has ``+x`` to the
    right.  The sensor's ``to_world`` therefore mirrors ``x``
    (``scale(-1, 1, 1)``); everything else keeps the book's coordinates.  A
    turned camera (listing 5-1) puts the scene's rotation matrix, as written,
    between the two: ``translate(O) R scale(-1, 1, 1)``.
    ``near_clip = d`` starts primary rays on the projection plane, which is
    the chapter's ``t_min = 1``.  Mitsuba samples pixel *centres*;
    CanvasToViewport samples the corner at canvas ``(x, y)``, which is the
    lower-left corner of the screen pixel.  The principal point is shifted
    by half a pixel to the right and half a pixel up so that the centres land
    on those corners.  A ``stratified`` sampler without jitter at one sample
    per pixel then traces exactly one ray per pixel, through that point.

Spheres
    ``sphere`` shapes named ``sphere_<k>`` (``k`` the scene-file order), with
    a ``diffuse`` BSDF of reflectance ``colour / 255``, blended with a
    perfect-mirror ``conductor`` by ``reflective`` through ``blendbsdf``.

Lights (strengths are ``pi i``: see the mapping document)
    point -> ``point`` with ``intensity = pi i``;
    directional -> ``directional`` with ``irradiance = pi i`` and
    ``direction = -L`` (Mitsuba's is the direction light travels);
    ambient -> one ``constant`` environment of radiance ``sum i``.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.sax.saxutils import quoteattr

from cgfs.files import write_atomically
from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, DirectionalLight, PointLight, Scene

#: Far clip of the sensor: beyond any shipped scene, within float32's range.
FAR_CLIP = 1e7


def sphere_key(index: int) -> str:
    """The Mitsuba object id of the scene's ``index``-th sphere."""
    return f"sphere_{index}"


def light_key(index: int) -> str:
    """The Mitsuba object id of the scene's ``index``-th light."""
    return f"light_{index}"


def sphere_index_of(key: str) -> int | None:
    """Inverse of :func:`sphere_key`; ``None`` for other ids."""
    prefix = "sphere_"
    if key.startswith(prefix) and key[len(prefix):].isdigit():
        return int(key[len(prefix):])
    return None


def light_index_of(key: str) -> int | None:
    """Inverse of :func:`light_key`; ``None`` for other ids."""
    prefix = "light_"
    if key.startswith(prefix) and key[len(prefix):].isdigit():
        return int(key[len(prefix):])
    return None


def pixel_aspect(scene: Scene, options: RenderOptions) -> float:
    """Height over width of one canvas pixel in the viewport: ``(Vh / Ch) / (Vw / Cw)``.

    1 for square pixels.  Mitsuba's perspective camera derives the vertical
    extent from the film's aspect ratio (and refuses a scaled camera
    transform); CanvasToViewport scales ``x`` and ``y`` separately, so a
    canvas whose aspect ratio differs from the viewport's renders stretched.
    The sensor here keeps Mitsuba's square pixels, and the integrators
    stretch each primary ray's ``y`` by this factor (see
    :mod:`cgfs.reference.pixels`).
    """
    return (scene.viewport_height / options.height) / (scene.viewport_width / options.width)


def field_of_view_degrees(scene: Scene) -> float:
    """Horizontal field of view, ``2 atan(Vw / 2d)``, in degrees."""
    return math.degrees(2.0 * math.atan(scene.viewport_width / (2.0 * scene.projection_distance)))


def sensor_dict(scene: Scene, options: RenderOptions, spp: int = 1, jitter: bool = False) -> dict:
    """The perspective sensor, film and sampler for ``scene`` at ``options``' size."""

    width, height = options.width, options.height
    return {
        "type": "perspective",
        "fov": field_of_view_degrees(scene),
        "fov_axis": "x",
        "near_clip": scene.projection_distance,
        "far_clip": FAR_CLIP,
        # Half a pixel right and up: Mitsuba's pixel centres become the
        # corners CanvasToViewport samples.  The x shift is negative because
        # the mirrored camera's film x runs against Mitsuba's local x.
        "principal_point_offset_x": -0.5 / width,
        "principal_point_offset_y": 0.5 / height,
        "to_world": camera_to_world(scene),
        "film": {
            "type": "hdrfilm",
            "width": width,
            "height": height,
            "pixel_format": "rgb",
            "component_format": "float32",
            "rfilter": {"type": "box"},
            "sample_border": False,
        },
        "sampler": {"type": "stratified", "sample_count": spp, "jitter": jitter}
        if spp == 1 and not jitter
        else {"type": "independent", "sample_count": spp},
    }


def camera_to_world(scene: Scene):
    """The sensor's ``to_world``: ``translate(O) R scale(-1, 1, 1)``, ``R`` the camera's rotation as written."""
    import mitsuba as mi

    rotation = [[float(c) for c in row] + [0.0] for row in scene.camera_rotation] + [[0.0, 0.0, 0.0, 1.0]]
    move = mi.ScalarTransform4f().translate(list(scene.camera_position))
    return move @ mi.ScalarTransform4f(rotation) @ mi.ScalarTransform4f().scale([-1.0, 1.0, 1.0])


def bsdf_dict(color, reflective: float) -> dict:
    """The stock BSDF of one sphere: diffuse, a perfect mirror, or their blend."""
    diffuse = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [c / 255.0 for c in color]}}
    mirror = {"type": "conductor", "material": "none"}
    if reflective <= 0.0:
        return diffuse
    if reflective >= 1.0:
        return mirror
    return {"type": "blendbsdf", "weight": float(reflective), "surface": diffuse, "mirror": mirror}


def shape_dicts(scene: Scene, skip: int | None = None) -> dict:
    """``sphere_<k>`` entries for every sphere (except ``skip``)."""
    shapes = {}
    for k, sphere in enumerate(scene.spheres):
        if k == skip:
            continue
        shapes[sphere_key(k)] = {
            "type": "sphere",
            "center": list(sphere.center),
            "radius": float(sphere.radius),
            "bsdf": bsdf_dict(sphere.color, sphere.reflective),
        }
    return shapes


def emitter_dicts(scene: Scene) -> dict:
    """Point and directional emitters of strength ``pi i``; ambient as one constant environment."""
    emitters = {}
    ambient = 0.0
    for j, light in enumerate(scene.lights):
        if isinstance(light, AmbientLight):
            ambient += light.intensity
        elif isinstance(light, PointLight):
            emitters[light_key(j)] = {
                "type": "point",
                "position": list(light.position),
                "intensity": {"type": "rgb", "value": [math.pi * light.intensity] * 3},
            }
        elif isinstance(light, DirectionalLight):
            emitters[light_key(j)] = {
                "type": "directional",
                "direction": [-c for c in light.direction],
                "irradiance": {"type": "rgb", "value": [math.pi * light.intensity] * 3},
            }
    if ambient > 0.0:
        emitters["ambient"] = {"type": "constant", "radiance": {"type": "rgb", "value": [ambient] * 3}}
    return emitters


def scene_dict(scene: Scene, options: RenderOptions, integrator: dict, spp: int = 1, jitter: bool = False) -> dict:
    """The complete Mitsuba scene dictionary, with the given ``integrator`` entry."""
    return {
        "type": "scene",
        "integrator": integrator,
        "sensor": sensor_dict(scene, options, spp=spp, jitter=jitter),
        **shape_dicts(scene),
        **emitter_dicts(scene),
    }


def occluder_dict(scene: Scene, skip: int | None = None) -> dict:
    """A scene of the spheres alone (optionally without sphere ``skip``), for visibility queries."""
    return {"type": "scene", **shape_dicts(scene, skip=skip)}


# ---- XML export ----


def _element(name: str, value, indent: int) -> list[str]:
    """XML lines for dictionary entry ``name: value`` (a nested plugin or a parameter)."""
    import mitsuba as mi

    pad = "    " * indent
    if isinstance(value, dict):
        if value.get("type") == "rgb" and set(value) == {"type", "value"}:
            rgb = ", ".join(f"{c!r}" for c in value["value"])
            return [f'{pad}<rgb name={quoteattr(name)} value="{rgb}"/>']
        tag = _plugin_tag(value["type"])
        head = f"{pad}<{tag} type={quoteattr(value['type'])}"
        head += f" id={quoteattr(name)}>" if tag in ("shape", "emitter") else f" name={quoteattr(name)}>"
        body = [line for key, v in value.items() if key != "type" for line in _element(key, v, indent + 1)]
        return [head, *body, f"{pad}</{tag}>"]
    if isinstance(value, bool):
        return [f'{pad}<boolean name={quoteattr(name)} value="{str(value).lower()}"/>']
    if isinstance(value, int):
        return [f'{pad}<integer name={quoteattr(name)} value="{value}"/>']
    if isinstance(value, float):
        return [f'{pad}<float name={quoteattr(name)} value="{value!r}"/>']
    if isinstance(value, str):
        return [f"{pad}<string name={quoteattr(name)} value={quoteattr(value)}/>"]
    if isinstance(value, (list, tuple)) and len(value) == 3:
        tag = "point" if name in ("center", "position") else "vector"
        return [f'{pad}<{tag} name={quoteattr(name)} x="{value[0]!r}" y="{value[1]!r}" z="{value[2]!r}"/>']
    if isinstance(value, mi.ScalarTransform4f):
        rows = [[float(value.matrix[i][j]) for j in range(4)] for i in range(4)]
        flat = " ".join(repr(x) for row in rows for x in row)
        return [f"{pad}<transform name={quoteattr(name)}>", f'{pad}    <matrix value="{flat}"/>', f"{pad}</transform>"]
    raise TypeError(f"cannot write {name!r} = {value!r} as Mitsuba XML")


_PLUGIN_TAGS = {
    "perspective": "sensor",
    "hdrfilm": "film",
    "box": "rfilter",
    "stratified": "sampler",
    "independent": "sampler",
    "sphere": "shape",
    "diffuse": "bsdf",
    "conductor": "bsdf",
    "blendbsdf": "bsdf",
    "point": "emitter",
    "directional": "emitter",
    "constant": "emitter",
}


def _plugin_tag(plugin_type: str) -> str:
    """The XML element name of a plugin type (anything unknown is an integrator)."""
    return _PLUGIN_TAGS.get(plugin_type, "integrator")


def to_xml(mitsuba_scene: dict) -> str:
    """A Mitsuba 3 XML document for a scene dictionary made by :func:`scene_dict`."""
    lines = ['<?xml version="1.0" encoding="utf-8"?>', '<scene version="3.0.0">']
    for key, value in mitsuba_scene.items():
        if key == "type":
            continue
        lines.extend(_element(key, value, 1))
    lines.append("</scene>")
    return "\n".join(lines) + "\n"


def export_xml(mitsuba_scene: dict, path: str | Path) -> Path:
    """Write :func:`to_xml` of ``mitsuba_scene`` to ``path`` atomically."""
    return write_atomically(path, to_xml(mitsuba_scene).encode("utf-8"))
