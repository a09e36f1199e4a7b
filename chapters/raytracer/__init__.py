"""What the book's raytracer chapters (2 to 5) tell the engine about their functions.

Each of those chapters names this package as its helpers (``[chapter]
helpers = "cgfs.chapters.raytracer"`` in its ``chapter.toml``); the engine
asks it only through :mod:`cgfs.teaching.material.chapter_helpers`:

- :mod:`.explain`: the step-through's words for each listing function, and
  the rays of a call tree for the drawing;
- :mod:`.relations`: exact relations between a wrong function's answers and
  the parts of the expected ones (:mod:`.terms`), where no catalogued
  mistake explains them.
"""

from .explain import EXPLAIN, describe_value, ray_segments
from .relations import find_relation

__all__ = ["EXPLAIN", "describe_value", "find_relation", "ray_segments"]
