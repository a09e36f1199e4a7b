"""The scene model: immutable values, built once and shared by every backend.

A scene is what the chapter keeps in global variables (spheres, lights,
background colour, canvas and viewport sizes) gathered into one frozen value.
Scene files are turned into it by :mod:`cgfs.scenefile`, which also validates;
renderers only read it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .vector import Vec3

#: ``specular`` value that means "no highlight" (matte), as in the chapter.
NO_SPECULAR = -1.0

#: A 3 x 3 matrix as its three rows.
Matrix3 = tuple[Vec3, Vec3, Vec3]
#: The camera orientation of chapters 2 to 4: looking along +z, with +y up.
IDENTITY: Matrix3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True)
class Sphere:
    """A sphere with the chapter's material: colour, Phong exponent, mirror weight."""

    center: Vec3
    radius: float
    color: Vec3
    specular: float = NO_SPECULAR  #: Phong exponent ``s``; -1 means no highlight
    reflective: float = 0.0  #: ``r`` in [0, 1]: 0 not at all, 1 a perfect mirror


@dataclass(frozen=True)
class AmbientLight:
    """Light that reaches every point equally; adds its intensity."""

    intensity: float


@dataclass(frozen=True)
class PointLight:
    """Light from one position, with no falloff: ``L = position - P``."""

    intensity: float
    position: Vec3


@dataclass(frozen=True)
class DirectionalLight:
    """Light from infinitely far along ``direction``: ``L = direction`` everywhere."""

    intensity: float
    direction: Vec3


Light = AmbientLight | PointLight | DirectionalLight


@dataclass(frozen=True)
class RenderDefaults:
    """The ``[render]`` table of a scene file: defaults a command line can override.

    ``None`` means the scene file does not say, and the project default holds.
    """

    recursion_depth: int | None = None
    shadow_epsilon: float | None = None
    reflection_epsilon: float | None = None
    interval: str | None = None
    lighting: str | None = None
    shadows: bool | None = None


@dataclass(frozen=True)
class Scene:
    """Everything the chapter's raytracer reads, as one immutable value."""

    spheres: tuple[Sphere, ...]
    lights: tuple[Light, ...]
    background: Vec3 = (255.0, 255.0, 255.0)
    canvas_width: int = 600
    canvas_height: int = 600
    viewport_width: float = 1.0
    viewport_height: float = 1.0
    projection_distance: float = 1.0  #: the projection plane's ``d``
    camera_position: Vec3 = (0.0, 0.0, 0.0)
    #: the camera's orientation (chapter 5), by rows: a ray's direction ``D`` becomes ``rotation D``
    camera_rotation: Matrix3 = IDENTITY
    render: RenderDefaults = field(default_factory=RenderDefaults)
    name: str = "scene"  #: the scene file's stem; names default outputs
