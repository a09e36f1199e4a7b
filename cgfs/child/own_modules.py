"""A hand-in's own modules, served to its graded file from text: ``import myvec`` where ``myvec.py`` was handed in.

The trusted side sends the text of the hand-in's other ``.py`` files that the
graded file imports (:func:`cgfs.teaching.material.student_file.imported_modules`)
with the request; :func:`install` puts a finder first on ``sys.meta_path``
that serves exactly those names, compiled from that text under their own
file names (so a traceback names ``myvec.py`` and its line), and nothing else:
no file is read, so nothing outside the child's own request is reached.  A
name that something else already provides (the standard library, numpy,
cgfs, a module already imported) is not served: a hand-in cannot replace
them.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from collections.abc import Mapping


class _Text(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    def __init__(self, modules: Mapping[str, str]):
        self.modules = dict(modules)

    def find_spec(self, name, path=None, target=None):
        if name not in self.modules:
            return None
        return importlib.machinery.ModuleSpec(name, self, origin=f"{name}.py")

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        name = module.__name__
        module.__file__ = f"{name}.py"
        exec(compile(self.modules[name], f"{name}.py", "exec", dont_inherit=True), module.__dict__)


def install(modules: Mapping[str, str]) -> tuple[str, ...]:
    """Serve ``modules`` (name -> source text) to ``import``; the names served (those nothing else provides)."""
    served = {}
    for name, text in modules.items():
        if not name.isidentifier() or name in sys.modules:
            continue
        try:
            if importlib.util.find_spec(name) is not None:
                continue
        except (ImportError, ValueError):
            continue
        served[name] = text
    if served:
        sys.meta_path.insert(0, _Text(served))
    return tuple(served)


__all__ = ["install"]
