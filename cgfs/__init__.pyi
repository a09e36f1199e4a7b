# The public names of ``cgfs``: what ``import cgfs`` offers, for readers and for tools.
# cgfs/__init__.py hands each out through lazy_loader.attach_stub, which reads this file:
# a name's module is imported when the name is first used, so ``import cgfs`` loads nothing else.

from .canvas import quantize, read_png, write_png
from .errors import CgfsError, OptionsError, SceneError
from .interval import Interval
from .options import RenderOptions, resolve_options
from .rendering import BACKENDS, Rendering, render, render_canvas
from .scene import AmbientLight, DirectionalLight, PointLight, RenderDefaults, Scene, Sphere
from .scenefile import load_scene, loads_scene, scene_from_dict
from .teaching.api import check
from .teaching.material.student_file import load_submission
from .teaching.stepthrough.pixel_trace import trace

__version__: str
__all__: list[str]
