"""The one-pixel step-through: its colour is the render's, and it blames the right function."""

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import cgfs
from cgfs.chapters import scenes_dir
from cgfs.teaching.material.student_file import bind_source
from cgfs.teaching.stepthrough.pixel_trace import _text, first_divergence, trace

from .teaching import CHAPTER4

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


BOOK = (CHAPTER4 / "right_book_style.py").read_text()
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


@pytest.mark.parametrize("path", sorted(CHAPTER4.glob("right_*.py")), ids=lambda p: p.stem)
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


def test_a_trace_of_the_untouched_starter_says_nothing_is_written_yet_and_a_partial_file_names_its_own(tmp_path):
    from cgfs.teaching.material.chapter import load_chapter

    scene, options, column, row = _scene_and_acne_pixel()
    starter = tmp_path / "chapter4.py"
    starter.write_text(load_chapter(4).starter.read_text())
    untouched = trace(scene, column, row, options, submission=str(starter))
    assert untouched.divergence is None and untouched.written == ()
    assert untouched.agreement().startswith("none of the chapter's functions is written yet")
    partial = tmp_path / "partial.py"
    partial.write_text((CHAPTER4 / "partial_lighting_only.py").read_text())
    mine = trace(scene, column, row, options, submission=str(partial))
    assert mine.written == ("compute_lighting",)
    assert mine.agreement() == "your functions follow the reference at this pixel (yours: compute_lighting)"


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


ONE_ROOT = BOOK + "\n\n" + (CHAPTER4 / "wrong_one_root.py").read_text()


def _agreeing_pixel_with_wrong_roots():
    """A pixel of the reflections demo whose ray hits a sphere and whose colour the one-root submission gets right."""
    scene = cgfs.load_scene(scenes_dir() / "official-reflections-demo.toml")
    options = cgfs.resolve_options(scene, width=64, height=64)
    wrong = cgfs.render(scene, options, listings=bind_source(ONE_ROOT)).canvas
    right = cgfs.render(scene, options).canvas
    background = np.array(scene.background, dtype=float)
    agree = (wrong == right).all(axis=2) & (right != background).any(axis=2)
    rows, columns = np.nonzero(agree)
    k = len(rows) // 2
    return scene, options, int(columns[k]), int(rows[k])


def test_a_wrong_intermediate_result_is_found_where_the_colour_agrees():
    scene, options, column, row = _agreeing_pixel_with_wrong_roots()
    step = trace(scene, column, row, options, listings=bind_source(ONE_ROOT))
    assert step.submission_tree["result"] == step.tree["result"]
    d = step.divergence
    assert d["function"] == "intersect_ray_sphere" and d["kind"] == "result"
    assert d["path"] == "pixel > trace_ray > closest_intersection > intersect_ray_sphere"
    lines = step.lines()
    marked = [k for k, line in enumerate(lines) if ">> your trees part here" in line]
    assert len(marked) == 1
    assert "roots" in lines[marked[0] - 1]  # right under the roots the two trees disagree on
    assert _text(d["got"]) in lines[marked[0]] and _text(d["expected"]) in lines[marked[0]]


def test_cgfs_trace_submission_reports_it_in_the_child(tmp_path):
    scene, options, column, row = _agreeing_pixel_with_wrong_roots()
    path = tmp_path / "one root.py"
    path.write_text(ONE_ROOT)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "cgfs",
            "trace",
            "official-reflections-demo",
            "--pixel",
            f"{column},{row}",
            "--size",
            "64x64",
            "--submission",
            str(path),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    assert "first divergence in pixel > trace_ray > closest_intersection > intersect_ray_sphere" in result.stdout
    assert ">> your trees part here: intersect_ray_sphere returned" in result.stdout
    assert "follow the reference" not in result.stdout


def _polylines(svg: str, dashed: bool) -> list[str]:
    found = re.findall(r'<polyline points="([^"]+)" fill="none" ([^/]*)/>', svg)
    return sorted(points for points, style in found if ("stroke-dasharray" in style) == dashed)


def test_the_svg_draws_the_submission_s_rays_over_the_reference_s():
    scene = cgfs.load_scene(scenes_dir() / "official-reflections-demo.toml")
    options = cgfs.resolve_options(scene, width=64, height=64)
    negated = BOOK + "\n\n" + (CHAPTER4 / "wrong_reflect_negated.py").read_text()
    alone = trace(scene, 40, 50, options).svg()
    wrong = trace(scene, 40, 50, options, listings=bind_source(negated)).svg()
    right = trace(scene, 40, 50, options, listings=bind_source(BOOK)).svg()
    assert _polylines(alone, dashed=True) == [] and "your rays" not in alone
    assert _polylines(right, dashed=True) == _polylines(right, dashed=False)  # the same rays, drawn twice
    assert _polylines(wrong, dashed=False) == _polylines(alone, dashed=False)
    assert _polylines(wrong, dashed=True) != _polylines(wrong, dashed=False)  # the student's reflection goes elsewhere
    assert "your rays (dashed)" in wrong


def test_a_wrong_argument_is_shown_with_how_it_relates_to_the_right_one():
    scene, options, _, _ = _scene_and_acne_pixel()
    along = BOOK.replace(
        "local_color = scale(compute_lighting(P, N, scale(-1, D),", "local_color = scale(compute_lighting(P, N, D,"
    )
    step = trace(scene, 32, 40, options, listings=bind_source(along))
    d = step.divergence
    assert d["kind"] == "arguments" and d["function"] == "trace_ray"
    assert "compute_lighting with V = " in d["message"] and "yours is negated" in d["message"]


def test_listing_4_3_s_terms_add_up_to_compute_lighting():
    from cgfs import listing
    from cgfs.chapters.raytracer.terms import lighting_terms
    from cgfs.teaching.material.student_file import reference_listings

    reference = reference_listings()

    for name in SCENES:
        scene = cgfs.load_scene(scenes_dir() / f"{name}.toml")
        options = cgfs.resolve_options(scene, width=32, height=32)
        for column in range(0, 32, 3):
            for row in range(0, 32, 3):
                step = trace(scene, column, row, options)
                calls = [c for c in _walk(step.tree) if c["function"] == "compute_lighting"]
                for c in calls:
                    a = c["args"]
                    args = (tuple(a["P"]), tuple(a["N"]), tuple(a["V"]), a["s"])
                    terms = lighting_terms(reference, *args, scene, options)
                    expected = listing.compute_lighting(*args, scene, options)
                    assert sum(t.added for t in terms) == pytest.approx(expected, rel=1e-12, abs=1e-12)
                    assert len(terms) == len(scene.lights)


def _walk(node):
    yield node
    for call in node["calls"]:
        yield from _walk(call)


def test_the_picture_from_the_camera_sees_through_a_turned_camera():
    """The camera ray of a pixel is drawn as a point at that pixel, whatever way the camera is turned (chapter 5)."""
    import re

    scene = cgfs.load_scene(scenes_dir("05-extending-the-raytracer") / "official-camera-demo.toml")
    svg = trace(scene, 300, 420, chapter=5).svg()
    camera = svg.split("</svg>")[0]  # the first panel: the view from the camera
    first = re.search(r'<polyline points="([^"]+)"', camera).group(1)
    points = [tuple(map(float, p.split(","))) for p in first.split()]
    assert all(abs(x - 180.0) < 1.0 and abs(y - 252.0) < 1.0 for x, y in points)  # pixel (300, 420) at 360/600
