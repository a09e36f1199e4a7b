"""Per-feature conformance of cgfs against Mitsuba 3, each with figures and a verdict.

A feature is a :class:`Feature`: its metric, threshold and a ``measure``
function from the scene's :class:`Renders` to a :class:`Measurement`.
:func:`check` is the one skeleton around them (timer, not-applicable
scenes, result); :func:`run_conformance` runs every feature over a list of
scenes and writes ``conformance.json``, the figures and ``report.html``.
``docs/conformance.md`` documents that folder.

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
                  (:func:`difference_studies`).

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

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cgfs import model
from cgfs.canvas import quantize
from cgfs.files import write_atomically
from cgfs.interval import Interval
from cgfs.options import Lighting, RenderOptions
from cgfs.rendering import render_canvas
from cgfs.scene import NO_SPECULAR, AmbientLight, DirectionalLight, PointLight, Scene

from . import chapter_queries, compare
from .schema import SCHEMA

#: The chapter's epsilon, at which cgfs and Mitsuba must agree.
CHAPTER_EPSILON = RenderOptions.shadow_epsilon
#: The epsilon sweep of the acne study.
EPSILON_SWEEP = (0.0, 1e-9, 1e-6, 1e-4, 1e-3, 1e-2, 1e-1, 0.5)
#: Thresholds, named once.
MATCHED_SSIM_MIN = 0.99
MASK_AGREEMENT_MIN = 0.999
ACNE_DISAGREEMENT_MIN = 0.01
GEOMETRY_AGREEMENT_MIN = 0.999
#: Largest false-shadow + false-light share tolerated at the chapter's epsilon.
#: What remains there is real: contact shadows closer than ``epsilon |L|`` to
#: their caster are lost (0.2% of the hit pixels in the shipped scenes).
SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX = 0.01
#: Relative depth tolerance: float32's t on the radius-5000 ground is good to ~5e-4.
DEPTH_RELATIVE_TOLERANCE = 1e-3
#: Share of pixels an unlit image must have exactly as Mitsuba's (the rest on silhouettes).
FLAT_AGREEMENT_MIN = 0.999
#: Largest median relative difference of a lighting term (diffuse, highlights) tolerated:
#: float32 normals and hit points put it near 1e-6; a wrong term is off by far more.
TERM_RELATIVE_DIFFERENCE_MAX = 1e-3
#: A pixel's highlight is compared where it is worth at least this many 8-bit levels.
HIGHLIGHT_LEVELS_MIN = 1.0
#: How far the sensor's matrix may be from the scene's rotation: float32's rounding of it.
SENSOR_MATRIX_TOLERANCE = 1e-6
#: Recursion depths of the matched and reflections features.
MATCHED_DEPTHS = (0, 1, 2, 3)
REFLECTION_DEPTHS = (0, 1, 2, 3, 4, 5)
#: Full scale (white) of the reflection-change heatmaps, in 8-bit levels.
CHANGE_HEAT_FULL_SCALE = 32
#: Samples per pixel of the physical feature.
PHYSICAL_SPP = 64

#: Colours of the mask figures, and the words the captions use for them.
MASK_LEGEND = "white: both see the light; grey: both blocked; red: only cgfs sees it; cyan: only Mitsuba sees it"
SWEEP_LEGEND = (
    "grey: agrees with exact visibility; red: acne (cgfs shadowed, truly lit); "
    "cyan: lost shadow (cgfs lit, truly shadowed)"
)
HEAT_LEGEND = "heat: black no difference, through red and yellow to white"


@dataclass(frozen=True)
class Figure:
    """An 8-bit RGB image of a check, and the caption that says how to read it."""

    image: np.ndarray
    caption: str


@dataclass
class Measurement:
    """What a feature's ``measure`` returns: the value, its evidence and any further conditions."""

    value: float
    details: dict
    figures: dict = field(default_factory=dict)  #: file stem -> :class:`Figure`
    requires: dict = field(default_factory=dict)  #: condition -> bool, all must hold


@dataclass
class FeatureResult:
    """The verdict on one feature of one scene.

    ``comparison`` says how ``value`` meets ``threshold``: ``">="`` or
    ``"<="``.  ``requires`` names further conditions that must all hold for
    a pass.  A feature the scene cannot exercise (shadows without a point or
    directional light) is not ``applicable`` and counts as passed, with the
    reason in ``details``.  ``figures`` maps a file stem to a
    :class:`Figure`; the runner writes them and records their paths.
    """

    metric: str
    value: float
    threshold: float
    comparison: str
    seconds: float
    variant: str
    details: dict = field(default_factory=dict)
    figures: dict = field(default_factory=dict)
    requires: dict = field(default_factory=dict)
    applicable: bool = True

    @property
    def passed(self) -> bool:
        if not self.applicable:
            return True
        if not math.isfinite(self.value) or not all(self.requires.values()):
            return False
        return self.value >= self.threshold if self.comparison == ">=" else self.value <= self.threshold


def _variant() -> str:
    import mitsuba as mi

    return mi.variant()


# ---- Every render of one scene, made once ----


class Renders:
    """The images and per-pixel answers the checks of one scene need, each computed once.

    ``cgfs(options)`` is the fast backend's 8-bit image, ``matched(options)``
    the matched reference, ``physical(options, ...)`` the stock render; each
    is kept by its scene and options.  ``queries`` holds cgfs's per-pixel
    decisions (:class:`~cgfs.reference.chapter_queries.ChapterQueries`).
    """

    def __init__(self, scene: Scene, options: RenderOptions):
        self.scene = scene
        self.options = options
        self.queries = chapter_queries.ChapterQueries(scene, options)
        self._kept = {}

    def at(self, recursion_depth: int, **changes) -> RenderOptions:
        """The scene's options at the chapter's epsilon and recursion depth ``r``, with ``changes``."""
        values = {"shadow_epsilon": CHAPTER_EPSILON, "reflection_epsilon": CHAPTER_EPSILON, **changes}
        return replace(self.options, recursion_depth=recursion_depth, **values)

    def _keep(self, key, make):
        if key not in self._kept:
            self._kept[key] = make()
        return self._kept[key]

    def cgfs_canvas(self, options: RenderOptions, scene: Scene | None = None) -> np.ndarray:
        """The fast backend's float canvas (cgfs units)."""
        scene = scene or self.scene
        return self._keep(("cgfs", scene, options), lambda: render_canvas(scene, options, backend="fast"))

    def cgfs(self, options: RenderOptions, scene: Scene | None = None) -> np.ndarray:
        """The fast backend's 8-bit image."""
        return quantize(self.cgfs_canvas(options, scene))

    def matched(self, options: RenderOptions, scene: Scene | None = None):
        from .matched import render_matched

        scene = scene or self.scene
        return self._keep(("matched", scene, options), lambda: render_matched(scene, options))

    def physical(
        self,
        options: RenderOptions,
        scene: Scene | None = None,
        spp: int = PHYSICAL_SPP,
        max_depth: int | None = None,
        jitter: bool = True,
    ):
        from .physical import render_physical

        scene = scene or self.scene
        key = ("physical", scene, options, spp, max_depth, jitter)
        return self._keep(key, lambda: render_physical(scene, options, spp=spp, max_depth=max_depth, jitter=jitter))


# ---- The features ----


@dataclass(frozen=True)
class Feature:
    """One checked feature: what is measured, how it must compare, and the measurement."""

    name: str
    metric: str
    threshold: float
    comparison: str
    measure: Callable[..., Measurement]
    #: ``(scene, options)`` -> why the feature cannot be checked there, or ``None`` where it can
    inapplicable: Callable[[Scene, RenderOptions], str | None] = lambda scene, options: None


def _without_shadow_rays(scene: Scene, options: RenderOptions) -> str | None:
    if not model.shadows(options):
        return "the scene's model checks no shadows (chapter 2 or 3): no shadow rays to compare"
    if not scene.spheres or all(isinstance(light, AmbientLight) for light in scene.lights):
        return "the scene has no point or directional light (or no sphere): no shadow rays to compare"
    return None


def _without_reflections(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is Lighting.NONE or not any(sphere.reflective > 0 for sphere in scene.spheres):
        return "nothing in the scene's model reflects: every recursion limit gives the same image"
    return None


def _unlit(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is Lighting.NONE or not scene.lights:
        return "the scene's model is unlit (chapter 2): there is no light transport to compare"
    return None


def _lit(scene: Scene, options: RenderOptions) -> str | None:
    if options.lighting is not Lighting.NONE:
        return "the scene's model is lit: its flat colours are not chapter 2's"
    return None


def _unturned(scene: Scene, options: RenderOptions) -> str | None:
    if not model.rotated(scene):
        return "the scene's camera is not turned (no [camera] rotation)"
    return None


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
        _variant(),
        measurement.details,
        measurement.figures,
        measurement.requires,
        applicable,
    )


def _side_by_side(ours: np.ndarray, theirs: np.ndarray) -> np.ndarray:
    """Two 8-bit images and the heat map of their difference, as one figure."""
    return compare.panels([ours, theirs, compare.difference_heatmap(ours, theirs)])


def _share(mask: np.ndarray, where: np.ndarray, empty: float) -> float:
    """The share of ``where``'s pixels in ``mask`` (``empty`` when ``where`` holds none)."""
    return float(mask[where].mean()) if where.any() else empty


# ---- matched: SSIM for r = 0..3 ----


def measure_matched(renders: Renders) -> Measurement:
    """Matched-mode SSIM against cgfs at epsilon 0.001, per recursion depth; the residual located.

    Where nothing reflects every recursion depth gives the same image, and r = 0 alone is compared.
    """
    queries = renders.queries
    ids, _ = queries.primary_hits()
    edges = chapter_queries.silhouette_pixels(ids)  # where residuals are expected, the same for every r
    shadow_edges = np.zeros(ids.shape, dtype=bool)
    if model.shadows(renders.options):
        shadow_edges = _shadow_edges(queries.light_visibility(CHAPTER_EPSILON), ids.shape) & ~edges
    per_depth, figures = {}, {}
    depths = MATCHED_DEPTHS if _without_reflections(renders.scene, renders.options) is None else MATCHED_DEPTHS[:1]
    for r in depths:
        ours = renders.cgfs(renders.at(r))
        reference = renders.matched(renders.at(r))
        theirs = reference.pixels
        result = compare.compare_images(ours, theirs, ("cgfs", "matched"))
        differing = np.abs(ours.astype(int) - theirs.astype(int)).max(axis=2) > 0
        per_depth[str(r)] = {
            **result.summary(),
            "differing_pixels": int(differing.sum()),
            "differing_on_silhouettes": _share(edges, differing, 1.0),
            "differing_on_shadow_edges_elsewhere": _share(shadow_edges, differing, 0.0),
            "render_seconds": reference.seconds,
        }
        figures[f"r{r}"] = Figure(
            _side_by_side(ours, theirs),
            f"r = {r}: SSIM {result.ssim:.4f}; pixels that differ: {per_depth[str(r)]['differing_pixels']} "
            f"({100 * result.share_differing:.3g} %), {per_depth[str(r)]['differing_on_silhouettes']:.0%} of them on "
            f"silhouettes; white in the heat map = {result.max_abs_difference} levels.",
        )
    value = min(entry["ssim"] for entry in per_depth.values())
    panels = f"cgfs (left), the matched reference (middle), |difference| (right; {HEAT_LEGEND} = the largest)"
    return Measurement(value, {"per_recursion_depth": per_depth, "figure_panels": panels}, figures)


def _shadow_edges(visibility: dict, shape) -> np.ndarray:
    """Pixels next to a change of any light's visibility (the edges of cast shadows)."""
    code = np.zeros(shape, dtype=int)
    for bit, mask in enumerate(visibility.values()):
        code |= mask.astype(int) << bit
    return chapter_queries.silhouette_pixels(code)


# ---- shadows: per light, cgfs shadow rays against Mitsuba visibility ----


def _mask_agreement(queries, cgfs_visible: dict, reference, what: str) -> tuple[dict, dict]:
    """Per light: agreement share over pixels where both hit the same sphere, and a figure."""
    ids, _ = queries.primary_hits()
    same = (ids >= 0) & (ids == reference.sphere_index)
    table, figures = {}, {}
    for j, ours in cgfs_visible.items():
        theirs = reference.sees_light[j]
        agree = ours == theirs
        table[str(j)] = {
            "agreement": float(agree[same].mean()) if same.any() else float("nan"),
            "pixels": int(same.sum()),
            "cgfs_lit_mitsuba_blocked": int((ours & ~theirs & same).sum()),
            "cgfs_blocked_mitsuba_lit": int((~ours & theirs & same).sum()),
        }
        figures[f"light_{j}"] = Figure(
            compare.mask_agreement_image(ours, theirs, same),
            f"Light {j}, {what}: agreement {100 * table[str(j)]['agreement']:.4g} %.",
        )
    return table, figures


def measure_shadows(renders: Renders) -> Measurement:
    """Per light, the mask of primary hits that see it: cgfs against Mitsuba, at epsilon 0.001."""
    reference = renders.matched(renders.at(0))
    ours = renders.queries.light_visibility(CHAPTER_EPSILON)
    table, figures = _mask_agreement(renders.queries, ours, reference, "epsilon 0.001")
    value = min((entry["agreement"] for entry in table.values()), default=1.0)
    return Measurement(value, {"per_light": table, "figure_colours": MASK_LEGEND}, figures)


# ---- shadow acne at t_min = 0 ----


def measure_shadow_acne(renders: Renders) -> Measurement:
    """At ``t_min = 0`` cgfs's masks must disagree with Mitsuba's on a large share: acne, detected."""
    reference = renders.matched(renders.at(0))
    details, figures, shares, images = {}, {}, [], {}
    for interval in (Interval.CLOSED, Interval.OPEN):
        ours = renders.queries.light_visibility(0.0, interval)
        table, masks = _mask_agreement(renders.queries, ours, reference, f"t_min = 0, {interval.value} interval")
        worst = max((1.0 - entry["agreement"] for entry in table.values()), default=0.0)
        shares.append(worst)
        images[interval.value] = renders.cgfs(renders.at(0, shadow_epsilon=0.0, interval=interval))
        details[interval.value] = {"per_light": table, "max_disagreement": worst}
        figures.update({f"{interval.value}_{name}": figure for name, figure in masks.items()})
    differ = np.any(images["open"] != images["closed"], axis=2)
    details["image_pixels_differing_open_vs_closed"] = float(differ.mean())
    details["figure_colours"] = MASK_LEGEND
    figures["renders_closed_open"] = Figure(
        compare.panels([images["closed"], images["open"], compare.mask_image(differ)]),
        "cgfs rendered at t_min = 0: the closed interval t_min <= t (left), the open one t_min < t (middle), and in "
        f"white the pixels where they differ ({100 * differ.mean():.3g} %). The speckle is acne: points that shadow "
        "themselves.",
    )
    return Measurement(min(shares), details, figures)


# ---- epsilon sweep: acne at the small end, detached shadows at the large end ----


def measure_epsilon_sweep(renders: Renders) -> Measurement:
    """cgfs's masks for each shadow epsilon against exact visibility (Mitsuba, own sphere excluded, t_min = 0).

    ``false_shadow`` (cgfs blocked, truly lit) is acne; ``false_light``
    (cgfs lit, truly blocked) is a shadow detached from its caster or a lost
    contact shadow.  The verdict: at the chapter's 0.001 both together stay
    below :data:`SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX`, while the ends of the
    sweep show each failure.
    """
    truth = renders.matched(renders.at(0, shadow_epsilon=0.0))
    ids, _ = renders.queries.primary_hits()
    same = (ids >= 0) & (ids == truth.sphere_index)
    total = max(int(same.sum()), 1)
    rows, figures = [], {}
    for i, eps in enumerate(EPSILON_SWEEP):
        ours = renders.queries.light_visibility(eps)
        false_shadow = np.zeros(ids.shape, dtype=bool)
        false_light = np.zeros(ids.shape, dtype=bool)
        for j, mask in ours.items():
            false_shadow |= same & ~mask & truth.sees_light[j]
            false_light |= same & mask & ~truth.sees_light[j]
        row = {
            "epsilon": eps,
            "false_shadow": float(false_shadow.sum() / total),
            "false_light": float(false_light.sum() / total),
        }
        rows.append(row)
        panel = np.zeros(ids.shape + (3,), dtype=np.uint8)
        panel[same] = (60, 60, 60)
        panel[false_shadow] = (255, 0, 0)
        panel[false_light] = (0, 255, 255)
        figures[f"eps{i}"] = Figure(
            panel,
            f"epsilon = {eps:g}: acne {100 * row['false_shadow']:.3g} %, "
            f"lost shadows {100 * row['false_light']:.3g} %.",
        )
    at_chapter = next(row for row in rows if row["epsilon"] == CHAPTER_EPSILON)
    details = {
        "table": rows,
        "acne_at_small_end": rows[0]["false_shadow"] > ACNE_DISAGREEMENT_MIN,
        "detached_at_large_end": rows[-1]["false_light"] > at_chapter["false_light"],
        "figure_panels": f"one per epsilon, in table order; {SWEEP_LEGEND}",
    }
    requires = {key: details[key] for key in ("acne_at_small_end", "detached_at_large_end")}
    return Measurement(at_chapter["false_shadow"] + at_chapter["false_light"], details, figures, requires)


# ---- reflections: r = 0..5 and the convergence table ----


def measure_reflections(renders: Renders) -> Measurement:
    """SSIM per r against the matched reference, and how much each extra level changes the cgfs image."""
    ssims, ours_by_r, figures = {}, {}, {}
    for r in REFLECTION_DEPTHS:
        ours_by_r[r] = renders.cgfs(renders.at(r))
        ssims[str(r)] = compare.ssim(ours_by_r[r], renders.matched(renders.at(r)).pixels)
        figures[f"cgfs_r{r}"] = Figure(ours_by_r[r], f"cgfs at r = {r} (SSIM against matched {ssims[str(r)]:.4f}).")
    convergence = []
    for r in REFLECTION_DEPTHS[:-1]:
        a, b = ours_by_r[r], ours_by_r[r + 1]
        difference = np.abs(a.astype(int) - b.astype(int))
        row = {
            "from": r,
            "to": r + 1,
            "mean_abs_difference": float(difference.mean()),
            "max_abs_difference": int(difference.max()),
            "share_pixels_changed": float(np.mean(difference.max(axis=2) > 0)),
            "ssim": compare.ssim(a, b),
        }
        convergence.append(row)
        figures[f"change_r{r}_r{r + 1}"] = Figure(
            compare.difference_heatmap(a, b, full_scale=CHANGE_HEAT_FULL_SCALE),
            f"r = {r} to {r + 1}: {100 * row['share_pixels_changed']:.3g} % of the pixels change, by at most "
            f"{row['max_abs_difference']} levels.",
        )
    beyond_three = [row for row in convergence if row["from"] >= 3]
    details = {
        "ssim_per_recursion_depth": ssims,
        "convergence": convergence,
        "beyond_r3_max_abs_difference": max((row["max_abs_difference"] for row in beyond_three), default=0),
        "beyond_r3_mean_abs_difference": max((row["mean_abs_difference"] for row in beyond_three), default=0.0),
        "heatmap_full_scale": CHANGE_HEAT_FULL_SCALE,
        "figure_panels": f"cgfs at each r, then what each further level changes ({HEAT_LEGEND} = "
        f"{CHANGE_HEAT_FULL_SCALE} levels or more)",
    }
    return Measurement(min(ssims.values()), details, figures)


# ---- geometry: primary-hit ids and depths ----


def measure_geometry(renders: Renders) -> Measurement:
    """Primary-hit sphere ids and ``t`` against Mitsuba's own (float32) hits; differences on silhouettes only."""
    reference = renders.matched(renders.at(0))
    ids, t = renders.queries.primary_hits()
    same_id = ids == reference.sphere_index
    both = same_id & (ids >= 0)
    relative = np.zeros(ids.shape)
    relative[both] = np.abs(reference.depth[both] - t[both]) / t[both]
    depth_ok = same_id & (~both | (relative <= DEPTH_RELATIVE_TOLERANCE))
    disagree = ~depth_ok
    edges = chapter_queries.silhouette_pixels(ids)
    on_silhouettes = _share(edges, disagree, 1.0)
    image = np.zeros(ids.shape + (3,), dtype=np.uint8)
    image[~same_id] = (255, 0, 0)
    image[same_id & ~depth_ok] = (255, 255, 0)
    image[edges & ~disagree] = (50, 50, 90)
    details = {
        "id_agreement": float(same_id.mean()),
        "depth_agreement_where_same_hit": _share(relative <= DEPTH_RELATIVE_TOLERANCE, both, 1.0),
        "max_relative_depth_error": float(relative[both].max()) if both.any() else 0.0,
        "differences_on_silhouettes": on_silhouettes,
        "figure_colours": "red id differs, yellow depth differs, blue silhouettes that agree",
    }
    figure = Figure(
        image,
        "Primary hits, cgfs against Mitsuba: red where the sphere differs, yellow where the depth differs by more "
        f"than {DEPTH_RELATIVE_TOLERANCE:g} (relative), dark blue the silhouettes where both agree. "
        f"Pixels that differ: {int(disagree.sum())}, {on_silhouettes:.0%} of them on silhouettes.",
    )
    return Measurement(
        float(depth_ok.mean()),
        details,
        {"differences": figure},
        {"differences_only_on_silhouettes": on_silhouettes == 1.0},
    )


# ---- flat_colors (chapter 2): the unlit image, pixel for pixel ----


def measure_flat_colors(renders: Renders) -> Measurement:
    """Chapter 2's TraceRay returns the sphere's colour: Mitsuba's image must be cgfs's, off the silhouettes."""
    options = renders.at(0)
    ours, reference = renders.cgfs(options), renders.matched(options)
    theirs = reference.pixels
    ids, _ = renders.queries.primary_hits()
    edges = chapter_queries.silhouette_pixels(ids)
    same = (ours == theirs).all(axis=2)
    palette = {tuple(quantize(np.array(c, dtype=np.float64))) for c in (renders.scene.background,)}
    palette |= {tuple(quantize(np.array(s.color, dtype=np.float64))) for s in renders.scene.spheres}
    colours = {tuple(int(c) for c in pixel) for pixel in theirs.reshape(-1, 3)}
    details = {
        "pixels_identical": float(same.mean()),
        "pixels_differing": int((~same).sum()),
        "differing_on_silhouettes": _share(edges, ~same, 1.0),
        "mitsuba_colours": len(colours),
        "figure_panels": f"cgfs (left), the matched reference (middle), |difference| (right; {HEAT_LEGEND})",
    }
    figure = Figure(
        _side_by_side(ours, theirs),
        f"Unlit: {100 * same.mean():.4g} % of the pixels are identical; {int((~same).sum())} differ, "
        f"{details['differing_on_silhouettes']:.0%} of them on silhouettes.",
    )
    requires = {
        "differences_only_on_silhouettes": details["differing_on_silhouettes"] == 1.0,
        "only_the_scene_s_colours": colours <= {tuple(int(c) for c in p) for p in palette},
    }
    return Measurement(float(same.mean()), details, {"images": figure}, requires)


# ---- lighting_terms (chapter 3): diffuse light and highlights, each on its own ----


def _term_difference(ours: np.ndarray, theirs: np.ndarray, where: np.ndarray, floor: float) -> dict:
    """Relative difference ``|theirs - ours| / max(ours, floor)`` over ``where``: median, 99th percentile, count."""
    relative = np.abs(theirs[where] - ours[where]) / np.maximum(ours[where], floor)
    if relative.size == 0:
        return {"pixels": 0, "median": math.nan, "p99": math.nan}
    return {
        "pixels": int(relative.size),
        "median": float(np.median(relative)),
        "p99": float(np.percentile(relative, 99)),
    }


def measure_lighting_terms(renders: Renders) -> Measurement:
    """ComputeLighting's terms one by one: the light without highlights (3-1) and the highlights alone (3-2).

    Both models are rendered by cgfs and by the matched reference at r = 0;
    the highlight term is the specular render minus the diffuse one.  They
    are compared on the pixels where both hit the same sphere, off its
    silhouette (channel maximum, cgfs units).
    """
    diffuse_options = renders.at(0, lighting=Lighting.DIFFUSE)
    specular_options = renders.at(0, lighting=Lighting.SPECULAR)
    ours_diffuse = renders.cgfs_canvas(diffuse_options).max(axis=2)
    ours_specular = renders.cgfs_canvas(specular_options).max(axis=2)
    reference_diffuse = renders.matched(diffuse_options)
    theirs_diffuse = reference_diffuse.canvas.max(axis=2)
    theirs_specular = renders.matched(specular_options).canvas.max(axis=2)
    ids, _ = renders.queries.primary_hits()
    compared = (ids >= 0) & (ids == reference_diffuse.sphere_index) & ~chapter_queries.silhouette_pixels(ids)
    ours_highlight, theirs_highlight = ours_specular - ours_diffuse, theirs_specular - theirs_diffuse
    terms = {"diffuse": _term_difference(ours_diffuse, theirs_diffuse, compared, 1.0)}
    highlights = compared & (ours_highlight >= HIGHLIGHT_LEVELS_MIN)
    if any(sphere.specular != NO_SPECULAR for sphere in renders.scene.spheres):
        terms["specular"] = _term_difference(ours_highlight, theirs_highlight, highlights, HIGHLIGHT_LEVELS_MIN)

    def grey(values):
        return quantize(np.repeat(values[:, :, None], 3, axis=2))

    figures = {
        "diffuse": Figure(
            _side_by_side(grey(ours_diffuse), grey(theirs_diffuse)),
            f"Without highlights (listing 3-1), brightest channel: cgfs, matched, |difference|. Median relative "
            f"difference {terms['diffuse']['median']:.2g} over {terms['diffuse']['pixels']} pixels.",
        )
    }
    if "specular" in terms:
        boost = 255.0 / max(float(ours_highlight.max()), 1.0)  # the highlights alone are faint: full scale
        figures["specular"] = Figure(
            _side_by_side(grey(boost * ours_highlight), grey(boost * theirs_highlight)),
            f"The highlights alone (specular minus diffuse render), scaled to full brightness: cgfs, matched, "
            f"|difference|. Median relative difference {terms['specular']['median']:.2g} over "
            f"{terms['specular']['pixels']} pixels of at least {HIGHLIGHT_LEVELS_MIN:g} level.",
        )
    details = {
        "terms": terms,
        "figure_panels": f"cgfs (left), the matched reference (middle), |difference| (right; {HEAT_LEGEND})",
    }
    medians = [term["median"] for term in terms.values()]
    return Measurement(max(medians), details, figures, {"terms_compared": all(t["pixels"] > 0 for t in terms.values())})


# ---- camera (chapter 5): the turned camera against the turned scene ----


def measure_camera(renders: Renders) -> Measurement:
    """Listing 5-1's camera sees what chapter 2's camera sees of the scene in the camera's frame.

    Three images at the scene's recursion limit: cgfs with the turned camera,
    the matched reference with the sensor carrying the scene's matrix, and
    the matched reference of :func:`cgfs.model.camera_frame` (camera at the
    origin, looking along +z, the scene moved and turned by the inverse).
    Also: the sensor Mitsuba built holds the matrix as written.
    """
    scene = renders.scene
    options = renders.at(renders.options.recursion_depth)
    ours = renders.cgfs(options)
    sensor = renders.matched(options)
    framed = renders.matched(options, model.camera_frame(scene))
    rotation = np.array(scene.camera_rotation, dtype=np.float64)
    # Mitsuba's to_world is translate(O) R scale(-1, 1, 1): undo the mirror to read R back.
    held = sensor.sensor_to_world[:3, :3] @ np.diag([-1.0, 1.0, 1.0])
    turned = {"cgfs_vs_framed": ours, "sensor_vs_framed": sensor.pixels}
    ssims = {name: compare.ssim(image, framed.pixels) for name, image in turned.items()}
    differing = {name: int((image != framed.pixels).any(axis=2).sum()) for name, image in turned.items()}
    details = {
        "ssim": ssims,
        "pixels_differing": differing,
        "rotation": rotation.tolist(),
        "deviation_from_orthonormal": float(np.abs(rotation @ rotation.T - np.eye(3)).max()),
        "sensor_matrix_error": float(np.abs(held - rotation).max()),
        "camera_position": list(scene.camera_position),
        "figure_panels": f"the turned camera (left), the turned scene (middle), |difference| (right; {HEAT_LEGEND})",
    }
    labels = {
        "cgfs_vs_framed": "cgfs's turned camera (listing 5-1)",
        "sensor_vs_framed": "Mitsuba's sensor, carrying the matrix,",
    }
    figures = {
        name: Figure(
            _side_by_side(image, framed.pixels),
            f"{labels[name]} against the unturned camera's view of the turned scene (matched): SSIM "
            f"{ssims[name]:.4f}, {differing[name]} pixels differ.",
        )
        for name, image in turned.items()
    }
    requires = {"sensor_holds_the_matrix_as_written": details["sensor_matrix_error"] <= SENSOR_MATRIX_TOLERANCE}
    return Measurement(min(ssims.values()), details, figures, requires)


# ---- physical: stock Mitsuba, and each difference isolated ----


#: The physical studies' bounds and pixel levels, named once: each study's verdict and the words
#: that state what it expects are both made from these (:class:`Bound`).
STUDY_TOLERANCE = 1e-3  #: falloff, 1/pi and Phong residuals
STUDY_LIT_LEVELS_MIN = 20.0  #: a pixel counts as lit from this many 8-bit levels (matched, cgfs units)
STUDY_HIGHLIGHT_LEVELS_MIN = 8.0  #: the Phong study's highlights: worth at least this many levels
STUDY_HIT_LEVELS_MIN = 1.0  #: the ambient study's hit pixels: brighter than this
OCCLUDED_AMBIENT_MAX = 0.7  #: the 5th percentile of physical / matched ambient lies below ...
AMBIENT_NEVER_ABOVE = 1.1  #: ... and its 99th percentile below this: occlusion only ever takes light away
INDIRECT_GAIN_MIN = 0.01  #: interreflection brightens the matte scene by more than this


@dataclass(frozen=True)
class Bound:
    """What a study's measurement must be: below, above, or within ``tolerance`` of ``around``.

    The verdict (:meth:`holds`) and the words (:meth:`text`) come from the
    same numbers.  A NaN (nothing to measure) never holds.
    """

    below: float | None = None
    above: float | None = None
    around: float | None = None  #: with ``tolerance``: ``|value - around| < tolerance``
    tolerance: float | None = None

    def holds(self, value: float) -> bool:
        if self.around is not None:
            return bool(abs(value - self.around) < self.tolerance)
        return bool((self.below is None or value < self.below) and (self.above is None or value > self.above))

    def text(self) -> str:
        if self.around is not None:
            return f"{self.around:g} +- {self.tolerance:g}"
        limits = (("<", self.below), (">", self.above))
        return " and ".join(f"{sign} {bound:g}" for sign, bound in limits if bound is not None)


@dataclass(frozen=True)
class DifferenceStudy:
    """One way the chapter's model departs from light transport, shown.

    Attributes
    ----------
    name : str
        Short identifier (``falloff``, ``one_over_pi``, ``phong_lobe``,
        ``ambient_occlusion``, ``indirect_light``).
    claim : str
        What the study demonstrates, in one sentence.
    metric : str
        What ``value`` measures.
    value : float
        The measurement.
    bound : Bound
        What ``value`` must be if the claim holds.
    left, right : ndarray
        The two float canvases compared (cgfs units); ``left`` is the
        chapter's model (matched mode) or the simpler physical render,
        ``right`` the physical one.
    panels : str
        What ``left`` and ``right`` are, for the figure's caption.
    also : tuple
        Further conditions, ``(what, value, Bound)`` each, that must hold too.
    note : str
        Words added to what is expected (for example what the value would be otherwise).
    """

    name: str
    claim: str
    metric: str
    value: float
    bound: Bound
    left: np.ndarray
    right: np.ndarray
    panels: str = ""
    also: tuple = ()
    note: str = ""

    @property
    def holds(self) -> bool:
        return self.bound.holds(self.value) and all(bound.holds(value) for _, value, bound in self.also)

    @property
    def expected(self) -> str:
        parts = [self.bound.text()] + [f"{what} {value:.3f} {bound.text()}" for what, value, bound in self.also]
        return "; ".join(parts) + (f" {self.note}" if self.note else "")

    def record(self) -> dict:
        """The study as ``conformance.json`` holds it."""
        return {
            "claim": self.claim,
            "metric": self.metric,
            "value": self.value,
            "expected": self.expected,
            "holds": self.holds,
        }


def _only(scene: Scene, *kinds, specular: bool = False, reflective: bool = False) -> Scene:
    """``scene`` with only lights of ``kinds``, and optionally no highlights or mirrors."""
    spheres = tuple(
        replace(s, specular=s.specular if specular else -1.0, reflective=s.reflective if reflective else 0.0)
        for s in scene.spheres
    )
    lights = tuple(light for light in scene.lights if isinstance(light, kinds))
    return replace(scene, spheres=spheres, lights=lights)


def _median_or_nan(values: np.ndarray) -> float:
    return float(np.median(values)) if values.size else math.nan


def difference_studies(renders: Renders, spp: int = PHYSICAL_SPP) -> list[DifferenceStudy]:
    """Isolate each difference between the chapter's model and the physical render.

    Every study renders a reduced version of the scene twice, so that exactly
    one difference separates the two images, and measures it:

    ``falloff``
        Point light only, matte, no mirrors.  Physical / matched must equal
        ``1 / d^2`` (``d`` the distance to the light), pixel by pixel.
    ``one_over_pi``
        Directional light only, matte.  With ``E = pi i`` the physical
        render equals the chapter's; with ``E = i`` it is ``1/pi`` of it.
    ``phong_lobe``
        Directional light only, with highlights in the matched mode: inside
        the highlights the difference is the Phong term, which no stock BSDF
        has.  (Only where some sphere has a highlight.)
    ``ambient_occlusion``
        Ambient only, matte.  The chapter adds it everywhere; the constant
        environment reaches a point only through the unoccluded part of its
        hemisphere, so the ratio is below 1 near contacts and under spheres.
    ``indirect_light``
        All lights, matte, physical with ``max_depth = 2`` (direct light
        only) against ``max_depth = 5``: the difference is interreflection.

    Every study compares chapter 4's lit model, shadows on, with stock
    Mitsuba (which always has shadows), whatever model the scene asks for.
    """
    scene = renders.scene
    opts0 = replace(renders.options, recursion_depth=0, lighting=Lighting.SPECULAR, shadows=True)
    black = (0.0, 0.0, 0.0)
    studies = []

    def exact_physical(reduced):
        return renders.physical(opts0, reduced, spp=1, max_depth=2, jitter=False).canvas

    def brightest(canvas):
        return canvas.max(axis=2)

    # ---- Falloff: the point light's 1 / d^2 ----
    point_lights = [light for light in scene.lights if isinstance(light, PointLight)]
    if point_lights:
        reduced = replace(_only(scene, PointLight), lights=(point_lights[0],), background=black)
        matched, physical = renders.matched(opts0, reduced), exact_physical(reduced)
        P = _primary_points(scene, opts0, matched.depth)
        d2 = np.sum((P - np.asarray(point_lights[0].position)) ** 2, axis=2)
        lit = (matched.sphere_index >= 0) & (brightest(matched.canvas) > STUDY_LIT_LEVELS_MIN)
        ratio = brightest(physical)[lit] / brightest(matched.canvas)[lit]
        studies.append(DifferenceStudy(
            "falloff",
            "a Mitsuba point light dims as 1/d^2; the chapter's does not dim at all",
            "median |physical/matched * d^2 - 1| over lit pixels",
            _median_or_nan(np.abs(ratio * d2[lit] - 1.0)),
            Bound(below=STUDY_TOLERANCE),
            matched.canvas,
            physical,
            "the first point light alone, matte: the chapter's model (matched) | stock Mitsuba",
        ))

    directional = replace(_only(scene, DirectionalLight), background=black)
    if any(isinstance(light, DirectionalLight) for light in scene.lights):
        # ---- 1/pi: E = pi i cancels the Lambertian 1/pi ----
        matched, physical = renders.matched(opts0, directional), exact_physical(directional)
        lit = (matched.sphere_index >= 0) & (brightest(matched.canvas) > STUDY_LIT_LEVELS_MIN)
        studies.append(DifferenceStudy(
            "one_over_pi",
            "a diffuse BSDF returns rho/pi; with irradiance E = pi i the physical render equals the chapter's",
            "median physical/matched over lit pixels (E = pi i)",
            _median_or_nan(brightest(physical)[lit] / brightest(matched.canvas)[lit]),
            Bound(around=1.0, tolerance=STUDY_TOLERANCE),
            physical / np.pi,
            physical,  # what E = i (no pi) would give: linear in E
            "directional light alone, matte: stock Mitsuba with E = i | with E = pi i",
            note="(E = i would give 1/pi = 0.318)",
        ))

        # ---- Phong lobe: no stock counterpart ----
        if any(sphere.specular != NO_SPECULAR for sphere in scene.spheres):
            with_phong = replace(_only(scene, DirectionalLight, specular=True), background=black)
            matched_phong = renders.matched(opts0, with_phong)
            phong_term = brightest(matched_phong.canvas - matched.canvas)
            unexplained = brightest(matched_phong.canvas - physical) - phong_term
            highlight = phong_term > STUDY_HIGHLIGHT_LEVELS_MIN
            studies.append(DifferenceStudy(
                "phong_lobe",
                "the chapter's highlight has no stock BSDF: in the highlights, "
                "matched minus physical is the Phong term",
                "median |(matched - physical) - Phong term| / Phong term over highlight pixels",
                _median_or_nan(np.abs(unexplained[highlight]) / phong_term[highlight]),
                Bound(below=STUDY_TOLERANCE),
                matched_phong.canvas,
                physical,
                "directional light alone: the chapter's model with highlights | stock Mitsuba (no highlight)",
            ))

    # ---- Ambient: added everywhere vs occlusion-weighted ----
    if any(isinstance(light, AmbientLight) for light in scene.lights):
        # The sky: escaping rays see the environment in Mitsuba, so let the
        # matched render's background be that radiance too; the figure then
        # shows occlusion alone.
        sky = min(255.0, 255.0 * sum(light.intensity for light in scene.lights if isinstance(light, AmbientLight)))
        reduced = replace(_only(scene, AmbientLight), background=(sky, sky, sky))
        matched = renders.matched(opts0, reduced)
        physical = renders.physical(opts0, reduced, spp=spp, max_depth=2).canvas
        hit = (matched.sphere_index >= 0) & (brightest(matched.canvas) > STUDY_HIT_LEVELS_MIN)
        ratio = brightest(physical)[hit] / brightest(matched.canvas)[hit]
        low, high = np.percentile(ratio, [5, 99]) if hit.any() else (math.nan, math.nan)
        studies.append(DifferenceStudy(
            "ambient_occlusion",
            "a constant environment lights a point only through its unoccluded hemisphere",
            "5th percentile of physical/matched over hit pixels (99th in the expectation)",
            float(low),
            Bound(below=OCCLUDED_AMBIENT_MAX),
            matched.canvas,
            physical,
            "ambient light alone: the chapter's model (everywhere) | stock Mitsuba (occluded)",
            also=(("its 99th percentile", float(high), Bound(below=AMBIENT_NEVER_ABOVE)),),
            note="(contacts and undersides are occluded; occlusion never adds light)",
        ))

    # ---- Indirect light: interreflection between matte spheres ----
    reduced = _only(scene, AmbientLight, PointLight, DirectionalLight)
    direct = renders.physical(opts0, reduced, spp=spp, max_depth=2).canvas
    bounced = renders.physical(opts0, reduced, spp=spp, max_depth=5).canvas
    studies.append(DifferenceStudy(
        "indirect_light",
        "light bounces between surfaces; the chapter counts only direct light (and ambient for the rest)",
        "mean brightness gain from max_depth 2 to 5",
        float(np.mean(bounced) / max(np.mean(direct), 1e-9) - 1.0),
        Bound(above=INDIRECT_GAIN_MIN),
        direct,
        bounced,
        "all lights, matte, stock Mitsuba: direct light only (max_depth 2) | with interreflection (max_depth 5)",
    ))
    return studies


def _primary_points(scene: Scene, options: RenderOptions, depth: np.ndarray) -> np.ndarray:
    """Primary hit points ``O + t D`` (float64), ``(H, W, 3)``, from CanvasToViewport and ``t``."""
    D = chapter_queries.canvas_directions(scene, options)
    t = np.where(np.isfinite(depth), depth, 0.0)
    return np.asarray(scene.camera_position) + t[:, :, None] * D


def measure_physical(renders: Renders, spp: int = PHYSICAL_SPP) -> Measurement:
    """Stock-plugin SSIM (reported) and the modelling differences, each demonstrated and measured."""
    options = renders.options
    ours = renders.cgfs(options)
    physical = renders.physical(options, spp=spp)
    theirs = physical.pixels
    studies = difference_studies(renders, spp=spp)
    ssim_vs_cgfs = compare.ssim(ours, theirs)
    figures = {
        "cgfs_physical": Figure(
            _side_by_side(ours, theirs),
            f"cgfs (left) and stock Mitsuba, path tracing with max_depth {options.recursion_depth + 2} at {spp} spp "
            f"(middle), and |difference| (right). SSIM {ssim_vs_cgfs:.3f}: the chapter's model is not physics.",
        )
    }
    table = {}
    for study in studies:
        left, right = quantize(study.left), quantize(study.right)
        figures[study.name] = Figure(
            _side_by_side(left, right),
            f"{study.panels}, and |difference|. {study.claim[0].upper()}{study.claim[1:]}.",
        )
        table[study.name] = study.record()
    details = {
        "ssim_vs_cgfs": ssim_vs_cgfs,
        "spp": spp,
        "max_depth": options.recursion_depth + 2,
        "render_seconds": physical.seconds,
        "ambient": "constant environment (escaping rays see it, not the scene background)",
        "differences": table,
    }
    return Measurement(sum(study.holds for study in studies) / max(len(studies), 1), details, figures)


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
            _without_shadow_rays,
        ),
        Feature(
            "shadow_acne",
            "min over interval conventions of the largest per-light mask disagreement at t_min = 0",
            ACNE_DISAGREEMENT_MIN,
            ">=",
            measure_shadow_acne,
            _without_shadow_rays,
        ),
        Feature(
            "epsilon_sweep",
            "false shadow + false light share at epsilon 0.001 (the sweep must show acne at 0 and lost shadows at 0.5)",
            SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX,
            "<=",
            measure_epsilon_sweep,
            _without_shadow_rays,
        ),
        Feature(
            "reflections",
            "min SSIM(cgfs, matched) over r = " + ", ".join(map(str, REFLECTION_DEPTHS)),
            MATCHED_SSIM_MIN,
            ">=",
            measure_reflections,
            _without_reflections,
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
            _unlit,
        ),
        Feature(
            "flat_colors",
            "share of pixels identical to Mitsuba's (every difference must lie on a silhouette)",
            FLAT_AGREEMENT_MIN,
            ">=",
            measure_flat_colors,
            _lit,
        ),
        Feature(
            "lighting_terms",
            "largest median relative difference, diffuse light (3-1) and highlights alone (3-2), cgfs against matched",
            TERM_RELATIVE_DIFFERENCE_MAX,
            "<=",
            measure_lighting_terms,
            _unlit,
        ),
        Feature(
            "camera",
            "min SSIM of the turned camera (cgfs, and Mitsuba's sensor) against the turned scene seen unturned",
            MATCHED_SSIM_MIN,
            ">=",
            measure_camera,
            _unturned,
        ),
    )
}


# ---- the run: every feature of every scene, into one folder ----


def run_conformance(scenes: list[tuple[str, Scene]], options_for, out_dir: Path, features=None) -> dict:
    """Run ``features`` (default all) on each ``(source, scene)`` and write the results.

    ``options_for(scene)`` gives each scene's options.  Figures go to
    ``out_dir/<scene>/<feature>_<name>.png``; ``conformance.json`` is
    written after them, atomically, and ``report.html`` (with its plots)
    last.  Returns the JSON document.
    """
    import mitsuba as mi

    from cgfs.canvas import write_png

    from .report import write_report

    features = list(features or FEATURES)
    document = {
        "schema": SCHEMA,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "mitsuba_version": mi.__version__,
        "variant": _variant(),
        "passed": True,
        "seconds": 0.0,
        "scenes": {},
    }
    run_start = time.perf_counter()
    for source, scene in scenes:
        options = options_for(scene)
        renders = Renders(scene, options)
        scene_dir = out_dir / scene.name
        scene_dir.mkdir(parents=True, exist_ok=True)
        entry = {
            "file": source,
            "chapter": model.model_chapter(scene, options),
            "size": [options.width, options.height],
            "interval": options.interval.value,
            "features": {},
        }
        for name in features:
            result = check(name, scene, options, renders)
            figures = []
            for stem, figure in result.figures.items():
                path = scene_dir / f"{name}_{stem}.png"
                write_png(path, figure.image)
                figures.append({"path": path.relative_to(out_dir).as_posix(), "caption": figure.caption})
            entry["features"][name] = {
                "metric": result.metric,
                "value": _json_number(result.value),
                "threshold": result.threshold,
                "comparison": result.comparison,
                "requires": {k: bool(v) for k, v in result.requires.items()},
                "applicable": result.applicable,
                "pass": result.passed,
                "seconds": round(result.seconds, 4),
                "variant": result.variant,
                "images": [figure["path"] for figure in figures],
                "figures": figures,
                "details": _json_ready(result.details),
            }
            document["passed"] = document["passed"] and result.passed
        document["scenes"][scene.name] = entry
    document["seconds"] = round(time.perf_counter() - run_start, 3)
    _write_json(out_dir / "conformance.json", document)
    write_report(document, out_dir / "report.html")
    return document


def _json_number(value: float):
    return value if math.isfinite(value) else None


def _json_ready(value):
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _json_number(float(value))
    return value


def _write_json(path: Path, document: dict) -> None:
    write_atomically(path, (json.dumps(document, indent=2) + "\n").encode("utf-8"))
