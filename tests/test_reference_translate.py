"""Scene translation: camera orientation, pixel-corner rays, XML that Mitsuba loads back."""

import math
from dataclasses import replace

import numpy as np
import pytest

import cgfs
from cgfs.reference import translate
from cgfs.scene import AmbientLight, Scene, Sphere

from .paths import scene_path


@pytest.fixture(scope="module")
def mi():
    from cgfs.reference.variants import activate

    activate()
    import mitsuba

    return mitsuba


def asymmetric_scene() -> Scene:
    """Red on the right (+x), blue at the top (+y), nothing mirrored onto itself."""
    return Scene(
        spheres=(
            Sphere(center=(1.2, 0.0, 4.0), radius=0.5, color=(255.0, 0.0, 0.0)),
            Sphere(center=(0.0, 1.2, 4.0), radius=0.5, color=(0.0, 0.0, 255.0)),
        ),
        lights=(AmbientLight(1.0),),
        background=(0.0, 0.0, 0.0),
        name="asymmetric",
    )


def _sensor_rays(mi, scene, options, principal_point=True):
    """Directions of the rays Mitsuba's sensor traces through each pixel centre, (H, W, 3)."""
    sensor_dict = translate.sensor_dict(scene, options)
    if not principal_point:
        sensor_dict = {k: v for k, v in sensor_dict.items() if not k.startswith("principal_point")}
    sensor = mi.load_dict(sensor_dict)
    width, height = options.width, options.height
    directions = np.zeros((height, width, 3))
    for row in range(height):
        for column in range(width):
            position = mi.Point2f((column + 0.5) / width, (row + 0.5) / height)
            ray, _ = sensor.sample_ray(0.0, 0.5, position, mi.Point2f(0.5, 0.5))
            directions[row, column] = np.array(ray.d, dtype=np.float64).ravel()
    return directions


def _canvas_to_viewport_directions(scene, options):
    from cgfs import listing

    width, height = options.width, options.height
    directions = np.zeros((height, width, 3))
    for row in range(height):
        for column in range(width):
            D = listing.canvas_to_viewport(column - width / 2, height / 2 - row - 1, scene, options)
            directions[row, column] = np.array(D) / math.sqrt(sum(c * c for c in D))
    return directions


@pytest.mark.parametrize("side", [12, 13], ids=["even", "odd"])
def test_a_turned_sensor_s_rays_are_listing_5_1_s(mi, side):
    """The sensor carries the camera's matrix as written: its rays are rotation times CanvasToViewport's."""
    from cgfs.camera import camera_ray

    scene = cgfs.load_scene(scene_path("official-camera-demo"))
    options = cgfs.RenderOptions(width=side, height=side)
    theirs = _sensor_rays(mi, scene, options)
    ours = np.zeros_like(theirs)
    for row in range(side):
        for column in range(side):
            _, D = camera_ray(column - side / 2, side / 2 - row - 1, scene, options)
            ours[row, column] = np.array(D) / math.sqrt(sum(c * c for c in D))
    lengths = np.linalg.norm(theirs, axis=2)  # the matrix as written scales directions by up to 0.99999
    assert np.abs(ours - theirs / lengths[:, :, None]).max() < 1e-6
    assert 1e-6 < np.abs(lengths - 1).max() < 2e-5
    sensor = mi.load_dict(translate.sensor_dict(scene, options))
    held = np.array(sensor.world_transform().matrix, dtype=np.float64).reshape(-1, 4, 4)[0]
    assert np.abs(held[:3, :3] @ np.diag([-1.0, 1.0, 1.0]) - np.array(scene.camera_rotation)).max() < 1e-7
    assert held[:3, 3].tolist() == [3.0, 0.0, 1.0]


@pytest.mark.parametrize("side", [12, 13], ids=["even", "odd"])
def test_sensor_rays_pass_through_the_pixel_corners(mi, side):
    scene = asymmetric_scene()
    options = cgfs.RenderOptions(width=side, height=side)
    pixel = scene.viewport_width / options.width

    def on_plane(directions):  # where each ray meets the projection plane z = d
        return directions[:, :, :2] / directions[:, :, 2:3] * scene.projection_distance

    ours = on_plane(_canvas_to_viewport_directions(scene, options))
    theirs = on_plane(_sensor_rays(mi, scene, options))
    assert np.abs(ours - theirs).max() < 1e-5 * pixel * options.width
    # Without the half-pixel shift the rays would pass through the centres:
    centred = on_plane(_sensor_rays(mi, scene, options, principal_point=False))
    assert np.allclose(centred - ours, [0.5 * pixel, 0.5 * pixel], atol=1e-5)


def test_camera_is_not_mirrored(mi):
    """Right stays right and up stays up, in both renderers."""
    from cgfs.reference.matched import render_matched

    scene = asymmetric_scene()
    options = cgfs.RenderOptions(width=40, height=40, recursion_depth=0)
    for canvas in (cgfs.render_canvas(scene, options), render_matched(scene, options).canvas):
        red = canvas[:, :, 0] > 128
        blue = canvas[:, :, 2] > 128
        rows, columns = np.nonzero(red)
        assert red.any() and columns.min() >= 20  # red only in the right half
        rows, columns = np.nonzero(blue)
        assert blue.any() and rows.max() < 20  # blue only in the upper half (row 0 at the top)
        assert np.abs(columns.mean() - 19.5) < 2  # and centred left-right


def test_fov_is_two_atan_half_viewport_over_distance():
    scene = replace(asymmetric_scene(), viewport_width=2.0, viewport_height=2.0, projection_distance=1.0)
    assert translate.field_of_view_degrees(scene) == pytest.approx(90.0)
    assert translate.field_of_view_degrees(asymmetric_scene()) == pytest.approx(math.degrees(2 * math.atan(0.5)))


def test_pixel_aspect_is_one_for_square_pixels():
    assert translate.pixel_aspect(asymmetric_scene(), cgfs.RenderOptions(width=40, height=40)) == 1.0
    assert translate.pixel_aspect(asymmetric_scene(), cgfs.RenderOptions(width=40, height=20)) == 2.0


def test_strengths_are_pi_times_the_chapter_intensity():
    scene = cgfs.load_scene(scene_path("official-reflections-demo"))
    emitters = translate.emitter_dicts(scene)
    assert emitters["light_1"]["intensity"]["value"][0] == pytest.approx(math.pi * 0.6)
    assert emitters["light_2"]["irradiance"]["value"][0] == pytest.approx(math.pi * 0.2)
    assert emitters["light_2"]["direction"] == [-1.0, -4.0, -4.0]
    assert emitters["ambient"]["radiance"]["value"][0] == pytest.approx(0.2)
    bsdf = translate.shape_dicts(scene)["sphere_3"]["bsdf"]
    assert bsdf["type"] == "blendbsdf" and bsdf["weight"] == 0.5


def test_exported_xml_loads_and_renders_like_the_dictionary(mi, tmp_path):
    from cgfs.reference.physical import physical_scene_dict

    scene = cgfs.load_scene(scene_path("official-reflections-demo"))
    options = cgfs.RenderOptions(width=24, height=24, recursion_depth=1)
    as_dict = physical_scene_dict(scene, options, spp=1, jitter=False)
    path = translate.export_xml(as_dict, tmp_path / "scene.xml")
    loaded = mi.load_file(str(path))
    assert sorted(s.id() for s in loaded.shapes()) == [f"sphere_{k}" for k in range(4)]
    assert sorted(e.id() for e in loaded.emitters()) == ["ambient", "light_1", "light_2"]
    from_xml = np.array(mi.render(loaded, spp=1, seed=0))
    from_dict = np.array(mi.render(mi.load_dict(as_dict), spp=1, seed=0))
    assert np.array_equal(from_xml, from_dict)


@pytest.mark.parametrize(
    "stem, changes",
    [("", {}), ("official-camera-demo", {}), ("official-basic-demo", {}),
     ("official-reflections-demo", dict(lighting="diffuse", shadows=False))],
    ids=["asymmetric", "turned-camera", "unlit", "diffuse-no-shadows"],
)
def test_matched_xml_loads_once_the_plugin_is_registered(mi, tmp_path, stem, changes):
    from cgfs.reference import matched

    scene = cgfs.load_scene(scene_path(stem)) if stem else asymmetric_scene()
    options = cgfs.resolve_options(scene, width=16, height=16, recursion_depth=1, **changes)
    path = translate.export_xml(
        translate.scene_dict(scene, options, matched.integrator_dict(scene, options)), tmp_path / "matched.xml"
    )
    loaded = mi.load_file(str(path))
    image = np.array(mi.render(loaded, spp=1))[:, :, :3]
    # a scene loaded from XML has no occluder scenes: every ray asks the full scene
    without_occluders = matched.PrecisionMeasures(exclude_origin=False)
    assert np.allclose(image, matched.render_matched(scene, options, without_occluders).canvas, atol=1e-3)


@pytest.mark.parametrize(
    "changes",
    [
        dict(camera_position=(0.5, 0.3, -1.0), viewport_width=2.0, viewport_height=2.0, projection_distance=1.5),
        dict(spheres=()),
        dict(lights=()),
    ],
    ids=["moved-camera-wide-viewport", "no-spheres", "no-lights"],
)
def test_translation_follows_camera_viewport_and_empty_scenes(mi, changes):
    from cgfs.reference import compare
    from cgfs.reference.matched import render_matched

    base = cgfs.load_scene(scene_path("book-online"))
    scene = replace(base, **changes)
    options = cgfs.resolve_options(scene, width=48, height=48, recursion_depth=1)
    ours = cgfs.quantize(cgfs.render_canvas(scene, options))
    theirs = cgfs.quantize(render_matched(scene, options).canvas)
    assert compare.ssim(ours, theirs) >= 0.99
