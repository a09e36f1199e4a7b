"""Per-feature conformance of cgfs against Mitsuba 3, each with a figure and a verdict.

One function per feature; each returns a :class:`FeatureResult` (metric,
value, threshold, pass, timings, figures).  :func:`run_conformance` runs them
all over a list of scenes and writes ``conformance.json`` plus the figures;
``docs/conformance.md`` documents that file.

Features
--------
``matched``     SSIM of the matched reference against cgfs for r = 0..3.
``shadows``     per light, the primary hits that see it: cgfs's shadow rays
                against Mitsuba's visibility queries, at epsilon 0.001.
``shadow_acne`` the same masks at ``t_min = 0`` (both interval conventions).
``epsilon_sweep`` both failure modes of the shadow epsilon, quantified.
``reflections`` r = 0..5 against the matched reference; convergence table.
``geometry``    primary-hit sphere ids and depths against Mitsuba's.
``physical``    stock Mitsuba: SSIM, and each modelling difference shown.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from cgfs.canvas import quantize
from cgfs.files import write_atomically
from cgfs.interval import Interval
from cgfs.options import RenderOptions
from cgfs.rendering import render_canvas
from cgfs.scene import Scene

from . import chapter_queries, compare

#: Version tag of the JSON layout written by :func:`run_conformance`.
SCHEMA = "cgfs-conformance/1"
#: The chapter's epsilon, at which cgfs and Mitsuba must agree.
CHAPTER_EPSILON = 0.001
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
#: Recursion depths of the matched and reflections features.
MATCHED_DEPTHS = (0, 1, 2, 3)
REFLECTION_DEPTHS = (0, 1, 2, 3, 4, 5)


@dataclass
class FeatureResult:
    """The verdict on one feature of one scene.

    ``comparison`` says how ``value`` meets ``threshold``: ``">="`` or
    ``"<="``.  ``requires`` names further conditions that must all hold for
    a pass.  A feature the scene cannot exercise (shadows without a point or
    directional light) is not ``applicable`` and counts as passed, with the
    reason in ``details``.  ``figures`` maps a file stem to an 8-bit RGB image; the runner
    writes them and records their paths.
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


def _without_shadow_rays(scene: Scene, metric: str, threshold: float, comparison: str, start: float):
    """The result of a shadow feature on a scene that casts no shadow rays, or ``None``."""
    from cgfs.scene import AmbientLight

    if any(not isinstance(light, AmbientLight) for light in scene.lights) and scene.spheres:
        return None
    reason = "the scene has no point or directional light (or no sphere): no shadow rays to compare"
    return FeatureResult(
        metric,
        math.nan,
        threshold,
        comparison,
        time.perf_counter() - start,
        _variant(),
        {"not_applicable": reason},
        applicable=False,
    )


def _cgfs_pixels(scene: Scene, options: RenderOptions) -> np.ndarray:
    return quantize(render_canvas(scene, options, backend="fast"))


# ---- matched: SSIM for r = 0..3 ----


def check_matched(scene: Scene, options: RenderOptions, depths=MATCHED_DEPTHS, queries=None) -> FeatureResult:
    """Matched-mode SSIM against cgfs at epsilon 0.001, per recursion depth; the residual located."""
    from .matched import render_matched

    start = time.perf_counter()
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    per_depth, figures = {}, {}
    # Where residuals are expected: the same for every recursion depth
    ids, _ = queries.primary_hits()
    edges = chapter_queries.silhouette_pixels(ids)
    shadow_edges = _shadow_edges(queries.light_visibility(CHAPTER_EPSILON), ids.shape)
    for r in depths:
        opts = replace(options, recursion_depth=r, shadow_epsilon=CHAPTER_EPSILON, reflection_epsilon=CHAPTER_EPSILON)
        ours = _cgfs_pixels(scene, opts)
        reference = render_matched(scene, opts)
        theirs = quantize(reference.canvas)
        result = compare.compare_images(ours, theirs, ("cgfs", "matched"))
        differing = np.abs(ours.astype(int) - theirs.astype(int)).max(axis=2) > 0
        per_depth[str(r)] = {
            **result.summary(),
            "differing_pixels": int(differing.sum()),
            "differing_on_silhouettes": float(edges[differing].mean()) if differing.any() else 1.0,
            "differing_on_shadow_edges_elsewhere": float((shadow_edges & ~edges)[differing].mean())
            if differing.any()
            else 0.0,
            "render_seconds": reference.seconds,
        }
        figures[f"r{r}"] = compare.panels([ours, theirs, compare.difference_heatmap(ours, theirs)])
    value = min(entry["ssim"] for entry in per_depth.values())
    return FeatureResult(
        "min SSIM(cgfs, matched) over r = " + ", ".join(map(str, depths)),
        value,
        MATCHED_SSIM_MIN,
        ">=",
        time.perf_counter() - start,
        _variant(),
        {"per_recursion_depth": per_depth, "figure_panels": "cgfs | matched | |difference| heat (white = max)"},
        figures,
    )


def _shadow_edges(visibility: dict, shape) -> np.ndarray:
    """Pixels next to a change of any light's visibility (the edges of cast shadows)."""
    code = np.zeros(shape, dtype=int)
    for bit, mask in enumerate(visibility.values()):
        code |= mask.astype(int) << bit
    return chapter_queries.silhouette_pixels(code)


# ---- shadows: per light, cgfs shadow rays against Mitsuba visibility ----


def _mask_agreement(queries, cgfs_visible: dict, reference) -> tuple[dict, dict]:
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
        figures[f"light_{j}"] = compare.mask_agreement_image(ours, theirs, same)
    return table, figures


def check_shadows(scene: Scene, options: RenderOptions, queries=None) -> FeatureResult:
    """Per light, the mask of primary hits that see it: cgfs against Mitsuba, at epsilon 0.001."""
    from .matched import render_matched

    start = time.perf_counter()
    skipped = _without_shadow_rays(scene, "min per-light mask agreement", MASK_AGREEMENT_MIN, ">=", start)
    if skipped:
        return skipped
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    opts = replace(options, recursion_depth=0, shadow_epsilon=CHAPTER_EPSILON)
    reference = render_matched(scene, opts)
    ours = queries.light_visibility(CHAPTER_EPSILON)
    table, figures = _mask_agreement(queries, ours, reference)
    value = min((entry["agreement"] for entry in table.values()), default=1.0)
    return FeatureResult(
        "min over lights of the share of hit pixels where cgfs and Mitsuba agree on seeing the light",
        value,
        MASK_AGREEMENT_MIN,
        ">=",
        time.perf_counter() - start,
        _variant(),
        {
            "per_light": table,
            "figure_colours": "white both lit, grey both blocked, red only cgfs lit, cyan only Mitsuba lit",
        },
        figures,
    )


# ---- shadow acne at t_min = 0 ----


def check_shadow_acne(scene: Scene, options: RenderOptions, queries=None) -> FeatureResult:
    """At ``t_min = 0`` cgfs's masks must disagree with Mitsuba's on a large share: acne, detected."""
    from .matched import render_matched

    start = time.perf_counter()
    skipped = _without_shadow_rays(scene, "mask disagreement at t_min = 0", ACNE_DISAGREEMENT_MIN, ">=", start)
    if skipped:
        return skipped
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    opts = replace(options, recursion_depth=0, shadow_epsilon=CHAPTER_EPSILON)
    reference = render_matched(scene, opts)
    details, figures = {}, {}
    shares = []
    images = {}
    for interval in (Interval.CLOSED, Interval.OPEN):
        acne_opts = replace(opts, shadow_epsilon=0.0, interval=interval)
        ours = queries.light_visibility(0.0, interval)
        table, masks = _mask_agreement(queries, ours, reference)
        worst = max((1.0 - entry["agreement"] for entry in table.values()), default=0.0)
        shares.append(worst)
        images[interval.value] = _cgfs_pixels(scene, acne_opts)
        details[interval.value] = {"per_light": table, "max_disagreement": worst}
        for name, image in masks.items():
            figures[f"{interval.value}_{name}"] = image
    differ = np.any(images["open"] != images["closed"], axis=2)
    details["image_pixels_differing_open_vs_closed"] = float(differ.mean())
    figures["renders_closed_open"] = compare.panels([images["closed"], images["open"], compare.mask_image(differ)])
    return FeatureResult(
        "min over interval conventions of the largest per-light mask disagreement at t_min = 0",
        min(shares),
        ACNE_DISAGREEMENT_MIN,
        ">=",
        time.perf_counter() - start,
        _variant(),
        details,
        figures,
    )


# ---- epsilon sweep: acne at the small end, detached shadows at the large end ----


def check_epsilon_sweep(scene: Scene, options: RenderOptions, epsilons=EPSILON_SWEEP, queries=None) -> FeatureResult:
    """cgfs's masks for each shadow epsilon against exact visibility (Mitsuba, own sphere excluded, t_min = 0).

    ``false_shadow`` (cgfs blocked, truly lit) is acne; ``false_light``
    (cgfs lit, truly blocked) is a shadow detached from its caster or a lost
    contact shadow.  The verdict: at the chapter's 0.001 both together stay
    below :data:`SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX`, while the ends of the
    sweep show each failure.
    """
    from .matched import render_matched

    start = time.perf_counter()
    skipped = _without_shadow_rays(
        scene, "false shadow + false light share at 0.001", SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX, "<=", start
    )
    if skipped:
        return skipped
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    opts = replace(options, recursion_depth=0)
    truth = render_matched(scene, replace(opts, shadow_epsilon=0.0))
    ids, _ = queries.primary_hits()
    same = (ids >= 0) & (ids == truth.sphere_index)
    rows, panels = [], []
    for eps in epsilons:
        ours = queries.light_visibility(eps)
        false_shadow = np.zeros(ids.shape, dtype=bool)
        false_light = np.zeros(ids.shape, dtype=bool)
        for j, mask in ours.items():
            false_shadow |= same & ~mask & truth.sees_light[j]
            false_light |= same & mask & ~truth.sees_light[j]
        total = max(int(same.sum()), 1)
        rows.append(
            {
                "epsilon": eps,
                "false_shadow": float(false_shadow.sum() / total),
                "false_light": float(false_light.sum() / total),
            }
        )
        panel = np.zeros(ids.shape + (3,), dtype=np.uint8)
        panel[same] = (60, 60, 60)
        panel[false_shadow] = (255, 0, 0)
        panel[false_light] = (0, 255, 255)
        panels.append(panel)
    at_chapter = next(row for row in rows if row["epsilon"] == CHAPTER_EPSILON)
    value = at_chapter["false_shadow"] + at_chapter["false_light"]
    details = {
        "table": rows,
        "acne_at_small_end": rows[0]["false_shadow"] > ACNE_DISAGREEMENT_MIN,
        "detached_at_large_end": rows[-1]["false_light"] > at_chapter["false_light"],
        "figure_panels": "one per epsilon, in table order; red acne (false shadow), cyan lost shadow (false light)",
    }
    return FeatureResult(
        "false shadow + false light share at epsilon 0.001 (the sweep must show acne at 0 and lost shadows at 0.5)",
        value,
        SWEEP_ERROR_AT_CHAPTER_EPSILON_MAX,
        "<=",
        time.perf_counter() - start,
        _variant(),
        details,
        {"sweep": compare.panels(panels)},
        {key: details[key] for key in ("acne_at_small_end", "detached_at_large_end")},
    )


# ---- reflections: r = 0..5 and the convergence table ----


def check_reflections(scene: Scene, options: RenderOptions, depths=REFLECTION_DEPTHS, queries=None) -> FeatureResult:
    """SSIM per r against the matched reference, and how much each extra level changes the cgfs image."""
    from .matched import render_matched

    start = time.perf_counter()
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    ssims, ours_by_r, figures = {}, {}, {}
    for r in depths:
        opts = replace(options, recursion_depth=r)
        ours = _cgfs_pixels(scene, opts)
        theirs = quantize(render_matched(scene, opts).canvas)
        ssims[str(r)] = compare.ssim(ours, theirs)
        ours_by_r[r] = ours
    convergence = []
    for r in depths[:-1]:
        a, b = ours_by_r[r].astype(int), ours_by_r[r + 1].astype(int)
        difference = np.abs(a - b)
        convergence.append(
            {
                "from": r,
                "to": r + 1,
                "mean_abs_difference": float(difference.mean()),
                "max_abs_difference": int(difference.max()),
                "share_pixels_changed": float(np.mean(difference.max(axis=2) > 0)),
                "ssim": compare.ssim(ours_by_r[r], ours_by_r[r + 1]),
            }
        )
        figures[f"change_r{r}_r{r + 1}"] = compare.difference_heatmap(ours_by_r[r], ours_by_r[r + 1], full_scale=32)
    figures["cgfs_r0_to_r5"] = compare.panels([ours_by_r[r] for r in depths])
    beyond_three = [row for row in convergence if row["from"] >= 3]
    return FeatureResult(
        "min SSIM(cgfs, matched) over r = " + ", ".join(map(str, depths)),
        min(ssims.values()),
        MATCHED_SSIM_MIN,
        ">=",
        time.perf_counter() - start,
        _variant(),
        {
            "ssim_per_recursion_depth": ssims,
            "convergence": convergence,
            "beyond_r3_max_abs_difference": max((row["max_abs_difference"] for row in beyond_three), default=0),
            "beyond_r3_mean_abs_difference": max((row["mean_abs_difference"] for row in beyond_three), default=0.0),
            "heatmap_full_scale": 32,
        },
        figures,
    )


# ---- geometry: primary-hit ids and depths ----


def check_geometry(scene: Scene, options: RenderOptions, queries=None) -> FeatureResult:
    """Primary-hit sphere ids and ``t`` against Mitsuba's own (float32) hits; differences on silhouettes only."""
    from .matched import render_matched

    start = time.perf_counter()
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    opts = replace(options, recursion_depth=0)
    reference = render_matched(scene, opts)
    ids, t = queries.primary_hits()
    same_id = ids == reference.sphere_index
    both = same_id & (ids >= 0)
    relative = np.zeros(ids.shape)
    relative[both] = np.abs(reference.depth[both] - t[both]) / t[both]
    depth_ok = same_id & (~both | (relative <= DEPTH_RELATIVE_TOLERANCE))
    disagree = ~depth_ok
    edges = chapter_queries.silhouette_pixels(ids)
    on_silhouettes = float(edges[disagree].mean()) if disagree.any() else 1.0
    value = float(depth_ok.mean())
    id_figure = np.zeros(ids.shape + (3,), dtype=np.uint8)
    id_figure[~same_id] = (255, 0, 0)
    id_figure[same_id & ~depth_ok] = (255, 255, 0)
    id_figure[edges & ~disagree] = (50, 50, 90)
    return FeatureResult(
        "share of pixels with the same sphere id and depth within 1e-3 (every difference must lie on a silhouette)",
        value,
        GEOMETRY_AGREEMENT_MIN,
        ">=",
        time.perf_counter() - start,
        _variant(),
        {
            "id_agreement": float(same_id.mean()),
            "depth_agreement_where_same_hit": float((relative[both] <= DEPTH_RELATIVE_TOLERANCE).mean())
            if both.any()
            else 1.0,
            "max_relative_depth_error": float(relative[both].max()) if both.any() else 0.0,
            "differences_on_silhouettes": on_silhouettes,
            "figure_colours": "red id differs, yellow depth differs, blue silhouettes that agree",
        },
        {"differences": id_figure},
        {"differences_only_on_silhouettes": on_silhouettes == 1.0},
    )


# ---- physical: stock Mitsuba ----


def check_physical(scene: Scene, options: RenderOptions, spp: int = 64, queries=None) -> FeatureResult:
    """Stock-plugin SSIM (reported) and the modelling differences, each demonstrated and measured."""
    from .physical import difference_studies, render_physical

    start = time.perf_counter()
    queries = queries or chapter_queries.ChapterQueries(scene, options)
    ours = _cgfs_pixels(scene, options)
    image, seconds = render_physical(scene, options, spp=spp)
    theirs = quantize(image)
    studies = difference_studies(scene, options, spp=spp)
    figures = {"cgfs_physical": compare.panels([ours, theirs, compare.difference_heatmap(ours, theirs)])}
    table = {}
    for study in studies:
        left, right = quantize(study.left), quantize(study.right)
        figures[study.name] = compare.panels([left, right, compare.difference_heatmap(left, right)])
        table[study.name] = {
            "claim": study.claim,
            "metric": study.metric,
            "value": study.value,
            "expected": study.expected,
            "holds": study.holds,
        }
    holding = sum(study.holds for study in studies)
    return FeatureResult(
        "share of the modelling differences whose demonstration holds",
        holding / max(len(studies), 1),
        1.0,
        ">=",
        time.perf_counter() - start,
        _variant(),
        {
            "ssim_vs_cgfs": compare.ssim(ours, theirs),
            "spp": spp,
            "max_depth": options.recursion_depth + 2,
            "render_seconds": seconds,
            "ambient": "constant environment (escaping rays see it, not the scene background)",
            "differences": table,
        },
        figures,
    )


FEATURES = {
    "matched": check_matched,
    "shadows": check_shadows,
    "shadow_acne": check_shadow_acne,
    "epsilon_sweep": check_epsilon_sweep,
    "reflections": check_reflections,
    "geometry": check_geometry,
    "physical": check_physical,
}


# ---- the run: every feature of every scene, into one folder ----


def run_conformance(scenes: list[tuple[str, Scene]], options_for, out_dir: Path, features=None) -> dict:
    """Run ``features`` (default all) on each ``(source, scene)`` and write the results.

    ``options_for(scene)`` gives each scene's options.  Figures go to
    ``out_dir/<scene>/<feature>_<name>.png``; ``conformance.json`` is
    written last, atomically.  Returns the JSON document.
    """
    import mitsuba as mi

    from cgfs.canvas import write_png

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
        queries = chapter_queries.ChapterQueries(scene, options)
        scene_dir = out_dir / scene.name
        scene_dir.mkdir(parents=True, exist_ok=True)
        entry = {
            "file": source,
            "size": [options.width, options.height],
            "interval": options.interval.value,
            "features": {},
        }
        for name in features:
            result = FEATURES[name](scene, options, queries=queries)
            images = []
            for stem, image in result.figures.items():
                path = scene_dir / f"{name}_{stem}.png"
                write_png(path, image)
                images.append(str(path.relative_to(out_dir)))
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
                "images": images,
                "details": _json_ready(result.details),
            }
            document["passed"] = document["passed"] and result.passed
        document["scenes"][scene.name] = entry
    document["seconds"] = round(time.perf_counter() - run_start, 3)
    _write_json(out_dir / "conformance.json", document)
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
