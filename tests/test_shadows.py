"""ComputeLighting with the shadow check (listing 4.3)."""

import math

import numpy as np
import pytest

import cgfs
from cgfs import AmbientLight, DirectionalLight, PointLight, RenderOptions, Scene, Sphere
from cgfs.listing import compute_lighting

from .paths import SCENES_DIR

WHITE = (255.0, 255.0, 255.0)
# A point on top of a unit sphere at the origin, facing up, seen from above.
P, N, V = (0.0, 1.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)
FLOOR = Sphere(center=(0.0, 0.0, 0.0), radius=1.0, color=WHITE)


def lighting(lights, blockers=(), **opts):
    scene = Scene(spheres=(FLOOR, *blockers), lights=tuple(lights))
    return compute_lighting(P, N, V, -1.0, scene, RenderOptions(width=8, height=8, **opts))


def test_unblocked_point_light_lights_fully():
    # the light straight above P: cos = 1
    assert lighting([PointLight(0.6, (0.0, 3.0, 0.0))]) == pytest.approx(0.6)


def test_sphere_between_point_and_point_light_casts_a_shadow():
    blocker = Sphere(center=(0.0, 2.0, 0.0), radius=0.5, color=WHITE)
    assert lighting([AmbientLight(0.2), PointLight(0.6, (0.0, 3.0, 0.0))], [blocker]) == pytest.approx(0.2)


def test_sphere_beyond_the_point_light_casts_no_shadow():
    # the shadow ray stops at t = 1, the light; this blocker sits at t = 2
    beyond = Sphere(center=(0.0, 5.0, 0.0), radius=0.5, color=WHITE)
    assert lighting([PointLight(0.6, (0.0, 3.0, 0.0))], [beyond]) == pytest.approx(0.6)


def test_directional_light_is_blocked_by_anything_along_its_ray():
    far_away = Sphere(center=(0.0, 1000.0, 0.0), radius=0.5, color=WHITE)
    light = DirectionalLight(0.4, (0.0, 1.0, 0.0))
    assert lighting([light]) == pytest.approx(0.4)
    assert lighting([light], [far_away]) == 0.0


def test_specular_highlight_takes_the_listing_formula():
    # L = (1, 1, 0) from P: diffuse cos 45 deg; R = 2 N <N, L> - L = (-1, 1, 0); <R, V> / |R||V| = cos 45 deg
    scene = Scene(spheres=(FLOOR,), lights=(DirectionalLight(1.0, (1.0, 1.0, 0.0)),))
    got = compute_lighting(P, N, V, 10.0, scene, RenderOptions(width=8, height=8))
    c = 1 / math.sqrt(2)
    assert got == pytest.approx(c + c**10)


def test_light_shining_from_behind_adds_nothing():
    assert lighting([DirectionalLight(0.5, (0.0, -1.0, 0.0))]) == 0.0


@pytest.mark.parametrize("interval", ["closed", "open"])
def test_t_min_zero_makes_a_lit_sphere_shadow_itself(interval):
    """Shadow acne: with t_min = 0 many surface points find their own sphere."""
    scene = Scene(
        spheres=(Sphere(center=(0.0, 0.0, 3.0), radius=1.0, color=WHITE),),
        lights=(DirectionalLight(1.0, (0.0, 0.0, -1.0)),),  # from the camera: the whole visible side is lit
        background=(0.0, 0.0, 0.0),
    )
    clean = np.asarray(cgfs.render(scene, width=96, height=96, shadow_epsilon=0.001, interval=interval))
    acne = np.asarray(cgfs.render(scene, width=96, height=96, shadow_epsilon=0.0, interval=interval))
    lit = clean.any(axis=2)
    speckled = lit & ~acne.any(axis=2)
    assert lit.mean() > 0.2
    assert speckled.sum() / lit.sum() > 0.1, "t_min = 0 should shadow a large share of lit points"
    assert not (acne.any(axis=2) & ~lit).any(), "acne only removes light, never adds it"


def test_acne_on_the_shadows_demo_differs_between_the_conventions():
    scene = cgfs.load_scene(SCENES_DIR / "official-shadows-demo.toml")
    kw = dict(width=150, height=150, shadow_epsilon=0.0)
    open_ = np.asarray(cgfs.render(scene, interval="open", **kw))
    closed = np.asarray(cgfs.render(scene, interval="closed", **kw))
    share = (open_ != closed).any(axis=2).mean()
    assert share > 0.01  # about 7% of pixels at 600 x 600
    kw["shadow_epsilon"] = 0.001
    assert np.array_equal(
        np.asarray(cgfs.render(scene, interval="open", **kw)), np.asarray(cgfs.render(scene, interval="closed", **kw))
    )
