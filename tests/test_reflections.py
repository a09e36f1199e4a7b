"""ReflectRay and TraceRay with reflections (listing 4.4)."""

import math

import numpy as np
import pytest

import cgfs
from cgfs import AmbientLight, RenderOptions, Scene, Sphere
from cgfs.listing import reflect_ray, trace_ray, trace_ray_local

from .paths import SHIPPED_SCENES

INF = math.inf
O = (0.0, 0.0, 0.0)
Z = (0.0, 0.0, 1.0)


def test_reflect_ray_mirrors_about_the_normal():
    assert reflect_ray((1.0, 1.0, 0.0), (0.0, 1.0, 0.0)) == (-1.0, 1.0, 0.0)
    assert reflect_ray((0.0, 0.0, 1.0), (0.0, 0.0, 1.0)) == (0.0, 0.0, 1.0)  # head-on comes straight back


def mirror_scene(r, background=(0.0, 0.0, 100.0)):
    # ambient 1: the local colour is exactly the sphere's colour
    ball = Sphere(center=(0.0, 0.0, 3.0), radius=1.0, color=(200.0, 0.0, 0.0), reflective=r)
    return Scene(spheres=(ball,), lights=(AmbientLight(1.0),), background=background)


def test_mix_is_local_times_one_minus_r_plus_reflected_times_r():
    # the ray hits the ball head-on; its reflection goes back past the camera into the background
    scene = mirror_scene(0.25)
    got = trace_ray(O, Z, 1.0, INF, 3, scene, RenderOptions(width=4, height=4))
    assert got == (200.0 * 0.75 + 0.0, 0.0, 100.0 * 0.25)


@pytest.mark.parametrize("r, depth", [(0.0, 3), (0.25, 0)])
def test_no_reflection_when_r_is_zero_or_depth_is_spent(r, depth):
    scene = mirror_scene(r)
    opts = RenderOptions(width=4, height=4)
    assert trace_ray(O, Z, 1.0, INF, depth, scene, opts) == (200.0, 0.0, 0.0)
    assert trace_ray(O, Z, 1.0, INF, depth, scene, opts) == trace_ray_local(O, Z, 1.0, INF, scene, opts)


def test_depth_zero_is_listing_4_2_on_every_pixel():
    scene = cgfs.load_scene(SHIPPED_SCENES[0])
    opts = cgfs.resolve_options(scene, width=24, height=24, recursion_depth=0)
    for x in range(-12, 12):
        for y in range(-12, 12):
            D = cgfs.listing.canvas_to_viewport(x, y, scene, opts)
            assert trace_ray(O, D, 1.0, INF, 0, scene, opts) == trace_ray_local(O, D, 1.0, INF, scene, opts)


def facing_mirrors():
    """Two perfect mirrors face each other along x; the camera looks between them."""
    a = Sphere(center=(-2.0, 0.0, 5.0), radius=1.5, color=(255.0, 0.0, 0.0), reflective=1.0)
    b = Sphere(center=(2.0, 0.0, 5.0), radius=1.5, color=(0.0, 0.0, 255.0), reflective=1.0)
    return Scene(spheres=(a, b), lights=(AmbientLight(0.5),), background=(40.0, 40.0, 40.0))


def test_two_facing_mirrors_terminate_at_depth_50_on_both_backends():
    scene = facing_mirrors()
    opts = RenderOptions(width=32, height=16, recursion_depth=50)
    fast = cgfs.render(scene, opts, backend="fast").canvas
    listing = cgfs.render(scene, opts, backend="listing").canvas
    assert np.isfinite(fast).all()
    assert np.array_equal(fast, listing)


def test_a_perfect_mirror_shows_only_what_it_reflects():
    # r = 1 weighs the local colour by 0: the head-on reflection sees only the background
    scene = mirror_scene(1.0, background=(10.0, 20.0, 30.0))
    assert trace_ray(O, Z, 1.0, INF, 1, scene, RenderOptions(width=4, height=4)) == (10.0, 20.0, 30.0)


def test_higher_recursion_changes_less_and_less():
    scene = cgfs.load_scene(SHIPPED_SCENES[-1])
    images = [np.asarray(cgfs.render(scene, width=120, height=120, recursion_depth=r), dtype=int) for r in range(6)]
    changes = [np.abs(images[r + 1] - images[r]).mean() for r in range(5)]
    assert changes[0] > 0
    assert all(later <= earlier for earlier, later in zip(changes, changes[1:]))
