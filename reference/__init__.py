"""cgfs.reference: the Mitsuba 3 cross-check of the chapter's raytracer.

Modules, one concept each: :mod:`~cgfs.reference.variants` (which Mitsuba
variant, probed safely), :mod:`~cgfs.reference.translate` (scene -> Mitsuba
dict and XML), :mod:`~cgfs.reference.matched` (the chapter's model as a
Mitsuba integrator), :mod:`~cgfs.reference.physical` (stock plugins and the
differences), :mod:`~cgfs.reference.float32` (the single-precision study),
:mod:`~cgfs.reference.chapter_queries` (cgfs's per-pixel decisions),
:mod:`~cgfs.reference.compare` (SSIM, heatmaps), :mod:`~cgfs.reference.conformance`
(per-feature checks) and :mod:`~cgfs.reference.cli` (the subcommands).

Importing this package loads neither Mitsuba nor Dr.Jit.
"""
