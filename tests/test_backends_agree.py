"""The fast backend reproduces the listing backend bit for bit, in every chapter's model."""

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import cgfs
from cgfs import AmbientLight, DirectionalLight, PointLight, RenderOptions, Scene, Sphere

from .paths import EVERY_SHIPPED_SCENE


def both(scene, options):
    fast = cgfs.render(scene, options, backend="fast")
    listing = cgfs.render(scene, options, backend="listing")
    return fast, listing


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
def test_shipped_scenes_agree_for_every_setting(path):
    """``fast`` (the compiled kernel where numba is installed) and the numpy twin, each against the listing."""
    scene = cgfs.load_scene(path)
    for interval, epsilon, depth in itertools.product(["closed", "open"], [0.0, 0.001], range(6)):
        options = cgfs.resolve_options(
            scene, width=48, height=40, interval=interval, shadow_epsilon=epsilon,
            reflection_epsilon=epsilon or 0.001, recursion_depth=depth,
        )
        fast, listing = both(scene, options)
        twin = cgfs.render(scene, options, backend="numpy")
        assert twin.renderer == "numpy"
        for other in (fast, twin):
            assert np.array_equal(other.pixels, listing.pixels), (other.renderer, interval, epsilon, depth)
            assert np.array_equal(other.canvas, listing.canvas), (other.renderer, interval, epsilon, depth)


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
def test_shipped_scenes_agree_in_every_chapter_s_model(path):
    """Each scene under every lighting, with and without shadows, at r = 0 and 2."""
    scene = cgfs.load_scene(path)
    for lighting, shadows, depth in itertools.product(["none", "diffuse", "specular"], [False, True], [0, 2]):
        options = cgfs.resolve_options(
            scene, width=40, height=30, lighting=lighting, shadows=shadows, recursion_depth=depth
        )
        fast, listing = both(scene, options)
        assert np.array_equal(fast.canvas, listing.canvas), (lighting, shadows, depth)


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
def test_shipped_scenes_agree_at_their_own_size(path):
    scene = cgfs.load_scene(path)
    options = cgfs.resolve_options(scene, width=150, height=150)
    fast, listing = both(scene, options)
    assert np.array_equal(fast.canvas, listing.canvas)


# ---- randomized scenes ----

coordinate = st.floats(-6, 6, allow_nan=False, allow_subnormal=False)
vec = st.tuples(coordinate, coordinate, coordinate)
channel = st.floats(0, 255, allow_nan=False)
colour = st.tuples(channel, channel, channel)

sphere = st.builds(
    Sphere,
    center=st.tuples(coordinate, coordinate, st.floats(-2, 12)),
    radius=st.floats(0.1, 4),
    color=colour,
    specular=st.sampled_from([-1.0, 0.0, 1.0, 10.0, 500.0]) | st.floats(0.5, 200),
    reflective=st.sampled_from([0.0, 1.0]) | st.floats(0, 1),
)
light = st.one_of(
    st.builds(AmbientLight, st.floats(0, 1)),
    st.builds(PointLight, st.floats(0, 1), vec),
    # the scene-file rule for directions: <d, d> > 0
    st.builds(DirectionalLight, st.floats(0, 1), vec.filter(lambda v: v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 0)),
)


def rotation(axis, angle):
    """The rotation by ``angle`` about ``axis`` (Rodrigues' formula), as rows."""
    norm = math.sqrt(sum(a * a for a in axis))
    x, y, z = (a / norm for a in axis)
    c, s, t = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return (
        (t * x * x + c, t * x * y - s * z, t * x * z + s * y),
        (t * x * y + s * z, t * y * y + c, t * y * z - s * x),
        (t * x * z - s * y, t * y * z + s * x, t * z * z + c),
    )


#: The camera demo's matrix, as it writes it: not exactly orthonormal.
DEMO_ROTATION = ((0.7071, 0.0, -0.7071), (0.0, 1.0, 0.0), (0.7071, 0.0, 0.7071))
camera_rotation = (
    st.just(cgfs.scene.IDENTITY)
    | st.just(DEMO_ROTATION)
    | st.builds(rotation, vec.filter(lambda v: sum(a * a for a in v) > 0.01), st.floats(-math.pi, math.pi))
)
scenes = st.builds(
    Scene,
    spheres=st.lists(sphere, min_size=0, max_size=5).map(tuple),
    lights=st.lists(light, min_size=0, max_size=4).map(tuple),
    background=colour,
    camera_position=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    camera_rotation=camera_rotation,
)
options = st.builds(
    RenderOptions,
    width=st.integers(1, 13),
    height=st.integers(1, 11),
    recursion_depth=st.integers(0, 5),
    shadow_epsilon=st.sampled_from([0.0, 0.001]) | st.floats(0, 0.5),
    reflection_epsilon=st.sampled_from([0.0, 0.001]) | st.floats(0, 0.5),
    interval=st.sampled_from(["closed", "open"]),
    lighting=st.sampled_from(["none", "diffuse", "specular"]),
    shadows=st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(scene=scenes, options=options)
def test_random_scenes_agree(scene, options):
    fast, listing = both(scene, options)
    assert np.array_equal(fast.canvas, listing.canvas)


def test_degenerate_lights_agree():
    """A point light exactly on the surface: L = 0 at the points it touches."""
    ball = Sphere(center=(0.0, 0.0, 3.0), radius=1.0, color=(200.0, 100.0, 50.0), specular=10.0, reflective=0.5)
    scene = Scene(
        spheres=(ball,),
        lights=(PointLight(0.5, (0.0, 0.0, 2.0)), DirectionalLight(0.5, (0.0, 0.0, -1.0))),
    )
    fast, listing = both(scene, RenderOptions(width=10, height=10))  # the centre ray hits (0, 0, 2)
    assert np.array_equal(fast.canvas, listing.canvas)


def test_overflowing_values_agree_without_warnings():
    """Intensities near the float limit overflow to inf in both backends; numpy stays quiet in every thread."""
    import warnings

    ball = Sphere(center=(0.0, 0.0, 3.0), radius=1.0, color=(255.0, 255.0, 255.0), specular=1e6, reflective=0.5)
    lights = (DirectionalLight(1e308, (0.0, 0.0, -1.0)), DirectionalLight(1e308, (0.3, 0.0, -1.0)))
    scene = Scene(spheres=(ball,), lights=lights)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fast = cgfs.render(scene, RenderOptions(300, 300), backend="fast")  # several chunks, two threads
    assert np.isinf(fast.canvas).any()
    small = RenderOptions(12, 12)
    assert np.array_equal(
        cgfs.render(scene, small, backend="fast").canvas, cgfs.render(scene, small, backend="listing").canvas
    )
