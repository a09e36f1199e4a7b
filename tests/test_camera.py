"""Chapter 5's camera (cgfs.camera, listing 5-1): the rotation times CanvasToViewport, from the camera's position."""

import math

import numpy as np
import pytest

import cgfs
from cgfs import RenderOptions, Scene
from cgfs.basic_raytracing import canvas_to_viewport
from cgfs.camera import camera_ray, multiply_mv
from cgfs.model import camera_frame

from .paths import scene_path

DEMO_ROTATION = ((0.7071, 0.0, -0.7071), (0.0, 1.0, 0.0), (0.7071, 0.0, 0.7071))
QUARTER_TURN = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))  # 90 degrees about +y: +z turns to +x


def test_multiply_mv_takes_each_row_s_dot_product_with_the_vector():
    assert multiply_mv(cgfs.scene.IDENTITY, (1.5, -2.0, 3.0)) == (1.5, -2.0, 3.0)
    assert multiply_mv(QUARTER_TURN, (0.0, 0.0, 1.0)) == (1.0, 0.0, 0.0)
    assert multiply_mv(DEMO_ROTATION, (0.0, 0.0, 1.0)) == (-0.7071, 0.0, 0.7071)
    assert multiply_mv(((1.0, 2.0, 3.0), (4.0, 5.0, 6.0), (7.0, 8.0, 9.0)), (1.0, 0.0, -1.0)) == (-2.0, -2.0, -2.0)


def test_camera_ray_rotates_the_direction_and_starts_at_the_camera():
    scene = Scene(spheres=(), lights=(), camera_position=(3.0, 0.0, 1.0), camera_rotation=DEMO_ROTATION)
    options = RenderOptions(width=600, height=600)
    O, D = camera_ray(150, -60, scene, options)
    assert O == (3.0, 0.0, 1.0)
    assert D == multiply_mv(DEMO_ROTATION, canvas_to_viewport(150, -60, scene, options))
    assert D == (0.25 * 0.7071 - 0.7071, -0.1, 0.25 * 0.7071 + 0.7071)


def test_the_demo_s_matrix_is_used_as_written():
    scene = cgfs.load_scene(scene_path("official-camera-demo"))
    assert scene.camera_rotation == DEMO_ROTATION  # not orthonormalised: rows of length 0.99998
    assert math.hypot(*scene.camera_rotation[0]) == pytest.approx(0.99999, abs=1e-5)


@pytest.mark.parametrize("backend", ["listing", "fast"])
def test_a_quarter_turn_sees_what_the_unturned_camera_sees_of_the_turned_scene(backend):
    """With a matrix of 0s and 1s both pictures take the same products, in a different order."""
    scene = cgfs.load_scene(scene_path("official-reflections-demo"))
    from dataclasses import replace

    turned = replace(scene, camera_position=(-4.0, 0.5, 3.5), camera_rotation=QUARTER_TURN)
    options = cgfs.resolve_options(scene, width=60, height=60)
    moved = cgfs.render(turned, options, backend=backend).pixels.astype(int)
    framed = cgfs.render(camera_frame(turned), options, backend=backend).pixels.astype(int)
    assert np.abs(moved - framed).max() <= 1
    assert (moved != framed).any(axis=2).mean() < 0.001
    # and the picture is not the unturned one, nor the one with the rotation transposed
    for wrong in (cgfs.scene.IDENTITY, tuple(zip(*QUARTER_TURN))):
        other = cgfs.render(replace(turned, camera_rotation=wrong), options, backend=backend).pixels.astype(int)
        assert (other != moved).any(axis=2).mean() > 0.2


def test_the_demo_s_camera_sees_nearly_what_the_unturned_camera_sees_of_the_turned_scene():
    """The demo's matrix is 2e-5 short of a rotation: the two pictures differ on a few silhouette pixels at most."""
    scene = cgfs.load_scene(scene_path("official-camera-demo"))
    options = cgfs.resolve_options(scene, width=150, height=150)
    moved = cgfs.render(scene, options).pixels.astype(int)
    framed = cgfs.render(camera_frame(scene), options).pixels.astype(int)
    assert (np.abs(moved - framed).max(axis=2) > 1).mean() < 0.002
