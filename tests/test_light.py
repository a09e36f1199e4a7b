"""Chapter 3's listings (cgfs.light): ComputeLighting's terms (3-1, 3-2) and TraceRay's P, N, V (3-3)."""

import math

import pytest

import cgfs
from cgfs import AmbientLight, DirectionalLight, PointLight, RenderOptions, Scene, Sphere
from cgfs import listing as chapter4
from cgfs.light import INF, compute_lighting, trace_ray

from .paths import scene_path

WHITE = (255.0, 255.0, 255.0)
# A point on top of a unit sphere at the origin, facing up, seen from above.
P, N, V = (0.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)
FLOOR = Sphere(center=(0.0, 0.0, 0.0), radius=1.0, color=WHITE)
OPTIONS = RenderOptions(width=8, height=8)


def lighting(lights, s=-1.0, spheres=(FLOOR,)):
    return compute_lighting(P, N, V, s, Scene(spheres=tuple(spheres), lights=tuple(lights)), OPTIONS)


def test_ambient_light_adds_its_intensity_everywhere():
    assert lighting([AmbientLight(0.2), AmbientLight(0.1)]) == pytest.approx(0.3)


def test_diffuse_term_is_the_cosine_between_n_and_l():
    # point light at 45 degrees from the normal: i cos 45
    assert lighting([PointLight(0.6, (1.0, 2.0, 0.0))]) == pytest.approx(0.6 * math.cos(math.pi / 4))
    # a directional light's L is its direction, wherever P is; its length does not matter
    assert lighting([DirectionalLight(0.5, (0.0, 7.0, 0.0))]) == pytest.approx(0.5)


def test_a_light_behind_the_surface_adds_nothing():
    assert lighting([PointLight(0.6, (0.0, -3.0, 0.0)), DirectionalLight(0.4, (0.0, -1.0, 0.0))]) == 0.0


def test_a_point_light_does_not_dim_with_distance():
    assert lighting([PointLight(0.6, (0.0, 2.0, 0.0))]) == lighting([PointLight(0.6, (0.0, 2000.0, 0.0))]) == 0.6


def test_specular_term_is_the_cosine_between_r_and_v_to_the_power_s():
    # L = (1, 1, 0): diffuse cos 45; R = 2 N <N, L> - L = (-1, 1, 0); V = (-1, 1, 0) too: specular (cos 0)^s = 1
    light = DirectionalLight(1.0, (1.0, 1.0, 0.0))
    v = (-1.0, 1.0, 0.0)
    scene = Scene(spheres=(FLOOR,), lights=(light,))
    assert compute_lighting(P, N, v, 10.0, scene, OPTIONS) == pytest.approx(math.cos(math.pi / 4) + 1.0)
    # seen from straight above, R and V are 45 degrees apart: cos(45)^s
    assert lighting([light], s=10.0) == pytest.approx(math.cos(math.pi / 4) + math.cos(math.pi / 4) ** 10)


def test_s_minus_one_is_listing_3_1_no_highlight():
    light = DirectionalLight(1.0, (1.0, 1.0, 0.0))
    assert lighting([light], s=-1.0) == pytest.approx(math.cos(math.pi / 4))


def test_chapter_3_casts_no_shadows_where_chapter_4_does():
    blocker = Sphere(center=(0.0, 2.0, 0.0), radius=0.5, color=WHITE)
    scene = Scene(spheres=(FLOOR, blocker), lights=(PointLight(0.6, (0.0, 3.0, 0.0)),))
    assert compute_lighting(P, N, V, 500.0, scene, OPTIONS) == pytest.approx(0.6 + 1.0 * 0.6)
    assert chapter4.compute_lighting(P, N, V, 500.0, scene, OPTIONS) == 0.0


def test_chapter_3_s_trace_ray_is_listing_4_2_with_no_shadow_ray_ever_blocked():
    scene = cgfs.load_scene(scene_path("official-specular-demo"))
    options = cgfs.resolve_options(scene, width=12, height=12)
    never_blocked = cgfs.resolve_options(scene, width=12, height=12, shadow_epsilon=1e9)  # t_min beyond every root
    for x in range(-6, 6):
        for y in range(-6, 6):
            D = chapter4.canvas_to_viewport(x, y, scene, options)
            got = trace_ray((0.0, 0.0, 0.0), D, 1.0, INF, scene, options)
            assert got == chapter4.trace_ray_local((0.0, 0.0, 0.0), D, 1.0, INF, scene, never_blocked), (x, y)


def test_trace_ray_shades_the_sphere_colour_with_lighting_at_p_n_and_v():
    scene = Scene(spheres=(Sphere((0.0, 0.0, 3.0), 1.0, (100.0, 200.0, 50.0), specular=10.0),),
                  lights=(AmbientLight(0.25), DirectionalLight(0.5, (0.0, 0.0, -1.0))), background=WHITE)
    # head on: P = (0, 0, 2), N = (0, 0, -1), V = -D; diffuse cos 0 and specular (cos 0)^10
    assert trace_ray((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 1.0, INF, scene, OPTIONS) == (125.0, 250.0, 62.5)
    assert trace_ray((0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 1.0, INF, scene, OPTIONS) == WHITE
