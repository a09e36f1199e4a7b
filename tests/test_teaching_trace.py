"""The one-pixel step-through: its colour is the render's, and it blames the right function."""

import json

import numpy as np
import pytest

import cgfs
from cgfs.chapters import scenes_dir
from cgfs.teaching.submission import bind_source
from cgfs.teaching.trace import first_divergence, trace

from .teaching import SUBMISSIONS

SCENES = ["official-reflections-demo", "official-shadows-demo", "book-online"]


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize(
    "overrides",
    [
        dict(recursion_depth=3),
        dict(recursion_depth=1, interval="closed"),
        dict(recursion_depth=0, shadow_epsilon=0.0, interval="open"),
    ],
    ids=["r3", "r1-closed", "acne-open"],
)
def test_the_traced_colour_is_what_render_writes(name, overrides):
    scene = cgfs.load_scene(scenes_dir() / f"{name}.toml")
    options = cgfs.resolve_options(scene, width=40, height=30, **overrides)
    rendering = cgfs.render(scene, options)
    rng = np.random.default_rng(7)
    for column, row in zip(rng.integers(0, 40, 25), rng.integers(0, 30, 25)):
        step = trace(scene, int(column), int(row), options)
        assert step.color == rendering.canvas[row, column].tolist()
        assert step.rgb == np.asarray(rendering)[row, column].tolist()


def _scene_and_acne_pixel():
    scene = cgfs.load_scene(scenes_dir() / "official-shadows-demo.toml")
    options = cgfs.resolve_options(scene, width=64, height=64, recursion_depth=0, interval="closed")
    acne = cgfs.render(
        scene,
        cgfs.resolve_options(scene, width=64, height=64, recursion_depth=0, interval="closed", shadow_epsilon=0.0),
    )
    rows, columns = np.nonzero((np.asarray(acne) != np.asarray(cgfs.render(scene, options))).any(axis=2))
    return scene, options, int(columns[len(columns) // 2]), int(rows[len(rows) // 2])


BOOK = (SUBMISSIONS / "right_book_style.py").read_text()
BLAME = {
    "closest_intersection(P, L, options.shadow_epsilon, t_max,": (
        "closest_intersection(P, L, 0, t_max,",
        "compute_lighting",
        "t_min",
    ),
    "if options.interval.contains(t1, t_min, t_max) and t1 < closest_t:": (
        "if options.interval.contains(t1, -math.inf, t_max) and t1 < closest_t:",
        "closest_intersection",
        None,
    ),
    "    b = 2 * dot(CO, D)\n": ("    b = 2 * dot(CO, D) + 1e-3\n", "intersect_ray_sphere", None),
    "local_color = scale(compute_lighting(P, N, scale(-1, D),": (
        "local_color = scale(compute_lighting(P, N, D,",
        "trace_ray",
        "V",
    ),
}


@pytest.mark.parametrize("old", sorted(BLAME), ids=lambda o: BLAME[o][1])
def test_a_purpose_made_mistake_is_blamed_on_its_function(old):
    new, blamed, argument = BLAME[old]
    assert old in BOOK
    scene, options, _, _ = _scene_and_acne_pixel()
    listings = bind_source(BOOK.replace(old, new))
    wrong = cgfs.render(scene, options, listings=listings)
    rows, columns = np.nonzero((np.asarray(wrong) != np.asarray(cgfs.render(scene, options))).any(axis=2))
    assert len(rows), "the purpose-made mistake must change some pixel"
    step = trace(scene, int(columns[0]), int(rows[0]), options, listings=bind_source(BOOK.replace(old, new)))
    assert step.divergence is not None
    assert step.divergence["function"] == blamed
    assert step.divergence["path"].startswith("pixel > trace_ray")
    if argument:
        assert argument in step.divergence["message"]


@pytest.mark.parametrize("path", sorted(SUBMISSIONS.glob("right_*.py")), ids=lambda p: p.stem)
def test_right_answers_do_not_diverge(path):
    scene, options, column, row = _scene_and_acne_pixel()
    listings = bind_source(path.read_text())
    for pixel in [(column, row), (5, 60), (32, 40), (50, 20)]:
        assert trace(scene, *pixel, options, listings=listings).divergence is None


def test_the_child_process_trace_gives_the_same_blame(tmp_path):
    scene, options, column, row = _scene_and_acne_pixel()
    path = tmp_path / "acne.py"
    path.write_text(
        BOOK.replace(
            "closest_intersection(P, L, options.shadow_epsilon, t_max,", "closest_intersection(P, L, 0, t_max,"
        )
    )
    step = trace(scene, column, row, options, submission=str(path))
    assert step.divergence["function"] == "compute_lighting"
    assert step.divergence["expected"] == {"t_min": 0.001} and step.divergence["got"] == {"t_min": 0.0}
    data = step.as_dict()
    assert {"scene", "pixel", "options", "color", "rgb", "tree", "submission_tree", "first_divergence"} <= set(data)


def test_divergence_ignores_rounding_and_call_order():
    tree = {
        "function": "pixel",
        "args": {},
        "result": [1.0, 2.0, 3.0],
        "calls": [
            {"function": "reflect_ray", "args": {"R": [1.0, 0.0, 0.0]}, "result": [1.0, 0.0, 0.0], "calls": []},
            {"function": "reflect_ray", "args": {"R": [0.0, 1.0, 0.0]}, "result": [0.0, 1.0, 0.0], "calls": []},
        ],
    }
    other = json.loads(json.dumps(tree))
    other["calls"].reverse()
    other["result"] = [1.0 + 1e-14, 2.0, 3.0]
    assert first_divergence(tree, other) is None
    other["result"] = [1.5, 2.0, 3.0]
    assert first_divergence(tree, other)["function"] == "pixel"


def test_the_text_names_rays_roots_lights_and_the_mix():
    scene = cgfs.load_scene(scenes_dir() / "official-reflections-demo.toml")
    options = cgfs.resolve_options(scene, width=64, height=64)
    text = "\n".join(trace(scene, 40, 50, options).lines())
    for words in [
        "TraceRay",
        "roots",
        "hit point P",
        "ambient",
        "point light",
        "directional light",
        "shadow ray",
        "diffuse",
        "reflected ray",
        "mix: local x (1 -",
        "colour",
    ]:
        assert words in text, words


def test_the_picture_is_svg_with_each_kind_of_ray():
    scene, options, column, row = _scene_and_acne_pixel()
    svg = trace(scene, column, row, options).svg()
    assert svg.startswith("<svg") and svg.count("<polyline") >= 1 and "data:image/png;base64," in svg
    assert "shadow ray" in svg
