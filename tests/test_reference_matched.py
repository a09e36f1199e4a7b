"""The matched mode reproduces cgfs on every shipped scene; the float32 fix is what makes it."""


import numpy as np
import pytest

import cgfs
from cgfs.reference import compare

from .paths import SHIPPED_SCENES

SCENES = SHIPPED_SCENES
SIZE = 100


@pytest.fixture(scope="module")
def matched():
    from cgfs.reference.variants import activate

    activate()
    from cgfs.reference import matched as module

    return module


def _options(scene, r):
    return cgfs.resolve_options(
        scene, width=SIZE, height=SIZE, recursion_depth=r, shadow_epsilon=0.001, reflection_epsilon=0.001
    )


def test_the_shipped_scenes_are_there():
    assert len(SCENES) >= 2


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_matched_ssim_on_every_shipped_scene(matched, path):
    scene = cgfs.load_scene(path)
    for r in (0, 1, 2, 3):
        options = _options(scene, r)
        ours = cgfs.quantize(cgfs.render_canvas(scene, options))
        theirs = cgfs.quantize(matched.render_matched(scene, options).canvas)
        value = compare.ssim(ours, theirs)
        assert value >= 0.99, f"{path.stem} r={r}: SSIM {value:.4f}"


def test_matched_is_deterministic(matched):
    scene = cgfs.load_scene(SCENES[0])
    options = _options(scene, 2)
    first = matched.render_matched(scene, options).canvas
    second = matched.render_matched(scene, options).canvas
    assert np.array_equal(first, second)


def test_without_the_float32_measures_the_ground_speckles(matched):
    """On JIT variants, Mitsuba's float32 hits alone fall below the target; the fix restores it."""
    import mitsuba as mi

    if mi.variant().startswith("scalar"):
        pytest.skip("scalar variants intersect in double precision")
    scene = cgfs.load_scene(next(p for p in SCENES if p.stem == "official-reflections-demo"))
    options = _options(scene, 3)
    ours = cgfs.quantize(cgfs.render_canvas(scene, options))
    naive = matched.PrecisionMeasures(hit_refinement="none", exclude_origin=False)
    speckled = compare.ssim(ours, cgfs.quantize(matched.render_matched(scene, options, naive).canvas))
    fixed = compare.ssim(ours, cgfs.quantize(matched.render_matched(scene, options).canvas))
    assert speckled < 0.99 <= fixed
    # The cause is the radius-5000 ground: without it the naive measures match too.
    from dataclasses import replace

    no_ground = replace(scene, spheres=tuple(s for s in scene.spheres if s.radius < 100))
    ours = cgfs.quantize(cgfs.render_canvas(no_ground, options))
    assert compare.ssim(ours, cgfs.quantize(matched.render_matched(no_ground, options, naive).canvas)) >= 0.99


def test_no_black_holes_from_tiny_phong_powers(matched):
    """cos^500 near 2^-1024 must come out as 0, not as -inf (and then a NaN-black pixel)."""
    import mitsuba as mi

    from cgfs.reference import chapter_queries

    if mi.variant().startswith("scalar"):
        pytest.skip("the -inf comes from Dr.Jit's vectorized float64 exp2; scalar variants use Python's power")

    scene = cgfs.load_scene(next(p for p in SCENES if p.stem == "official-reflections-demo"))
    options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=0)
    ours = cgfs.quantize(cgfs.render_canvas(scene, options))
    render = matched.render_matched(scene, options)
    assert np.isfinite(render.canvas).all()
    off_edges = ~chapter_queries.silhouette_pixels(render.sphere_index)
    black = (cgfs.quantize(render.canvas).max(axis=2) == 0) & (ours.max(axis=2) > 30) & off_edges
    assert black.sum() == 0
