"""cgfs.reference: the Mitsuba 3 cross-check of the chapter's raytracer.

Modules, one concept each: :mod:`~cgfs.reference.variants` (which Mitsuba
variant, probed safely), :mod:`~cgfs.reference.translate` (scene -> Mitsuba
dict and XML), :mod:`~cgfs.reference.matched` (the chapter's model as a
Mitsuba integrator), :mod:`~cgfs.reference.physical` (stock plugins and the
differences), :mod:`~cgfs.reference.float32` (the single-precision study),
:mod:`~cgfs.reference.chapter_queries` (cgfs's per-pixel decisions),
:mod:`~cgfs.reference.pixels` (primary rays through the canvas, square pixels or
not), :mod:`~cgfs.reference.compare` (SSIM, heatmaps),
:mod:`~cgfs.reference.conformance` (per-feature checks),
:mod:`~cgfs.reference.schema` (the layout of ``conformance.json``, read back),
:mod:`~cgfs.reference.report` (the conformance report page) and
:mod:`~cgfs.reference.cli` (the subcommands).

Importing this package loads neither Mitsuba nor Dr.Jit.  The modules that
define Mitsuba plugins (``matched``, ``pixels``) register them when imported
and so need a variant first (:func:`cgfs.reference.variants.activate`).
"""
