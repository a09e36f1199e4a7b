"""A chapter's teaching material, read from its folder: the contract, exercises, probes, mistakes, starter.

Everything here is trusted data that a chapter ships (``chapter.toml``, the
exercises' manifests, ``probes.py``, ``mistakes.toml``): the rest of the
harness asks this package what a chapter grades and how, and never names a
chapter itself.

- :mod:`.contract`: the graded functions, their listings and the call graph (``chapter.toml``).
- :mod:`.chapter`: the exercises, their checks and image set-ups, the mistake catalogue.
- :mod:`.probes`: the registry and the kit a chapter's ``probes.py`` uses to write direct-call inputs.
- :mod:`.mistakes`: catalogued mistakes made in the reference, for diagnosis and for tests.
- :mod:`.chapter_helpers`: what a chapter's helpers module says its functions mean.
- :mod:`.student_file`: a student's file bound in this process (a notebook's ``load_submission``).
- :mod:`.starter`: ``cgfs exercise start``.
- :mod:`.which_chapter`: which chapter a command means, and why (the first line of ``cgfs check``).
"""

import lazy_loader

__getattr__, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)
