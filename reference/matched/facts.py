"""The scene and options as data the matched integrator reads: the sphere table, the lights, the camera.

:class:`ChapterFacts` is everything the chapter's arithmetic needs of a
scene, in float64, passed to the integrator through its properties (and back
out of them), so that the integrator holds no Python object of cgfs.
:class:`PrecisionMeasures` switches the single-precision measures on and off
(see the package's docstring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mitsuba as mi

from cgfs.model import modelled_scene
from cgfs.options import Lighting, RenderOptions
from cgfs.scene import IDENTITY, AmbientLight, DirectionalLight, Scene

#: Mitsuba plugin name of :class:`ChapterIntegrator`.
PLUGIN_NAME = "cgfs_matched"


@dataclass(frozen=True)
class PrecisionMeasures:
    """The float32 counter-measures of the matched mode (see the module docstring).

    The defaults are the fix; the float32 study switches them off one by one.
    """

    hit_refinement: str = "float64"  #: ``"float64"`` or ``"none"`` (Mitsuba's hit point)
    exclude_origin: bool = True  #: trace outgoing rays without their own sphere
    continuation: str = "chapter"  #: ``"chapter"`` epsilon or ``"mitsuba"`` spawn offsets


@dataclass(frozen=True)
class ChapterFacts:
    """The scene facts the integrator needs beyond Mitsuba's own.

    Per sphere (scene order, float64): centre and radius for the hit
    refinement, colour, Phong exponent, ``reflective``.  ``lights`` maps each
    point or directional light's index to ``|L|`` for a directional light
    (the shadow ray's ``t_min = epsilon`` is measured in units of the
    unnormalized ``L``) and ``None`` for a point light.  Also the background
    colour, the camera's position and rotation (rows, as the scene gives
    them), the projection distance, viewport and canvas size.
    """

    centers: tuple
    radii: tuple
    colors: tuple
    speculars: tuple
    reflectives: tuple
    lights: dict = field(default_factory=dict)
    background: tuple = (0.0, 0.0, 0.0)
    camera: tuple = (0.0, 0.0, 0.0)
    rotation: tuple = IDENTITY
    projection_distance: float = 1.0
    viewport: tuple = (1.0, 1.0)  #: ``(Vw, Vh)``
    canvas: tuple = (600, 600)  #: ``(Cw, Ch)``

    @classmethod
    def of(cls, scene: Scene, options: RenderOptions) -> ChapterFacts:
        lights = {}
        for j, light in enumerate(scene.lights):
            if isinstance(light, DirectionalLight):
                lights[j] = math.sqrt(sum(c * c for c in light.direction))
            elif not isinstance(light, AmbientLight):
                lights[j] = None
        spheres = scene.spheres
        return cls(
            centers=tuple(s.center for s in spheres),
            radii=tuple(s.radius for s in spheres),
            colors=tuple(s.color for s in spheres),
            speculars=tuple(s.specular for s in spheres),
            reflectives=tuple(s.reflective for s in spheres),
            lights=lights,
            background=tuple(scene.background),
            camera=tuple(scene.camera_position),
            rotation=tuple(scene.camera_rotation),
            projection_distance=scene.projection_distance,
            viewport=(scene.viewport_width, scene.viewport_height),
            canvas=(options.width, options.height),
        )

    def properties(self) -> dict:
        """The facts as plain plugin properties (numbers only), so an exported XML scene carries them."""
        values = {"sphere_count": len(self.radii)}
        for k in range(len(self.radii)):
            for axis, c, rgb in zip("xyz", self.centers[k], self.colors[k]):
                values[f"sphere_{k}_center_{axis}"] = float(c)
                values[f"sphere_{k}_color_{axis}"] = float(rgb)
            values[f"sphere_{k}_radius"] = float(self.radii[k])
            values[f"sphere_{k}_specular"] = float(self.speculars[k])
            values[f"sphere_{k}_reflective"] = float(self.reflectives[k])
        for j, length in self.lights.items():
            values[f"light_{j}_direction_length"] = -1.0 if length is None else float(length)
        for name, triple in (("background", self.background), ("camera", self.camera)):
            values.update({f"{name}_{axis}": float(c) for axis, c in zip("xyz", triple)})
        values.update({f"camera_rotation_{i}{j}": float(self.rotation[i][j]) for i in range(3) for j in range(3)})
        values.update(
            projection_distance=float(self.projection_distance),
            viewport_width=float(self.viewport[0]),
            viewport_height=float(self.viewport[1]),
            width=int(self.canvas[0]),
            height=int(self.canvas[1]),
        )
        return values

    @classmethod
    def from_properties(cls, props) -> ChapterFacts:
        """The inverse of :meth:`properties`, from a plugin's ``Properties`` (a scene loaded from XML)."""
        count = props.get("sphere_count")

        def triple(name):
            return tuple(props.get(f"{name}_{axis}") for axis in "xyz")

        lights = {}
        for key in props.keys():
            if key.startswith("light_") and key.endswith("_direction_length"):
                length = props.get(key)
                lights[int(key.split("_")[1])] = None if length < 0 else length
        return cls(
            centers=tuple(triple(f"sphere_{k}_center") for k in range(count)),
            radii=tuple(props.get(f"sphere_{k}_radius") for k in range(count)),
            colors=tuple(triple(f"sphere_{k}_color") for k in range(count)),
            speculars=tuple(props.get(f"sphere_{k}_specular") for k in range(count)),
            reflectives=tuple(props.get(f"sphere_{k}_reflective") for k in range(count)),
            lights=lights,
            background=triple("background"),
            camera=triple("camera"),
            rotation=tuple(tuple(props.get(f"camera_rotation_{i}{j}", IDENTITY[i][j]) for j in range(3))
                           for i in range(3)),
            projection_distance=props.get("projection_distance"),
            viewport=(props.get("viewport_width"), props.get("viewport_height")),
            canvas=(props.get("width"), props.get("height")),
        )


def integrator_properties(options: RenderOptions, measures: PrecisionMeasures = PrecisionMeasures()) -> dict:
    """The integrator's plain properties: the model, recursion limit, epsilons, precision measures."""
    return {
        "lit": options.lighting is not Lighting.NONE,
        "shadows": bool(options.shadows),
        "recursion_depth": int(options.recursion_depth),
        "shadow_epsilon": float(options.shadow_epsilon),
        "reflection_epsilon": float(options.reflection_epsilon),
        "hit_refinement": measures.hit_refinement,
        "exclude_origin": bool(measures.exclude_origin),
        "continuation": measures.continuation,
    }


def integrator_dict(scene: Scene, options: RenderOptions, measures: PrecisionMeasures = PrecisionMeasures()) -> dict:
    """The ``integrator`` entry as plain properties, for the XML export.

    The scene facts travel as numbered number properties
    (:meth:`ChapterFacts.properties`); in this process
    :func:`load_matched_scene` hands them over as the object itself.
    """
    return {
        "type": PLUGIN_NAME,
        **integrator_properties(options, measures),
        **ChapterFacts.of(modelled_scene(scene, options), options).properties(),
    }


#: Which :class:`ChapterFacts` field each per-sphere table comes from; the vectors among them.
FACT_FIELDS = {
    "center": "centers",
    "radius": "radii",
    "color": "colors",
    "specular": "speculars",
    "reflective": "reflectives",
}


VECTOR_FACTS = ("center", "color")


def gather_tables(facts: ChapterFacts) -> dict:
    """The per-sphere values as Dr.Jit arrays, to gather by each lane's sphere index."""

    def array(values):
        return mi.Float64(list(values) or [0.0])  # a scene without spheres still gathers (masked off)

    tables = {}
    for name, field_name in FACT_FIELDS.items():
        values = getattr(facts, field_name)
        tables[name] = [array(v[i] for v in values) for i in range(3)] if name in VECTOR_FACTS else array(values)
    return tables
