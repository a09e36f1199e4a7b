"""The float32 study: why Mitsuba's JIT variants speckle the radius-5000 ground, in numbers.

Run ``python -m cgfs.reference.float32 [SCENE] [--size N]`` to print the
measurements that ``docs/mitsuba-mapping.md`` quotes:

1. Mitsuba's primary hits against the chapter's float64 roots (from cgfs's
   own ClosestIntersection): the error of ``t``, and how far Mitsuba's hit
   point ``si.p`` lies off the sphere (its "height", measured in float64).
2. The offsets that are supposed to lift a continuation ray off the surface:
   Mitsuba's own ``spawn_ray`` offset ``(1 + max|p|) RayEpsilon``, and the
   height ``epsilon (N . L)`` / ``epsilon (N . R)`` of the chapter's shadow
   and reflection rays' first point.
3. SSIM of the matched mode against cgfs with the counter-measures of
   :class:`~cgfs.reference.matched.PrecisionMeasures` switched on one by one.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cgfs.canvas import quantize
from cgfs.chapters import scenes_dir
from cgfs.listing import shadow_ray
from cgfs.options import RenderOptions, resolve_options
from cgfs.rendering import render_canvas
from cgfs.scene import AmbientLight, Scene
from cgfs.scenefile import load_scene

from . import chapter_queries, compare, translate

#: The configurations of the SSIM table, from Mitsuba's defaults to the fix.
CONFIGURATIONS = {
    "Mitsuba hit point, Mitsuba spawn offsets": dict(
        hit_refinement="none", exclude_origin=False, continuation="mitsuba"
    ),
    "Mitsuba hit point, chapter epsilon": dict(hit_refinement="none", exclude_origin=False),
    "float64 refinement, chapter epsilon": dict(exclude_origin=False),
    "own sphere excluded, Mitsuba hit point": dict(hit_refinement="none"),
    "float64 refinement + own sphere excluded (the fix)": dict(),
}


@dataclass(frozen=True)
class HitErrors:
    """Float32 hit errors on one sphere (the ground, by default), over the pixels that see it."""

    pixels: int
    t_abs_max: float
    t_rel_max: float
    t_rel_rms: float
    height_abs_max: float  #: max |distance(si.p, centre) - radius|
    height_refined_abs_max: float  #: the same for the float64-refined point
    spawn_offset_median: float  #: Mitsuba's (1 + max|p|) RayEpsilon at these points
    ulp_at_radius: float  #: spacing of float32 numbers at the radius: the resolution of O - c
    shadow_start_height_min: float  #: min over lights of epsilon (N . L) where N . L > 0
    reflection_start_height_min: float  #: min of epsilon (N . R), R = ReflectRay(-D, N)
    reflection_start_height_median: float


def hit_errors(scene: Scene, options: RenderOptions, sphere: int | None = None) -> HitErrors:
    """Measure Mitsuba's primary hits on ``sphere`` (default: the largest) against float64."""
    import drjit as dr
    import mitsuba as mi

    if sphere is None:
        sphere = max(range(len(scene.spheres)), key=lambda k: scene.spheres[k].radius)
    s = scene.spheres[sphere]
    ids, t_exact = chapter_queries.ChapterQueries(scene, options).primary_hits()
    D = chapter_queries.canvas_directions(scene, options)
    mask = ids == sphere
    Dm = D[mask]
    length = np.linalg.norm(Dm, axis=1)
    origin = np.asarray(scene.camera_position, dtype=np.float64)
    mitsuba_scene = mi.load_dict(translate.occluder_dict(scene))
    d = Dm / length[:, None]
    ray = mi.Ray3f(
        mi.Point3f(*[mi.Float(origin[i] + 0 * d[:, i]) for i in range(3)]),
        mi.Vector3f(*[mi.Float(d[:, i]) for i in range(3)]),
    )
    si = mitsuba_scene.ray_intersect(ray)
    t_m = np.array(si.t, dtype=np.float64) / length  # in CanvasToViewport units
    p_m = np.array(si.p, dtype=np.float64).reshape(3, -1).T
    centre = np.asarray(s.center, dtype=np.float64)
    t_c = t_exact[mask]
    height_m = np.linalg.norm(p_m - centre, axis=1) - s.radius
    P = origin + t_c[:, None] * Dm
    height_c = np.linalg.norm(P - centre, axis=1) - s.radius
    N = (P - centre) / np.linalg.norm(P - centre, axis=1)[:, None]
    spawn = (1.0 + np.abs(p_m).max(axis=1)) * float(mi.math.RayEpsilon)
    shadow_heights = []
    for light in scene.lights:
        if isinstance(light, AmbientLight):
            continue
        L, _ = shadow_ray(light, P.T)
        L = np.array(np.broadcast_arrays(*L)).T
        n_dot_l = np.sum(N * L, axis=1)
        if np.any(n_dot_l > 0):
            shadow_heights.append((options.shadow_epsilon * n_dot_l[n_dot_l > 0]).min())
    R = 2 * N * np.sum(N * -Dm, axis=1)[:, None] + Dm
    reflection_heights = options.reflection_epsilon * np.sum(N * R, axis=1)
    magnitude = float(s.radius)  # |O - c| is about r for points near the surface
    dr.eval()
    return HitErrors(
        pixels=int(mask.sum()),
        t_abs_max=float(np.abs(t_m - t_c).max() * length.max()),
        t_rel_max=float(np.abs((t_m - t_c) / t_c).max()),
        t_rel_rms=float(np.sqrt(np.mean(((t_m - t_c) / t_c) ** 2))),
        height_abs_max=float(np.abs(height_m).max()),
        height_refined_abs_max=float(np.abs(height_c).max()),
        spawn_offset_median=float(np.median(spawn)),
        ulp_at_radius=float(np.spacing(np.float32(magnitude))),
        shadow_start_height_min=float(min(shadow_heights)) if shadow_heights else math.nan,
        reflection_start_height_min=float(reflection_heights.min()),
        reflection_start_height_median=float(np.median(reflection_heights)),
    )


def ssim_by_configuration(scene: Scene, options: RenderOptions) -> dict:
    """Matched-mode SSIM against cgfs for each entry of :data:`CONFIGURATIONS`."""
    from .matched import PrecisionMeasures, render_matched

    ours = quantize(render_canvas(scene, options))
    table = {}
    for name, measures in CONFIGURATIONS.items():
        theirs = quantize(render_matched(scene, options, PrecisionMeasures(**measures)).canvas)
        result = compare.compare_images(ours, theirs)
        table[name] = {"ssim": result.ssim, "share_differing": result.share_differing}
    return table


def main(argv=None) -> int:
    """Print the study for one scene (default: the official reflections demo)."""
    from .variants import activate

    parser = argparse.ArgumentParser(prog="python -m cgfs.reference.float32", description=__doc__.splitlines()[0])
    parser.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=scenes_dir() / "official-reflections-demo.toml",
    )
    parser.add_argument("--size", type=int, default=600)
    args = parser.parse_args(argv)
    variant = activate()
    scene = load_scene(args.scene)
    options = resolve_options(scene, width=args.size, height=args.size)
    print(f"{scene.name}, {args.size}x{args.size}, r={options.recursion_depth}, variant {variant}")
    errors = hit_errors(scene, options)
    for name, value in vars(errors).items():
        print(f"  {name:32s} {value:.4g}")
    for r in sorted({0, options.recursion_depth}):
        table = ssim_by_configuration(
            scene, resolve_options(scene, width=args.size, height=args.size, recursion_depth=r)
        )
        print(f"  r = {r}:")
        for name, row in table.items():
            print(f"    {name:52s} SSIM {row['ssim']:.4f}  pixels differing {100 * row['share_differing']:.2f}%")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
