"""Each feature's measurement: what cgfs and Mitsuba give for one scene, compared, with the figures that show it.

One ``measure_*`` function per feature of :data:`~.features.FEATURES`, each
from the scene's :class:`~.framework.Renders` to a
:class:`~.framework.Measurement`, with the thresholds its verdict is held to
(named once, here).  ``measure_physical`` shows the difference studies
(:mod:`.studies`).
"""

from __future__ import annotations

import math

import numpy as np

from cgfs import model
from cgfs.canvas import quantize
from cgfs.interval import Interval
from cgfs.options import Lighting
from cgfs.scene import NO_SPECULAR

from .. import chapter_queries, compare
from .framework import (
    CHAPTER_EPSILON,
    PHYSICAL_SPP,
    Figure,
    Measurement,
    Renders,
    share,
    side_by_side,
    without_reflections,
)
from .studies import difference_studies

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


#: Colours of the mask figures, and the words the captions use for them.
MASK_LEGEND = "white: both see the light; grey: both blocked; red: only cgfs sees it; cyan: only Mitsuba sees it"


SWEEP_LEGEND = (
    "grey: agrees with exact visibility; red: acne (cgfs shadowed, truly lit); "
    "cyan: lost shadow (cgfs lit, truly shadowed)"
)


HEAT_LEGEND = "heat: black no difference, through red and yellow to white"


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
    depths = MATCHED_DEPTHS if without_reflections(renders.scene, renders.options) is None else MATCHED_DEPTHS[:1]
    for r in depths:
        ours = renders.cgfs(renders.at(r))
        reference = renders.matched(renders.at(r))
        theirs = reference.pixels
        result = compare.compare_images(ours, theirs, ("cgfs", "matched"))
        differing = np.abs(ours.astype(int) - theirs.astype(int)).max(axis=2) > 0
        per_depth[str(r)] = {
            **result.summary(),
            "differing_pixels": int(differing.sum()),
            "differing_on_silhouettes": share(edges, differing, 1.0),
            "differing_on_shadow_edges_elsewhere": share(shadow_edges, differing, 0.0),
            "render_seconds": reference.seconds,
        }
        figures[f"r{r}"] = Figure(
            side_by_side(ours, theirs),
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
    on_silhouettes = share(edges, disagree, 1.0)
    image = np.zeros(ids.shape + (3,), dtype=np.uint8)
    image[~same_id] = (255, 0, 0)
    image[same_id & ~depth_ok] = (255, 255, 0)
    image[edges & ~disagree] = (50, 50, 90)
    details = {
        "id_agreement": float(same_id.mean()),
        "depth_agreement_where_same_hit": share(relative <= DEPTH_RELATIVE_TOLERANCE, both, 1.0),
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
        "differing_on_silhouettes": share(edges, ~same, 1.0),
        "mitsuba_colours": len(colours),
        "figure_panels": f"cgfs (left), the matched reference (middle), |difference| (right; {HEAT_LEGEND})",
    }
    figure = Figure(
        side_by_side(ours, theirs),
        f"Unlit: {100 * same.mean():.4g} % of the pixels are identical; {int((~same).sum())} differ, "
        f"{details['differing_on_silhouettes']:.0%} of them on silhouettes.",
    )
    requires = {
        "differences_only_on_silhouettes": details["differing_on_silhouettes"] == 1.0,
        "only_the_scene_s_colours": colours <= {tuple(int(c) for c in p) for p in palette},
    }
    return Measurement(float(same.mean()), details, {"images": figure}, requires)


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
            side_by_side(grey(ours_diffuse), grey(theirs_diffuse)),
            f"Without highlights (listing 3-1), brightest channel: cgfs, matched, |difference|. Median relative "
            f"difference {terms['diffuse']['median']:.2g} over {terms['diffuse']['pixels']} pixels.",
        )
    }
    if "specular" in terms:
        boost = 255.0 / max(float(ours_highlight.max()), 1.0)  # the highlights alone are faint: full scale
        figures["specular"] = Figure(
            side_by_side(grey(boost * ours_highlight), grey(boost * theirs_highlight)),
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
            side_by_side(image, framed.pixels),
            f"{labels[name]} against the unturned camera's view of the turned scene (matched): SSIM "
            f"{ssims[name]:.4f}, {differing[name]} pixels differ.",
        )
        for name, image in turned.items()
    }
    requires = {"sensor_holds_the_matrix_as_written": details["sensor_matrix_error"] <= SENSOR_MATRIX_TOLERANCE}
    return Measurement(min(ssims.values()), details, figures, requires)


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
            side_by_side(ours, theirs),
            f"cgfs (left) and stock Mitsuba, path tracing with max_depth {options.recursion_depth + 2} at {spp} spp "
            f"(middle), and |difference| (right). SSIM {ssim_vs_cgfs:.3f}: the chapter's model is not physics.",
        )
    }
    table = {}
    for study in studies:
        left, right = quantize(study.left), quantize(study.right)
        figures[study.name] = Figure(
            side_by_side(left, right),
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
