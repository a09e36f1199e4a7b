"""Chapter 2's listings (cgfs.basic_raytracing): TraceRay's flat colours and the main loop's ray, by hand."""

import numpy as np
import pytest

import cgfs
from cgfs import RenderOptions, Scene, Sphere
from cgfs.basic_raytracing import INF, camera_ray, trace_ray

RED = Sphere(center=(0.0, 0.0, 5.0), radius=1.0, color=(255.0, 0.0, 0.0))
GREEN = Sphere(center=(0.0, 0.0, 3.0), radius=1.0, color=(0.0, 255.0, 0.0))
GREY = (128.0, 128.0, 128.0)
O, Z = (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
OPTIONS = RenderOptions(width=8, height=8)


def test_trace_ray_returns_the_nearest_sphere_s_own_colour_whatever_the_order():
    for spheres in ((RED, GREEN), (GREEN, RED)):
        scene = Scene(spheres=spheres, lights=(), background=GREY)
        assert trace_ray(O, Z, 1.0, INF, scene, OPTIONS) == GREEN.color


def test_trace_ray_returns_the_background_when_nothing_is_hit():
    scene = Scene(spheres=(RED,), lights=(), background=GREY)
    assert trace_ray(O, (0.0, 1.0, 0.0), 1.0, INF, scene, OPTIONS) == GREY


def test_trace_ray_ignores_hits_outside_t_min_t_max():
    scene = Scene(spheres=(GREEN,), lights=(), background=GREY)
    assert trace_ray(O, Z, 1.0, 1.5, scene, OPTIONS) == GREY  # the sphere's front is at t = 2
    assert trace_ray(O, Z, 4.5, INF, scene, OPTIONS) == GREY  # and its back at t = 4
    assert trace_ray(O, Z, 3.0, INF, scene, OPTIONS) == GREEN.color  # t = 4 lies in (3, inf)


def test_trace_ray_takes_no_light_into_account():
    dark = Scene(spheres=(GREEN,), lights=(), background=GREY)
    lit = Scene(spheres=(GREEN,), lights=(cgfs.AmbientLight(0.2),), background=GREY)
    assert trace_ray(O, Z, 1.0, INF, dark, OPTIONS) == trace_ray(O, Z, 1.0, INF, lit, OPTIONS) == GREEN.color


def test_camera_ray_starts_at_the_camera_and_goes_through_the_viewport():
    scene = Scene(spheres=(), lights=(), camera_position=(1.0, 2.0, 3.0), projection_distance=2.0)
    assert camera_ray(4, -2, scene, OPTIONS) == ((1.0, 2.0, 3.0), (0.5, -0.25, 2.0))


@pytest.mark.parametrize("backend", ["listing", "fast", "numpy"])
def test_an_unlit_render_paints_flat_colours(backend):
    scene = Scene(spheres=(GREEN,), lights=(cgfs.PointLight(1.0, (0.0, 5.0, 0.0)),), background=GREY)
    pixels = cgfs.render(scene, width=20, height=20, lighting="none", backend=backend).pixels
    colours = {tuple(int(c) for c in p) for p in pixels.reshape(-1, 3)}
    assert colours == {(0, 255, 0), (128, 128, 128)}
    assert np.array_equal(pixels[10, 10], [0, 255, 0]) and np.array_equal(pixels[0, 0], [128, 128, 128])
