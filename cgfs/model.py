"""The chapters' models: which listings render a scene, and each chapter's reference.

The book grows one raytracer chapter by chapter, and so do the listing
modules.  Each chapter has its own module of listings:

==========  ===========================  ==========================================
chapter     module                        what it adds or rewrites
==========  ===========================  ==========================================
2           :mod:`cgfs.basic_raytracing`  CanvasToViewport, IntersectRaySphere,
                                          TraceRay (flat colour), the main loop
3           :mod:`cgfs.light`             ComputeLighting, TraceRay with P, N, V
4           :mod:`cgfs.listing`           ClosestIntersection, shadows, reflections
5           :mod:`cgfs.camera`            the camera's rotation (listing 5-1)
==========  ===========================  ==========================================

Their functions call each other by name only, so a chapter's reference is
one flat namespace: the functions of chapter 2's module, then chapter 3's,
and so on up to that chapter, a later function replacing an earlier one of
the same name (:func:`chapter_namespace`).

A render needs the model its options and scene ask for, which need not be
one chapter's: reflections without shadows, say.  :func:`listing_layers`
names the modules (or single functions) whose functions, in that order,
render it, and :func:`render` is the listing backend:

* ``lighting = "none"``: chapter 2 (flat colours; no light, so no shadows
  and no reflections);
* lit: chapter 3 on top; chapter 4 on top of that when shadows are on or a
  reflective sphere is traced with ``recursion_depth > 0``; with shadows off
  chapter 3's ComputeLighting (no shadow check) stays;
* a rotated camera: chapter 5's ``camera_ray`` on top of any of these.

``lighting = "diffuse"`` is a change of the scene, not of the listings
(:func:`modelled_scene`): every backend renders it with no highlights.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from dataclasses import replace
from importlib import import_module

import numpy as np

from .options import Lighting, RenderOptions
from .scene import IDENTITY, NO_SPECULAR, DirectionalLight, PointLight, Scene

#: Each chapter's module of listings, in the book's order.
CHAPTER_MODULES = {
    2: "cgfs.basic_raytracing",
    3: "cgfs.light",
    4: "cgfs.listing",
    5: "cgfs.camera",
}
#: The book's title of each of those chapters.
CHAPTER_TITLES = {
    2: "Basic Raytracing",
    3: "Light",
    4: "Shadows and Reflections",
    5: "Extending the Raytracer",
}


def defined_functions(module: types.ModuleType) -> dict[str, types.FunctionType]:
    """The functions ``module`` defines itself (not those it imports), by name."""
    return {
        name: value
        for name, value in vars(module).items()
        if isinstance(value, types.FunctionType) and value.__module__ == module.__name__
    }


def namespace(layers) -> dict:
    """One flat namespace of listing functions that call each other within it.

    ``layers`` are modules, or ``(module, names)`` pairs for some of a
    module's functions only.  Later layers replace earlier functions of the
    same name.  Every function is a copy whose globals are the namespace
    itself (a whole module's other globals, its imports and constants, come
    along), so each call by name finds the function in force here; the
    modules are not touched.
    """
    merged: dict = {}
    functions: dict[str, types.FunctionType] = {}
    for layer in layers:
        module, names = layer if isinstance(layer, tuple) else (layer, None)
        if names is None:
            merged.update({k: v for k, v in vars(module).items() if not k.startswith("__")})
        functions.update({n: f for n, f in defined_functions(module).items() if names is None or n in names})
    for name, f in functions.items():
        copy = types.FunctionType(f.__code__, merged, name, f.__defaults__, f.__closure__)
        copy.__kwdefaults__, copy.__doc__, copy.__qualname__ = f.__kwdefaults__, f.__doc__, f.__qualname__
        copy.__module__ = f.__module__
        merged[name] = copy
    return merged


def chapter_namespace(chapter: int) -> dict:
    """Chapter ``chapter``'s reference: the listings of chapters 2 to ``chapter``, later ones replacing earlier."""
    if chapter not in CHAPTER_MODULES:
        raise ValueError(f"no listings for chapter {chapter}; chapters: {', '.join(map(str, CHAPTER_MODULES))}")
    return namespace([import_module(CHAPTER_MODULES[c]) for c in CHAPTER_MODULES if c <= chapter])


# ---- the model a scene and its options ask for ----


def reflections(scene: Scene, options: RenderOptions) -> bool:
    """Whether reflections are traced: a lit model, ``recursion_depth > 0`` and some sphere reflects."""
    return (
        options.lighting is not Lighting.NONE
        and options.recursion_depth > 0
        and any(sphere.reflective > 0 for sphere in scene.spheres)
    )


def shadows(options: RenderOptions) -> bool:
    """Whether ComputeLighting checks for shadows: a lit model with ``shadows`` on."""
    return options.lighting is not Lighting.NONE and options.shadows


def rotated(scene: Scene) -> bool:
    """Whether the camera is turned (listing 5-1): a rotation other than the identity."""
    return scene.camera_rotation != IDENTITY


def model_chapter(scene: Scene, options: RenderOptions) -> int:
    """The last chapter whose listings the model needs: 2 to 5."""
    if rotated(scene):
        return 5
    if options.lighting is Lighting.NONE:
        return 2
    return 4 if shadows(options) or reflections(scene, options) else 3


def listing_layers(scene: Scene, options: RenderOptions) -> list:
    """The modules (and single functions) whose listings, in order, render ``scene`` with ``options``."""
    layers = [import_module(CHAPTER_MODULES[2])]
    if options.lighting is not Lighting.NONE:
        light = import_module(CHAPTER_MODULES[3])
        layers.append(light)
        if shadows(options) or reflections(scene, options):
            layers.append(import_module(CHAPTER_MODULES[4]))
            if not options.shadows:
                layers.append((light, ("compute_lighting",)))  # listing 3-2: no shadow check
    if rotated(scene):
        layers.append(import_module(CHAPTER_MODULES[5]))
    return layers


def describe(scene: Scene, options: RenderOptions) -> str:
    """The model in a few words, for a command's report: ``r=3, shadow eps=0.001`` for chapter 4's."""
    if options.lighting is Lighting.NONE:
        words = ["flat colours (lighting none)"]
    else:
        words = [] if options.lighting is Lighting.SPECULAR else [f"{options.lighting.value} lighting"]
        words.append(f"r={options.recursion_depth}")
        words.append(f"shadow eps={options.shadow_epsilon:g}" if options.shadows else "no shadows")
    if rotated(scene):
        words.append("turned camera")
    return ", ".join(words)


def modelled_scene(scene: Scene, options: RenderOptions) -> Scene:
    """``scene`` as the options' model sees it: with ``lighting = "diffuse"``, no sphere has a highlight.

    Listing 3-1 has no specular term; listing 3-2 with ``s = -1`` skips it
    and is 3-1 operation for operation, so every backend renders the
    diffuse-only model as the scene with every ``specular`` set to -1.
    """
    if options.lighting is not Lighting.DIFFUSE or all(s.specular == NO_SPECULAR for s in scene.spheres):
        return scene
    return replace(scene, spheres=tuple(replace(s, specular=NO_SPECULAR) for s in scene.spheres))


def camera_frame(scene: Scene) -> Scene:
    """The same scene in the camera's own frame: seen from the origin, looking along +z, it looks the same.

    Listing 5-1 traces ``O + t R D`` from the camera at ``O``.  A point ``w``
    lies on that ray exactly when ``R^-1 (w - O) = t D``, so moving every
    sphere centre and point light to ``R^-1 (w - O)``, and turning every
    directional light's direction by ``R^-1``, gives chapter 2's camera the
    picture chapter 5's camera sees.  It is exact for a true rotation (a
    sphere stays a sphere); for a matrix that is only nearly orthonormal,
    such as the camera demo's, the spheres keep their radii and the picture
    agrees to that matrix's deviation from a rotation.
    """
    inverse = np.linalg.inv(np.array(scene.camera_rotation, dtype=np.float64))
    origin = np.array(scene.camera_position, dtype=np.float64)

    def point(w):
        return tuple(float(c) for c in inverse @ (np.asarray(w, dtype=np.float64) - origin))

    def direction(d):
        return tuple(float(c) for c in inverse @ np.asarray(d, dtype=np.float64))

    lights = []
    for light in scene.lights:
        if isinstance(light, PointLight):
            light = replace(light, position=point(light.position))
        elif isinstance(light, DirectionalLight):
            light = replace(light, direction=direction(light.direction))
        lights.append(light)
    return replace(
        scene,
        spheres=tuple(replace(s, center=point(s.center)) for s in scene.spheres),
        lights=tuple(lights),
        camera_position=(0.0, 0.0, 0.0),
        camera_rotation=IDENTITY,
    )


def render(scene: Scene, options: RenderOptions, progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """The listing backend: the float canvas ``(H, W, 3)`` of the listings :func:`listing_layers` names."""
    listings = namespace(listing_layers(scene, options))
    return listings["render"](modelled_scene(scene, options), options, progress)
