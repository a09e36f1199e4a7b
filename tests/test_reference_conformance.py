"""Per-feature conformance and the conform/compare commands, on good and bad input."""

import json

import numpy as np
import pytest

import cgfs
from cgfs.cli import main

from .paths import EVERY_SHIPPED_SCENE, scene_path
from .paths import SHIPPED_SCENES as SCENES

SHADOWS = next(p for p in SCENES if p.stem == "official-shadows-demo")
REFLECTIONS = next(p for p in SCENES if p.stem == "official-reflections-demo")
BASIC, DIFFUSE, SPECULAR, CAMERA = (
    scene_path(f"official-{name}-demo") for name in ("basic", "diffuse", "specular", "camera")
)
SIZE = 80


@pytest.fixture(scope="module")
def conformance():
    from cgfs.reference.variants import activate

    activate()
    from cgfs.reference import conformance as module

    return module


def _setup(path, **overrides):
    scene = cgfs.load_scene(path)
    return scene, cgfs.resolve_options(scene, width=SIZE, height=SIZE, **overrides)


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_shadow_masks_agree_with_mitsuba_visibility(conformance, path):
    scene, options = _setup(path)
    result = conformance.check("shadows", scene, options)
    assert result.passed, result.details
    assert result.value >= 0.999
    assert set(result.details["per_light"]) == {"1", "2"}


def test_acne_is_detected_at_t_min_zero_for_both_conventions(conformance):
    scene, options = _setup(SHADOWS)
    result = conformance.check("shadow_acne", scene, options)
    assert result.passed
    for convention in ("closed", "open"):
        assert result.details[convention]["max_disagreement"] >= 0.01
        # acne only ever adds shadow: cgfs never sees a light Mitsuba does not
        assert all(e["cgfs_lit_mitsuba_blocked"] == 0 for e in result.details[convention]["per_light"].values())
    assert result.details["image_pixels_differing_open_vs_closed"] > 0.01


def test_epsilon_sweep_shows_both_failure_modes(conformance):
    scene, options = _setup(SHADOWS)
    result = conformance.check("epsilon_sweep", scene, options)
    table = {row["epsilon"]: row for row in result.details["table"]}
    assert table[0.0]["false_shadow"] > 0.01
    assert table[0.5]["false_light"] > table[0.001]["false_light"]
    assert table[0.1]["false_light"] > table[0.01]["false_light"]
    assert result.passed


def test_reflections_converge_and_match(conformance):
    scene, options = _setup(REFLECTIONS)
    result = conformance.check("reflections", scene, options)
    assert result.passed, result.details["ssim_per_recursion_depth"]
    changes = [row["mean_abs_difference"] for row in result.details["convergence"]]
    assert len(changes) == 5
    assert all(later < earlier for earlier, later in zip(changes, changes[1:]))
    assert changes[0] > 1.0 and changes[-1] < 0.1


def test_geometry_ids_and_depths_agree_off_silhouettes(conformance):
    scene, options = _setup(REFLECTIONS)
    result = conformance.check("geometry", scene, options)
    assert result.passed, result.details
    assert result.details["max_relative_depth_error"] < 1e-3


def test_physical_differences_are_each_demonstrated(conformance):
    scene, options = _setup(REFLECTIONS, recursion_depth=1)
    result = conformance.check("physical", scene, options, spp=16)
    studies = result.details["differences"]
    assert set(studies) == {"falloff", "one_over_pi", "phong_lobe", "ambient_occlusion", "indirect_light"}
    assert all(study["holds"] for study in studies.values()), studies
    assert result.details["ssim_vs_cgfs"] < 0.9  # the chapter's model is not physics
    assert set(result.figures) >= {"falloff", "one_over_pi", "phong_lobe", "ambient_occlusion", "indirect_light"}


# ---- the commands ----


def test_conform_writes_json_and_figures(conformance, tmp_path, capsys):
    out = tmp_path / "results"
    status = main(["conform", str(SHADOWS), "--out", str(out), "--size", "64x64"])
    captured = capsys.readouterr()
    document = json.loads((out / "conformance.json").read_text())
    assert document["schema"] == "cgfs-conformance/1"
    entry = document["scenes"]["official-shadows-demo"]
    assert set(entry["features"]) == set(conformance.FEATURES)
    for feature in entry["features"].values():
        assert {"metric", "value", "threshold", "comparison", "pass", "seconds", "variant", "images"} <= set(feature)
        for image in feature["images"]:
            assert (out / image).is_file()
    assert document["passed"] and status == 0
    assert all(feature["pass"] for feature in entry["features"].values())
    assert "all features pass" in captured.out
    _check_report(out / "report.html", document)

    # rebuilt from the JSON, beside it and elsewhere (where the figures are embedded)
    (out / "report.html").unlink()
    assert main(["report", str(out / "conformance.json")]) == 0
    _check_report(out / "report.html", document)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    assert main(["report", str(out / "conformance.json"), "-o", str(elsewhere / "page.html")]) == 0
    page = (elsewhere / "page.html").read_text()
    assert "data:image/png;base64," in page
    _check_report(elsewhere / "page.html", document, linked=False)


def _check_report(path, document, linked=True):
    """The page names every scene and feature, shows every figure with its caption, and loads nothing external."""
    from cgfs import report

    page = path.read_text(encoding="utf-8")
    addresses = report.referenced_files(page)
    for address in addresses:
        assert not report.is_external(address), address
        if not address.startswith(("data:", "#")):
            assert (path.parent / address).is_file(), address
    for name, entry in document["scenes"].items():
        assert f'id="{name}"' in page
        for feature in entry["features"].values():
            for figure in feature["figures"]:
                if linked:
                    assert f'src="{figure["path"]}"' in page
                assert report.escape(figure["caption"]) in page
    for feature, plot in (("epsilon_sweep", "epsilon_sweep"), ("reflections", "reflections_convergence")):
        shown = any(e["features"].get(feature, {}).get("applicable") for e in document["scenes"].values())
        assert (f'src="plots/{plot}.svg"' in page) == shown, plot


def test_conform_exits_nonzero_when_a_feature_fails(conformance, tmp_path, monkeypatch):
    from dataclasses import replace

    impossible = replace(conformance.FEATURES["matched"], threshold=1.01)  # no image can reach it
    monkeypatch.setitem(conformance.FEATURES, "matched", impossible)
    status = main(["conform", str(SHADOWS), "--out", str(tmp_path / "r"), "--size", "32x32"])
    assert status == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["conform", "missing.toml", "--out", "{tmp}/o"], "no such scene file"),
        (["conform", "{bad_scene}", "--out", "{tmp}/o"], "not valid TOML"),
        (["conform", str(SHADOWS), "--out", "{tmp}/no/such/o"], "does not exist"),
    ],
)
def test_conform_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    bad_scene = tmp_path / "bad.toml"
    bad_scene.write_text("[[sphere]\ncenter = ")
    argv = [a.format(tmp=tmp_path, bad_scene=bad_scene) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("case", ["missing", "not_json", "other_schema"])
def test_report_bad_input_is_one_line(tmp_path, capsys, case):
    path = tmp_path / "conformance.json"
    if case == "not_json":
        path.write_text("{not json")
    elif case == "other_schema":
        path.write_text(json.dumps({"schema": "something-else/9", "scenes": {}}))
    assert main(["report", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cgfs: error:") and str(path) in err
    assert not (tmp_path / "report.html").exists()


def test_conform_rejects_a_bad_flag(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["conform", "--out", "x", "--size", "big"])
    assert stop.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_compare_good_input_and_heatmap(tmp_path, capsys):
    scene = cgfs.load_scene(SHADOWS)
    options = cgfs.resolve_options(scene, width=32, height=32)
    pixels = cgfs.quantize(cgfs.render_canvas(scene, options))
    changed = pixels.copy()
    changed[5:9, 5:9] = 0
    cgfs.write_png(tmp_path / "a.png", pixels)
    cgfs.write_png(tmp_path / "b.png", changed)
    assert main(["compare", str(tmp_path / "a.png"), str(tmp_path / "a.png")]) == 0
    assert "SSIM 1.000000" in capsys.readouterr().out
    assert (
        main(["compare", str(tmp_path / "a.png"), str(tmp_path / "b.png"), "--heatmap", str(tmp_path / "h.png")]) == 0
    )
    out = capsys.readouterr().out
    assert "SSIM 1.000000" not in out
    heat = cgfs.read_png(tmp_path / "h.png")
    assert heat.shape == pixels.shape and heat[6, 6].sum() > 0 and heat[20, 20].sum() == 0


@pytest.mark.parametrize("case", ["missing", "malformed", "wrong_size", "heatmap_folder", "heatmap_suffix"])
def test_compare_bad_input(tmp_path, capsys, case):
    pixels = np.zeros((16, 16, 3), dtype=np.uint8)
    cgfs.write_png(tmp_path / "a.png", pixels)
    cgfs.write_png(tmp_path / "small.png", pixels[:10, :10])
    (tmp_path / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    a = str(tmp_path / "a.png")
    argv = {
        "missing": ["compare", a, str(tmp_path / "nope.png")],
        "malformed": ["compare", a, str(tmp_path / "broken.png")],
        "wrong_size": ["compare", a, str(tmp_path / "small.png")],
        "heatmap_folder": ["compare", a, a, "--heatmap", str(tmp_path / "no" / "h.png")],
        "heatmap_suffix": ["compare", a, a, "--heatmap", str(tmp_path / "h.jpg")],
    }[case]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cgfs: error:")
    assert not (tmp_path / "h.jpg").exists()


def test_reference_command_writes_png_and_loadable_xml(tmp_path, capsys):
    out, xml = tmp_path / "m.png", tmp_path / "m.xml"
    assert main(["reference", str(SHADOWS), "-o", str(out), "--size", "32x32", "--export-xml", str(xml)]) == 0
    assert cgfs.read_png(out).shape == (32, 32, 3)
    assert '<integrator type="cgfs_matched"' in xml.read_text()
    assert (
        main(
            [
                "reference",
                str(SHADOWS),
                "-o",
                str(tmp_path / "p.png"),
                "--mode",
                "physical",
                "--spp",
                "4",
                "--size",
                "32x32",
            ]
        )
        == 0
    )
    assert main(["reference", str(SHADOWS), "-o", str(tmp_path / "x.txt")]) == 2
    assert "must be a .png" in capsys.readouterr().err


def test_shadow_features_do_not_apply_without_shadow_rays(conformance):
    from dataclasses import replace

    from cgfs.scene import AmbientLight

    scene, options = _setup(SHADOWS)
    ambient_only = replace(scene, lights=(AmbientLight(0.5),))
    for name in ("shadows", "shadow_acne", "epsilon_sweep"):
        result = conformance.check(name, ambient_only, options)
        assert not result.applicable and result.passed
        assert "not_applicable" in result.details


def test_reference_takes_the_render_flags(tmp_path, capsys):
    """--shadow-epsilon 0.5 detaches shadows in the Mitsuba image as in cgfs's; --interval is noted."""
    default, zero = tmp_path / "d.png", tmp_path / "z.png"
    assert main(["reference", str(SHADOWS), "-o", str(default), "--size", "32x32", "--recursion-depth", "0"]) == 0
    assert (
        main(
            [
                "reference",
                str(SHADOWS),
                "-o",
                str(zero),
                "--size",
                "32x32",
                "--recursion-depth",
                "0",
                "--shadow-epsilon",
                "0.5",
                "--reflection-epsilon",
                "0.01",
            ]
        )
        == 0
    )
    assert not np.array_equal(cgfs.read_png(default), cgfs.read_png(zero))
    from cgfs.reference import compare

    scene = cgfs.load_scene(SHADOWS)
    detached = cgfs.resolve_options(scene, width=32, height=32, recursion_depth=0, shadow_epsilon=0.5)
    ours = cgfs.quantize(cgfs.render_canvas(scene, detached))
    assert compare.ssim(ours, cgfs.read_png(zero)) > compare.ssim(ours, cgfs.read_png(default))
    capsys.readouterr()
    assert (
        main(["reference", str(SHADOWS), "-o", str(tmp_path / "i.png"), "--size", "32x32", "--interval", "open"]) == 0
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--interval open cannot change the Mitsuba image" in err
    with pytest.raises(SystemExit) as stop:
        main(["reference", str(SHADOWS), "-o", str(tmp_path / "x.png"), "--shadow-epsilon", "-1"])
    assert stop.value.code == 2 and not (tmp_path / "x.png").exists()


def test_reference_renders_non_square_canvases(tmp_path):
    out = tmp_path / "wide.png"
    assert main(["reference", str(REFLECTIONS), "-o", str(out), "--size", "60x30"]) == 0
    ours = cgfs.quantize(
        cgfs.render_canvas(
            cgfs.load_scene(REFLECTIONS), cgfs.resolve_options(cgfs.load_scene(REFLECTIONS), width=60, height=30)
        )
    )
    from cgfs.reference import compare

    assert compare.ssim(ours, cgfs.read_png(out)) >= 0.99


def test_each_image_is_rendered_once_per_scene(conformance, monkeypatch):
    """The shadows, acne, geometry and matched features share the r = 0 image; reflections reuse r = 0..3."""
    from cgfs.reference import matched, physical

    calls = {"matched": [], "physical": []}

    def counting(name, render):
        def wrapper(scene, options, *args, **kwargs):
            calls[name].append((scene, options, args, tuple(sorted(kwargs.items()))))
            return render(scene, options, *args, **kwargs)

        return wrapper

    monkeypatch.setattr(matched, "render_matched", counting("matched", matched.render_matched))
    monkeypatch.setattr(physical, "render_physical", counting("physical", physical.render_physical))
    scene = cgfs.load_scene(REFLECTIONS)
    options = cgfs.resolve_options(scene, width=32, height=32)
    renders = conformance.Renders(scene, options)
    for name in conformance.FEATURES:
        conformance.check(name, scene, options, renders, **({"spp": 4} if name == "physical" else {}))
    for name, made in calls.items():
        assert len(made) == len(set(made)), f"{name}: an image was rendered twice"
    # r = 0..5 at epsilon 0.001, the sweep's truth at epsilon 0, four reduced scenes of the studies, and
    # the lighting terms' render without highlights
    assert len(calls["matched"]) == len(conformance.REFLECTION_DEPTHS) + 1 + 4 + 1


def test_conform_passes_on_a_non_square_canvas(conformance, tmp_path):
    """Non-square pixels are drawn stretched by cgfs and the reference alike: every feature still passes."""
    out = tmp_path / "wide"
    assert main(["conform", str(REFLECTIONS), "--out", str(out), "--size", "96x64"]) == 0
    document = json.loads((out / "conformance.json").read_text())
    assert document["scenes"]["official-reflections-demo"]["size"] == [96, 64]


# ---- each chapter's own checks, and every chapter's scenes ----


def test_chapter_2_s_flat_colours_are_mitsuba_s_pixel_for_pixel(conformance):
    scene, options = _setup(BASIC)
    result = conformance.check("flat_colors", scene, options)
    assert result.passed, result.details
    assert result.requires == {"differences_only_on_silhouettes": True, "only_the_scene_s_colours": True}
    assert result.details["mitsuba_colours"] == 5  # four spheres and the background
    lit_scene, lit_options = _setup(REFLECTIONS)
    assert not conformance.check("flat_colors", lit_scene, lit_options).applicable


@pytest.mark.parametrize("path, terms", [(DIFFUSE, {"diffuse"}), (SPECULAR, {"diffuse", "specular"})])
def test_chapter_3_s_lighting_terms_each_match(conformance, path, terms):
    scene, options = _setup(path)
    result = conformance.check("lighting_terms", scene, options)
    assert result.passed, result.details
    assert set(result.details["terms"]) == terms and result.value <= 1e-3
    assert all(term["pixels"] > 0 for term in result.details["terms"].values())
    assert not conformance.check("lighting_terms", *_setup(BASIC)).applicable


def test_the_lighting_terms_tell_a_wrong_exponent_apart(conformance):
    """The check can fail: Mitsuba's highlights for s = 500 are not cgfs's for s = 250."""
    from dataclasses import replace

    from cgfs.reference.conformance import measures

    scene, options = _setup(SPECULAR)
    renders = conformance.Renders(scene, options)
    halved = replace(scene, spheres=tuple(replace(s, specular=s.specular / 2) for s in scene.spheres))
    theirs = renders.matched(renders.at(0), halved).canvas.max(axis=2)
    ours = renders.cgfs_canvas(renders.at(0)).max(axis=2)
    diffuse = renders.cgfs_canvas(renders.at(0, lighting="diffuse")).max(axis=2)
    highlight = (ours - diffuse) >= 1.0
    term = measures._term_difference(ours - diffuse, theirs - diffuse, highlight, 1.0)
    assert term["median"] > 0.1


def test_chapter_5_s_turned_camera_sees_the_turned_scene(conformance):
    scene, options = _setup(CAMERA)
    result = conformance.check("camera", scene, options)
    assert result.passed, result.details
    assert result.requires == {"sensor_holds_the_matrix_as_written": True}
    assert result.details["sensor_matrix_error"] < 1e-7  # float32's 0.7071
    assert 1e-5 < result.details["deviation_from_orthonormal"] < 1e-4  # kept as the demo writes it
    assert min(result.details["ssim"].values()) >= 0.99
    assert not conformance.check("camera", *_setup(REFLECTIONS)).applicable


def test_the_camera_check_tells_a_transposed_rotation_apart(conformance):
    """The check can fail: the scene turned by the transposed matrix is not what the camera sees."""
    from dataclasses import replace

    from cgfs import model
    from cgfs.reference import compare

    scene, options = _setup(CAMERA)
    renders = conformance.Renders(scene, options)
    transposed = replace(scene, camera_rotation=tuple(zip(*scene.camera_rotation)))
    wrong = renders.matched(renders.at(3), model.camera_frame(transposed))
    assert compare.ssim(renders.cgfs(renders.at(3)), wrong.pixels) < 0.9


@pytest.mark.parametrize(
    "path, inapplicable",
    [
        (BASIC, {"shadows", "shadow_acne", "epsilon_sweep", "reflections", "physical", "lighting_terms", "camera"}),
        (DIFFUSE, {"shadows", "shadow_acne", "epsilon_sweep", "reflections", "flat_colors", "camera"}),
        (SHADOWS, {"reflections", "flat_colors", "camera"}),
        (CAMERA, {"flat_colors"}),
    ],
    ids=["chapter-2", "chapter-3", "chapter-4-no-mirrors", "chapter-5"],
)
def test_each_feature_applies_where_the_model_has_it(conformance, path, inapplicable):
    scene, options = _setup(path)
    for name, feature in conformance.FEATURES.items():
        reason = feature.inapplicable(scene, options)
        assert (reason is not None) == (name in inapplicable), (name, reason)


def test_conform_covers_every_chapter_s_scenes_grouped_by_chapter(conformance, tmp_path, monkeypatch):
    """Without scene arguments: every chapter's shipped scenes, each with its chapter; the report in chapters.

    The two slowest features (physical, reflections) are left out here; the tests above run them.
    """
    for slow in ("physical", "reflections"):
        monkeypatch.delitem(conformance.FEATURES, slow)
    out = tmp_path / "all"
    assert main(["conform", "--out", str(out), "--size", "96x96"]) == 0
    document = json.loads((out / "conformance.json").read_text())
    chapters = {path.stem: int(path.parent.parent.name[:2]) for path in EVERY_SHIPPED_SCENE}
    assert {name: entry["chapter"] for name, entry in document["scenes"].items()} == chapters
    assert document["passed"]
    page = (out / "report.html").read_text(encoding="utf-8")
    positions = [page.index(f'id="chapter-{n}"') for n in (2, 3, 4, 5)]
    assert positions == sorted(positions)
    for name, chapter in chapters.items():  # each scene's section lies in its chapter's
        later = [p for n, p in zip((2, 3, 4, 5), positions) if n > chapter]
        assert positions[chapter - 2] < page.index(f'id="{name}"') < min(later, default=len(page))


def test_reference_takes_the_chapters_models_in_matched_mode_only(tmp_path, capsys):
    out = tmp_path / "flat.png"
    assert main(["reference", str(REFLECTIONS), "-o", str(out), "--size", "40x40", "--lighting", "none"]) == 0
    assert "flat colours (lighting none)" in capsys.readouterr().out
    scene = cgfs.load_scene(REFLECTIONS)
    flat = cgfs.render(scene, width=40, height=40, lighting="none").pixels
    assert (cgfs.read_png(out) != flat).any(axis=2).mean() < 0.01
    assert main(["reference", str(REFLECTIONS), "-o", str(out), "--mode", "physical", "--no-shadows"]) == 2
    assert "--lighting and --shadows apply to --mode matched only" in capsys.readouterr().err
    turned = ["--camera-position", "3,0,1", "--camera-rotation", "0.7071,0,-0.7071,0,1,0,0.7071,0,0.7071"]
    assert main(["reference", str(REFLECTIONS), "-o", str(out), "--size", "40x40", *turned]) == 0
    assert "turned camera" in capsys.readouterr().out
    camera_demo = cgfs.load_scene(CAMERA)
    ours = cgfs.render(camera_demo, width=40, height=40).pixels
    assert (cgfs.read_png(out) != ours).any(axis=2).mean() < 0.01


def test_each_difference_study_is_one_registered_function_run_in_the_documented_order(conformance):
    names = ["falloff", "one_over_pi", "phong_lobe", "ambient_occlusion", "indirect_light"]
    assert list(conformance.STUDIES) == names  # docs/conformance.md and the report list them in this order
    for name in names:
        assert f"``{name}``" in conformance.studies.__doc__
    with pytest.raises(ValueError, match="registered twice"):
        conformance.study("falloff")(lambda scene: None)
    scene, options = _setup(BASIC)  # no lights: only the indirect-light study has something to show
    assert [s.name for s in conformance.difference_studies(conformance.Renders(scene, options), spp=1)] == [
        "indirect_light"
    ]
