"""The features: each one's metric, threshold, measure and where it applies, and the one skeleton around them.

:data:`FEATURES` is the registry, by name; :func:`check` runs one feature on
one scene (its timer, the not-applicable scenes with their reason, the
result).  A feature a scene's model cannot exercise (shadows without shadow
rays, reflections where nothing reflects, ...) is not applicable there.
"""

from __future__ import annotations

import math
import time

from cgfs.options import RenderOptions
from cgfs.scene import Scene

from .framework import (
    Feature,
    FeatureResult,
    Measurement,
    Renders,
    lit,
    unlit,
    unturned,
    variant,
    without_reflections,
    without_shadow_rays,
)
from .measures import (
    ACNE_DISAGREEMENT_MIN,
    FLAT_AGREEMENT_MIN,
    GEOMETRY_AGREEMENT_MIN,
    MASK_AGREEMENT_MIN,
    MATCHED_DEPTHS,
    MATCHED_SSIM_MIN,
    REFLECTION_DEPTHS,
    SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX,
    TERM_RELATIVE_DIFFERENCE_MAX,
    measure_camera,
    measure_epsilon_sweep,
    measure_flat_colors,
    measure_geometry,
    measure_lighting_terms,
    measure_matched,
    measure_physical,
    measure_reflections,
    measure_shadow_acne,
    measure_shadows,
)


def check(name: str, scene: Scene, options: RenderOptions, renders: Renders | None = None, **params) -> FeatureResult:
    """Check feature ``name`` on ``scene``: the one skeleton around every feature's measurement.

    ``renders`` shares images between the features of one scene; ``params``
    go to the feature's ``measure`` (for example ``spp`` for ``physical``).
    """
    feature = FEATURES[name]
    start = time.perf_counter()
    reason = feature.inapplicable(scene, options)
    if reason is not None:
        measurement, applicable = Measurement(math.nan, {"not_applicable": reason}), False
    else:
        measurement, applicable = feature.measure(renders or Renders(scene, options), **params), True
    return FeatureResult(
        feature.metric,
        measurement.value,
        feature.threshold,
        feature.comparison,
        time.perf_counter() - start,
        variant(),
        measurement.details,
        measurement.figures,
        measurement.requires,
        applicable,
    )


FEATURES = {
    feature.name: feature
    for feature in (
        Feature(
            "matched",
            f"min SSIM(cgfs, matched) over r = {', '.join(map(str, MATCHED_DEPTHS))} (r = 0 where nothing reflects)",
            MATCHED_SSIM_MIN,
            ">=",
            measure_matched,
        ),
        Feature(
            "shadows",
            "min over lights of the share of hit pixels where cgfs and Mitsuba agree on seeing the light",
            MASK_AGREEMENT_MIN,
            ">=",
            measure_shadows,
            without_shadow_rays,
        ),
        Feature(
            "shadow_acne",
            "min over interval conventions of the largest per-light mask disagreement at t_min = 0",
            ACNE_DISAGREEMENT_MIN,
            ">=",
            measure_shadow_acne,
            without_shadow_rays,
        ),
        Feature(
            "epsilon_sweep",
            "false shadow + false light share at epsilon 0.001 (the sweep must show acne at 0 and lost shadows at 0.5)",
            SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX,
            "<=",
            measure_epsilon_sweep,
            without_shadow_rays,
        ),
        Feature(
            "reflections",
            "min SSIM(cgfs, matched) over r = " + ", ".join(map(str, REFLECTION_DEPTHS)),
            MATCHED_SSIM_MIN,
            ">=",
            measure_reflections,
            without_reflections,
        ),
        Feature(
            "geometry",
            "share of pixels with the same sphere id and depth within 1e-3 (every difference must lie on a silhouette)",
            GEOMETRY_AGREEMENT_MIN,
            ">=",
            measure_geometry,
        ),
        Feature(
            "physical",
            "share of the modelling differences whose demonstration holds",
            1.0,
            ">=",
            measure_physical,
            unlit,
        ),
        Feature(
            "flat_colors",
            "share of pixels identical to Mitsuba's (every difference must lie on a silhouette)",
            FLAT_AGREEMENT_MIN,
            ">=",
            measure_flat_colors,
            lit,
        ),
        Feature(
            "lighting_terms",
            "largest median relative difference, diffuse light (3-1) and highlights alone (3-2), cgfs against matched",
            TERM_RELATIVE_DIFFERENCE_MAX,
            "<=",
            measure_lighting_terms,
            unlit,
        ),
        Feature(
            "camera",
            "min SSIM of the turned camera (cgfs, and Mitsuba's sensor) against the turned scene seen unturned",
            MATCHED_SSIM_MIN,
            ">=",
            measure_camera,
            unturned,
        ),
    )
}
