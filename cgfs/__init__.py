"""cgfs: the raytracer of *Computer Graphics from Scratch*, chapters 2 to 5, and a harness to teach it.

Quick use, e.g. in a notebook::

    import cgfs
    scene = cgfs.load_scene("chapters/04-shadows-and-reflections/scenes/book-online.toml")
    image = cgfs.render(scene, recursion_depth=1)   # displays inline in Jupyter
    pixels = np.asarray(image)                      # (600, 600, 3) uint8

The public names are listed in ``__init__.pyi`` beside this file, where
editors and type checkers read them too; each module behind them is
imported on the name's first use (``lazy_loader``), so ``import cgfs``
itself loads neither numpy nor the teaching harness.  The core imports
neither Mitsuba nor Dr.Jit; the cross-check lives in :mod:`cgfs.reference`
and loads them when used.
"""

import lazy_loader

#: The one statement of cgfs's version; pyproject.toml reads it from here.
__version__ = "0.1.0"

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
