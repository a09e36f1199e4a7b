"""Scene files: the shipped ones load, malformed ones get one-line errors."""

import pytest

import cgfs
from cgfs import SceneError

from .paths import EVERY_SHIPPED_SCENE, SHIPPED_SCENES

GOOD = """
background = [0, 0, 0]
[canvas]
width = 64
height = 48
[viewport]
width = 1.0
height = 0.75
distance = 1.0
[camera]
position = [0, 0, 0]
[render]
recursion_depth = 2
shadow_epsilon = 0.01
reflection_epsilon = 0.002
interval = "open"
[[sphere]]
center = [0, -1, 3]
radius = 1
color = [255, 0, 0]
specular = 500
reflective = 0.2
[[light]]
type = "ambient"
intensity = 0.2
[[light]]
type = "point"
intensity = 0.6
position = [2, 1, 0]
[[light]]
type = "directional"
intensity = 0.2
direction = [1, 4, 4]
"""

SPHERE = '[[sphere]]\ncenter = [0, 0, 3]\nradius = 1\ncolor = [255, 0, 0]\n'


def test_every_shipped_scene_loads_and_says_where_it_comes_from():
    assert {p.stem for p in SHIPPED_SCENES} == {
        "seed-printed", "book-online", "official-shadows-demo", "official-reflections-demo"}
    for path in SHIPPED_SCENES:
        scene = cgfs.load_scene(path)
        assert len(scene.spheres) == 4 and len(scene.lights) == 3
        assert path.read_text().startswith("#"), f"{path.name} should open with a comment on its origin"


def test_every_chapter_s_scene_loads_and_says_where_it_comes_from():
    assert {p.parent.parent.name[:2] for p in EVERY_SHIPPED_SCENE} == {"02", "03", "04", "05"}
    for path in EVERY_SHIPPED_SCENE:
        cgfs.load_scene(path)
        assert path.read_text().startswith("#"), f"{path.name} should open with a comment on its origin"


def test_the_chapters_keys_round_trip(scene_file):
    text = (
        '[render]\nlighting = "diffuse"\nshadows = false\n'
        "[camera]\nposition = [3, 0, 1]\nrotation = [[0.7071, 0, -0.7071], [0, 1, 0], [0.7071, 0, 0.7071]]\n"
    )
    scene = cgfs.load_scene(scene_file(text))
    assert scene.camera_rotation == ((0.7071, 0.0, -0.7071), (0.0, 1.0, 0.0), (0.7071, 0.0, 0.7071))
    options = cgfs.resolve_options(scene)
    assert (options.lighting, options.shadows) == (cgfs.options.Lighting.DIFFUSE, False)
    assert cgfs.resolve_options(scene, lighting="none", shadows=True).shadows is True
    plain = cgfs.loads_scene("")
    assert plain.camera_rotation == cgfs.scene.IDENTITY
    assert (cgfs.resolve_options(plain).lighting.value, cgfs.resolve_options(plain).shadows) == ("specular", True)


def test_a_scene_built_in_python_is_held_to_the_camera_rule():
    from dataclasses import replace

    skewed = replace(cgfs.loads_scene(""), camera_rotation=((1.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 1.0)))
    with pytest.raises(SceneError, match=r"<Scene>: \[camera\], key 'rotation': must be a rotation matrix"):
        cgfs.render(skewed, width=4, height=4)


def test_full_schema_round_trip(scene_file):
    scene = cgfs.load_scene(scene_file(GOOD, "full.toml"))
    assert scene.name == "full"
    assert scene.background == (0.0, 0.0, 0.0)
    assert (scene.canvas_width, scene.canvas_height) == (64, 48)
    assert scene.viewport_height == 0.75
    assert scene.spheres[0] == cgfs.Sphere((0.0, -1.0, 3.0), 1.0, (255.0, 0.0, 0.0), 500.0, 0.2)
    assert scene.lights == (
        cgfs.AmbientLight(0.2), cgfs.PointLight(0.6, (2.0, 1.0, 0.0)), cgfs.DirectionalLight(0.2, (1.0, 4.0, 4.0)))
    options = cgfs.resolve_options(scene)
    assert options == cgfs.RenderOptions(64, 48, 2, 0.01, 0.002, "open")


def test_defaults_when_tables_are_omitted(scene_file):
    scene = cgfs.load_scene(scene_file(SPHERE))
    assert scene.background == (255.0, 255.0, 255.0)
    assert scene.spheres[0].specular == -1.0 and scene.spheres[0].reflective == 0.0
    assert cgfs.resolve_options(scene) == cgfs.RenderOptions()


def test_overrides_beat_the_scene_file(scene_file):
    scene = cgfs.load_scene(scene_file(GOOD))
    options = cgfs.resolve_options(scene, recursion_depth=0, width=10, interval=None)
    assert (options.recursion_depth, options.width, options.height, options.interval) == (0, 10, 48, cgfs.Interval.OPEN)


BAD = [
    ("this is = = not toml", "not valid TOML"),
    ("background = [0, 0]\n" + SPHERE, "key 'background': must be a list of 3 numbers"),
    ("backgrund = [0, 0, 0]\n", "unknown key 'backgrund' (did you mean 'background'?)"),
    ("[[sphere]]\nradius = 1\ncolor = [1, 2, 3]\n", "[[sphere]] 1: missing key 'center'"),
    (
        SPHERE + "[[sphere]]\ncenter = [0, 0, 3]\nradius = -1\ncolor = [1, 2, 3]\n",
        "[[sphere]] 2, key 'radius': must be > 0, got -1",
    ),
    (SPHERE.replace("radius = 1", "radius = 0"), "key 'radius': must be > 0"),
    (SPHERE.replace("radius = 1", 'radius = "1"'), "key 'radius': must be a number, got the string '1'"),
    (SPHERE.replace("radius = 1", "radius = true"), "key 'radius': must be a number, got the boolean true"),
    (SPHERE.replace("radius = 1", "radius = nan"), "key 'radius': must be a finite number"),
    (SPHERE.replace("[0, 0, 3]", "[0, inf, 3]"), "key 'center': must hold finite numbers"),
    (SPHERE.replace("[255, 0, 0]", "[256, 0, 0]"), "key 'color': colour channels must be in 0..255"),
    (SPHERE.replace("[255, 0, 0]", "[-1, 0, 0]"), "key 'color': colour channels must be in 0..255"),
    (SPHERE + "reflective = 1.5\n", "key 'reflective': must be in [0, 1], got 1.5"),
    (SPHERE + "specular = -3\n", "key 'specular': must be -1 (no highlight) or from 0 to 1e+06, got -3"),
    (SPHERE + "specular = 1e9\n", "key 'specular': must be -1 (no highlight) or from 0 to 1e+06"),
    (SPHERE + "radis = 2\n", "unknown key 'radis' (did you mean 'radius'?)"),
    (
        '[[light]]\ntype = "spot"\nintensity = 1\n',
        "[[light]] 1, key 'type': must be one of 'ambient', 'point', 'directional', got the string 'spot'",
    ),
    ("[[light]]\nintensity = 1\n", "[[light]] 1: missing key 'type'"),
    (
        '[[light]]\ntype = "directional"\nintensity = 1\ndirection = [0, 0, 0]\n',
        "key 'direction': must not be the zero vector",
    ),
    (
        '[[light]]\ntype = "directional"\nintensity = 1\ndirection = [0, 0, 1e-170]\n',
        "key 'direction': must not be the zero vector",
    ),
    ('[[light]]\ntype = "point"\nintensity = 1\n', "[[light]] 1: missing key 'position'"),
    ('[[light]]\ntype = "ambient"\nintensity = 1\nposition = [0, 0, 0]\n', "unknown key 'position'"),
    ('[[light]]\ntype = "ambient"\nintensity = -1\n', "key 'intensity': must be >= 0"),
    ("[canvas]\nwidth = 0\n", "[canvas], key 'width': must be a whole number from 1 to 16384, got 0"),
    ("[canvas]\nheight = -5\n", "[canvas], key 'height': must be a whole number from 1 to 16384, got -5"),
    ("[canvas]\nwidth = 100000000\n", "[canvas], key 'width': must be a whole number from 1 to 16384, got 100000000"),
    ("[canvas]\nwidth = 600.5\n", "[canvas], key 'width': must be a whole number"),
    ("[canvas]\nwidht = 600\n", "[canvas]: unknown key 'widht' (did you mean 'width'?)"),
    ("canvas = 600\n", "key 'canvas': must be a table [canvas]"),
    ("sphere = 3\n", "key 'sphere': must be written as [[sphere]] tables"),
    ("[viewport]\ndistance = 0\n", "[viewport], key 'distance': must be > 0"),
    ('[render]\ninterval = "half-open"\n', "[render], key 'interval': must be one of 'closed', 'open'"),
    (
        "[render]\nrecursion_depth = -1\n",
        "[render], key 'recursion_depth': must be a whole number from 0 to 100, got -1",
    ),
    ("[render]\nshadow_epsilon = -0.1\n", "[render], key 'shadow_epsilon': must be a finite number >= 0, got -0.1"),
    ('[render]\nlighting = "flat"\n', "[render], key 'lighting': must be one of 'none', 'diffuse', 'specular'"),
    ("[render]\nshadows = 0\n", "[render], key 'shadows': must be true or false, got the number 0"),
    ('[render]\nshadows = "off"\n', "[render], key 'shadows': must be true or false, got the string 'off'"),
    ("[camera]\nrotation = [1, 0, 0]\n", "key 'rotation': row 1 must be a list of 3 numbers, got the number 1"),
    ("[camera]\nrotation = [[1, 0, 0], [0, 1, 0]]\n", "key 'rotation': must be a list of 3 rows of 3 numbers"),
    (
        "[camera]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0, inf]]\n",
        "[camera], key 'rotation': row 3 must hold finite numbers, got inf",
    ),
    (
        "[camera]\nrotation = [[0.7, 0, -0.7], [0, 1, 0], [0.7, 0, 0.7]]\n",  # 0.7 for 0.7071: rows of length 0.99
        "key 'rotation': must be a rotation matrix, rows of length 1 and at right angles to within 0.001: row 1",
    ),
    (
        "[camera]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0.1, 1]]\n",
        "rows 2 and 3 are not perpendicular (dot product 0.1)",
    ),
    ("[camera]\nrotation = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n", "must be a rotation, not a mirror"),
]


@pytest.mark.parametrize("text, message", BAD, ids=[m for _, m in BAD])
def test_malformed_scene_is_one_clear_line(scene_file, text, message):
    path = scene_file(text, "bad.toml")
    with pytest.raises(SceneError) as info:
        cgfs.load_scene(path)
    text = str(info.value)
    assert text.startswith(f"{path}: "), text
    assert message in text
    assert "\n" not in text


def test_missing_file_and_binary_file(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        cgfs.load_scene(tmp_path / "nope.toml")
    binary = tmp_path / "image.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe")
    with pytest.raises(SceneError, match="not a TOML scene file"):
        cgfs.load_scene(binary)
    with pytest.raises(SceneError, match="is a directory"):
        cgfs.load_scene(tmp_path)


def test_scenes_from_text_and_from_dicts_are_validated_too():
    scene = cgfs.loads_scene(SPHERE, name="inline")
    assert scene.name == "inline" and scene.spheres[0].radius == 1.0
    with pytest.raises(SceneError, match=r"^<string>: not valid TOML"):
        cgfs.loads_scene("radius = = 1")
    with pytest.raises(SceneError, match=r"^<dict>: \[\[sphere\]\] 1, key 'radius': must be > 0, got 0"):
        cgfs.scene_from_dict({"sphere": [{"center": [0, 0, 3], "radius": 0, "color": [1, 2, 3]}]})
