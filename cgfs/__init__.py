"""cgfs: chapter 4 of *Computer Graphics from Scratch*, shadows and reflections.

Quick use, e.g. in a notebook::

    import cgfs
    scene = cgfs.load_scene("chapters/04-shadows-and-reflections/scenes/book-online.toml")
    image = cgfs.render(scene, recursion_depth=1)   # displays inline in Jupyter
    pixels = np.asarray(image)                      # (600, 600, 3) uint8

The core imports neither Mitsuba nor Dr.Jit; the cross-check lives in
:mod:`cgfs.reference` and loads them when used.
"""

from .canvas import quantize, read_png, write_png
from .errors import CgfsError, OptionsError, SceneError
from .interval import Interval
from .options import RenderOptions, resolve_options
from .rendering import BACKENDS, Rendering, render, render_canvas
from .scene import AmbientLight, DirectionalLight, PointLight, RenderDefaults, Scene, Sphere
from .scenefile import load_scene, loads_scene, scene_from_dict

__version__ = "0.1.0"

#: Teaching-harness names re-exported here, imported on first use.
_TEACHING = {"load_submission": "submission", "trace": "trace", "check": "api"}


def __getattr__(name: str):
    if name in _TEACHING:
        from importlib import import_module

        return getattr(import_module(f".teaching.{_TEACHING[name]}", __name__), name)
    raise AttributeError(f"module 'cgfs' has no attribute {name!r}")


__all__ = [
    "AmbientLight",
    "BACKENDS",
    "CgfsError",
    "DirectionalLight",
    "Interval",
    "OptionsError",
    "PointLight",
    "RenderDefaults",
    "RenderOptions",
    "Rendering",
    "Scene",
    "SceneError",
    "Sphere",
    "load_scene",
    "loads_scene",
    "quantize",
    "read_png",
    "render",
    "render_canvas",
    "resolve_options",
    "scene_from_dict",
    "write_png",
    "load_submission",
    "trace",
    "check",
]
