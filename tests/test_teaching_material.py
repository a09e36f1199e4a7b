"""Chapter 4's material (the default chapter): exercise ids, malformed manifests, the documented catalogue, the wheel.

What every chapter's material must satisfy (the starter, READMEs, exercises) is in ``test_every_chapter.py``."""

import os
import subprocess
import sys
import zipfile

import pytest

from cgfs.chapters import CHAPTERS_DIR
from cgfs.teaching.material.chapter import MaterialError, load_chapter

from .teaching import chapter


@pytest.mark.parametrize(
    "given, expected",
    [
        ("4.1", ["4.1"]),
        ("closest_intersection", ["4.1"]),
        ("trace_ray", ["4.2", "4.4"]),
        ("4.4", ["4.4"]),
        ("reflect_ray", ["reflect-ray"]),
        ("3-compute-lighting", ["4.3"]),
    ],
)
def test_exercise_ids_are_listings_functions_or_folders(given, expected):
    assert [e.id for e in chapter().select([given])] == expected


def test_a_malformed_manifest_is_one_line_naming_the_file_and_key(tmp_path):
    import shutil

    folder = tmp_path / "ch"
    shutil.copytree(CHAPTERS_DIR / "04-shadows-and-reflections", folder)
    manifest = folder / "exercises" / "3-compute-lighting" / "manifest.toml"
    manifest.write_text(manifest.read_text().replace("points = 2\n", 'points = "two"\n', 1))
    with pytest.raises(MaterialError, match=r"manifest.toml: \[\[check\]\] 5, key 'points': must be a float"):
        load_chapter(folder=folder)
    manifest.write_text(
        manifest.read_text()
        .replace('points = "two"\n', "points = 2\n")
        .replace('probe = "blocked"', 'probe = "blockd"')
    )
    with pytest.raises(MaterialError, match="no probe 'blockd' for compute_lighting"):
        load_chapter(folder=folder)
    manifest.write_text(
        manifest.read_text().replace('probe = "blockd"', 'probe = "blocked"').replace("points = 1\n", "pionts = 1\n", 1)
    )
    with pytest.raises(MaterialError, match=r"\[\[check\]\] 1: unknown key 'pionts' \(did you mean 'points'\?\)"):
        load_chapter(folder=folder)


@pytest.mark.xdist_group("wheel")
def test_the_material_works_from_the_wheel(wheel, tmp_path):
    """Build the wheel, unpack it, and run `cgfs exercise start` and `cgfs check` from it alone."""
    names = zipfile.ZipFile(wheel).namelist()
    for part in [
        "exercises/starter.py",
        "exercises/walkthrough.ipynb",
        "mistakes.toml",
        "probes.py",
        "exercises/3-compute-lighting/manifest.toml",
        "scenes/book-online.toml",
    ]:
        assert f"cgfs/chapters/04-shadows-and-reflections/{part}" in names, part
    for part in ["02-basic-raytracing/chapter.toml", "03-light/probes.py", "05-extending-the-raytracer/mistakes.toml",
                 "raytracer/explain.py", "raytracer/relations.py"]:  # fmt: skip
        assert f"cgfs/chapters/{part}" in names, part  # every chapter, and what their helpers know
    unpacked = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(unpacked)
    site_packages = next(p for p in sys.path if p.endswith("site-packages"))
    # -S: no .pth files, so the editable install of this checkout is not on the path; only the wheel is
    env = {**os.environ, "PYTHONPATH": f"{unpacked}{os.pathsep}{site_packages}"}
    start = subprocess.run(
        [sys.executable, "-S", "-m", "cgfs", "exercise", "start", "work"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert start.returncode == 0, start.stderr
    where = subprocess.run(
        [sys.executable, "-S", "-c", "import cgfs.chapters; print(cgfs.chapters.__file__)"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert where.stdout.startswith(str(unpacked))
    check = subprocess.run(
        [sys.executable, "-S", "-m", "cgfs", "check", "work/chapter4.py", "--exercise", "4.1"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert check.returncode == 1 and "not implemented" in check.stdout, check.stdout + check.stderr


def test_the_documented_catalogue_is_every_chapter_s_catalogue():
    """docs/mistakes.md's tables are what scripts/mistakes_doc.py writes from the chapters' catalogues."""
    import importlib.util

    from cgfs.chapters import CHAPTERS_DIR
    from cgfs.teaching.material.chapter import load_chapters

    path = CHAPTERS_DIR.parent / "scripts" / "mistakes_doc.py"
    spec = importlib.util.spec_from_file_location("mistakes_doc", path)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    text = (CHAPTERS_DIR.parent / "docs" / "mistakes.md").read_text()
    assert text == script.written(), "docs/mistakes.md is out of date: run python scripts/mistakes_doc.py"
    for material in load_chapters():  # and the tables hold every mistake (the script could skip some)
        for mistake in material.mistakes:
            title = mistake.title.replace("|", "\\|")  # a table cell escapes its bars
            assert f"| `{mistake.id}` | {title} |" in text, mistake.id


def test_the_probe_kit_builds_what_a_chapter_s_probes_need_and_says_where_a_probe_ray_misses(tmp_path):
    from cgfs.scene import NO_SPECULAR
    from cgfs.teaching.material import probes as kit

    ground, ball = kit.sphere((0, -5001, 0), radius=5000), kit.sphere((0, 0, 5), color=(255, 0, 0), specular=10)
    assert (ground.center, ground.specular, ground.reflective) == ((0.0, -5001.0, 0.0), NO_SPECULAR, 0.0)
    scene = kit.scene([ball, ground], viewport_width=2.0)
    assert kit.largest_sphere(scene).index == 1 and scene.viewport_width == 2.0  # the ground wherever it is listed
    P, N, V, hit = kit.surface(scene, kit.ORIGIN, (0.0, 0.0, 1.0), (ball, 4.0))
    assert (P, N, V, hit) == ((0.0, 0.0, 4.0), (0.0, 0.0, -1.0), (-0.0, -0.0, -1.0), ball)
    with pytest.raises(kit.ProbeError, match=r"probe ray \(0.0, 1.0, 0.0\) meets nothing in "):
        kit.surface(scene, kit.ORIGIN, (0.0, 1.0, 0.0), (None, kit.INF))
    assert kit.vec((0.5, 1.0, -2.25)) == "(0.5, 1, -2.25)"
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "one.toml").write_text('[[sphere]]\ncenter = [0, 0, 3]\nradius = 1\ncolor = [1, 2, 3]\n')
    beside = kit.scene_beside(str(tmp_path / "probes.py"), "one")
    assert beside.spheres[0].center == (0.0, 0.0, 3.0)
