"""The matched mode reproduces cgfs on every shipped scene; the float32 fix is what makes it."""


import numpy as np
import pytest

import cgfs
from cgfs.reference import compare

from .paths import EVERY_SHIPPED_SCENE, SHIPPED_SCENES, scene_path

SCENES = SHIPPED_SCENES  # chapter 4's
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
    assert len(SCENES) >= 2 and len(EVERY_SHIPPED_SCENE) >= len(SCENES) + 4


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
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


@pytest.mark.parametrize(
    "changes",
    [dict(lighting="none"), dict(lighting="diffuse"), dict(shadows=False), dict(lighting="diffuse", shadows=False)],
    ids=["unlit", "diffuse", "no-shadows", "diffuse-no-shadows"],
)
def test_each_chapter_s_model_matches_on_chapter_4_s_scene(matched, changes):
    """The models of chapters 2 and 3 (and reflections without shadows), rendered from the reflections demo."""
    scene = cgfs.load_scene(scene_path("official-reflections-demo"))
    for r in (0, 2):
        options = cgfs.resolve_options(scene, width=SIZE, height=SIZE, recursion_depth=r, **changes)
        ours = cgfs.quantize(cgfs.render_canvas(scene, options))
        theirs = cgfs.quantize(matched.render_matched(scene, options).canvas)
        assert compare.ssim(ours, theirs) >= 0.99, (changes, r)
        chapter_4 = cgfs.quantize(cgfs.render_canvas(scene, cgfs.resolve_options(scene, width=SIZE, height=SIZE,
                                                                                 recursion_depth=r)))
        assert compare.ssim(theirs, chapter_4) < 0.99, "the model makes a difference Mitsuba shows"


@pytest.mark.parametrize("size", [(72, 48), (40, 64), (75, 43)], ids=["wide", "tall", "odd"])
def test_non_square_pixels_match_like_square_ones(matched, size):
    """A canvas whose aspect differs from the viewport's is drawn stretched, by cgfs and the reference alike."""
    width, height = size
    for path in [*SCENES, scene_path("official-camera-demo")]:
        scene = cgfs.load_scene(path)
        for r in (0, 3):
            options = cgfs.resolve_options(scene, width=width, height=height, recursion_depth=r)
            ours = cgfs.quantize(cgfs.render_canvas(scene, options))
            theirs = cgfs.quantize(matched.render_matched(scene, options).canvas)
            assert theirs.shape == (height, width, 3)
            value = compare.ssim(ours, theirs)
            assert value >= 0.99, f"{path.stem} {width}x{height} r={r}: SSIM {value:.4f}"


def test_a_stretched_viewport_matches_too(matched):
    from dataclasses import replace

    for changes, (width, height) in [
        (dict(viewport_width=2.0, viewport_height=1.0), (64, 64)),
        (
            dict(viewport_width=1.0, viewport_height=2.0, projection_distance=1.3, camera_position=(0.3, 0.2, -0.5)),
            (101, 57),
        ),
    ]:
        scene = replace(cgfs.load_scene(SCENES[0]), **changes)
        options = cgfs.resolve_options(scene, width=width, height=height, recursion_depth=2)
        ours = cgfs.quantize(cgfs.render_canvas(scene, options))
        assert compare.ssim(ours, cgfs.quantize(matched.render_matched(scene, options).canvas)) >= 0.99


@pytest.mark.parametrize("stem", ["official-reflections-demo", "official-camera-demo"])
@pytest.mark.parametrize("size", [(72, 48), (48, 48)], ids=["stretched", "square"])
def test_physical_mode_sees_the_same_canvas_stretched_or_turned(matched, stem, size):
    """Directional light alone on matte spheres: stock Mitsuba with E = pi i is the chapter's image.

    Non-square pixels go through the stretching wrapper; the turned camera is the sensor's own, or the wrapper's.
    """
    from dataclasses import replace

    from cgfs.reference.physical import render_physical
    from cgfs.scene import DirectionalLight

    base = cgfs.load_scene(scene_path(stem))
    scene = replace(
        base,
        spheres=tuple(replace(s, specular=-1.0, reflective=0.0) for s in base.spheres),
        lights=tuple(light for light in base.lights if isinstance(light, DirectionalLight)),
        background=(0.0, 0.0, 0.0),
    )
    options = cgfs.resolve_options(scene, width=size[0], height=size[1], recursion_depth=0)
    ours = cgfs.quantize(cgfs.render_canvas(scene, options))
    physical = render_physical(scene, options, spp=1, max_depth=2, jitter=False)
    assert physical.pixels.shape == ours.shape
    assert compare.ssim(ours, physical.pixels) >= 0.99


SCALAR_CHECK = """
import sys
import numpy as np
import cgfs
from cgfs.reference import compare, variants

variants.activate()  # the best variant here (scalar_rgb when the child is told so)
scene = cgfs.load_scene(sys.argv[1])
options = cgfs.resolve_options(scene, width=30, height=20, recursion_depth=3)
ours = cgfs.quantize(cgfs.render_canvas(scene, options))
if sys.argv[2] == "switch":  # the plugin modules follow a change of variant
    variants.activate(variants.VariantChoice("scalar_rgb", None, None))
from cgfs.reference import matched
import mitsuba as mi
assert mi.variant() == "scalar_rgb" and not matched.ChapterIntegrator.__init__.__globals__["dr"].is_jit_v(mi.Float)
render = matched.render_matched(scene, options)
from cgfs.reference.chapter_queries import ChapterQueries, silhouette_pixels
differing = (render.pixels != ours).any(axis=2)
edges = silhouette_pixels(ChapterQueries(scene, options).primary_hits()[0])
print(differing.mean(), (differing & ~edges).sum(), (render.sphere_index >= 0).mean())
"""


@pytest.mark.parametrize(
    "how, stem",
    [("fresh", "official-reflections-demo"), ("switch", "official-reflections-demo"), ("fresh", "official-basic-demo"),
     ("fresh", "official-specular-demo"), ("fresh", "official-camera-demo")],
)
def test_the_scalar_path_matches_too(how, stem):
    """The same light transport on the scalar variants, one ray at a time (a child set to scalar or switched to it)."""
    import os
    import subprocess
    import sys

    path = scene_path(stem)
    env = dict(os.environ, CGFS_MITSUBA_VARIANT="scalar_rgb") if how == "fresh" else dict(os.environ)
    done = subprocess.run(
        [sys.executable, "-c", SCALAR_CHECK, str(path), how], capture_output=True, text=True, env=env, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    differing, off_silhouettes, hit_share = map(float, done.stdout.split())
    # at 30 x 20 one pixel is 0.17 %: a grazing ray that float32 and float64 decide differently
    assert differing < 0.01 and off_silhouettes == 0 and hit_share > 0.5
