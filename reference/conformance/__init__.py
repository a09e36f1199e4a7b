"""Per-feature conformance of cgfs against Mitsuba 3, each with figures and a verdict.

A feature is a :class:`~.framework.Feature`: its metric, threshold and a
``measure`` function from the scene's :class:`~.framework.Renders` to a
:class:`~.framework.Measurement`.  :func:`~.features.check` is the one
skeleton around them (timer, not-applicable scenes, result);
:func:`~.run.run_conformance` runs every feature over a list of scenes and
writes ``conformance.json``, the figures and ``report.html``.
``docs/conformance.md`` documents that folder.

One concern per module: :mod:`.framework` (renders and results),
:mod:`.measures` (one function per feature), :mod:`.studies` (one function
per difference study), :mod:`.features` (the registry and its skeleton) and
:mod:`.run` (the whole run).  This package is their door.

Every image a scene's checks need is rendered once: :class:`Renders` keeps
each cgfs, matched and physical render by its scene and options, so the
shadows, acne, geometry and matched features share the matched r = 0 image,
and the reflections feature reuses the matched r = 0..3 images.

Features
--------
``matched``       SSIM of the matched reference against cgfs for r = 0..3.
``shadows``       per light, the primary hits that see it: cgfs's shadow rays
                  against Mitsuba's visibility queries, at epsilon 0.001.
``shadow_acne``   the same masks at ``t_min = 0`` (both interval conventions).
``epsilon_sweep`` both failure modes of the shadow epsilon, quantified.
``reflections``   r = 0..5 against the matched reference; convergence table.
``geometry``      primary-hit sphere ids and depths against Mitsuba's.
``physical``      stock Mitsuba: SSIM, and each modelling difference shown
                  (:mod:`.studies`).

And one check for each chapter's own feature:

``flat_colors``     chapter 2: the unlit image, pixel for pixel.
``lighting_terms``  chapter 3: the light without highlights (listing 3-1) and
                    the highlights alone (3-2), each against Mitsuba's.
``camera``          chapter 5: the turned camera sees what an unturned one at
                    the origin sees of the scene turned the other way.

A feature a scene's model cannot exercise (shadows without shadow rays,
reflections where nothing reflects, ...) is not applicable there, with the
reason.
"""

from .features import FEATURES, check
from .framework import CHAPTER_EPSILON, PHYSICAL_SPP, Feature, FeatureResult, Figure, Measurement, Renders
from .measures import EPSILON_SWEEP, MATCHED_DEPTHS, REFLECTION_DEPTHS
from .run import run_conformance
from .studies import STUDIES, Bound, DifferenceStudy, difference_studies, study

__all__ = [
    "CHAPTER_EPSILON", "EPSILON_SWEEP", "FEATURES", "MATCHED_DEPTHS", "PHYSICAL_SPP", "REFLECTION_DEPTHS", "STUDIES",
    "Bound", "DifferenceStudy", "Feature", "FeatureResult", "Figure", "Measurement", "Renders", "check",
    "difference_studies", "run_conformance", "study",
]  # fmt: skip
