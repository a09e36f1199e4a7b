"""The student's commands as a student types them: exercise list/start, check, trace."""

import json
import os
import subprocess
import sys

import pytest

from cgfs.cli import main

from .teaching import CHAPTER4, chapter

BOOK = CHAPTER4 / "right_book_style.py"


def run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_exercise_list_names_every_exercise(capsys):
    assert main(["exercise", "list"]) == 0
    out = capsys.readouterr().out
    for e in chapter().exercises:
        assert e.id in out and e.title in out


def test_exercise_start_writes_the_material_and_refuses_to_overwrite(tmp_path, capsys):
    folder = tmp_path / "work"
    assert main(["exercise", "start", str(folder)]) == 0
    starter = folder / "chapter4.py"
    assert starter.read_text() == chapter().starter.read_text()
    assert (folder / "README.md").is_file() and (folder / "walkthrough.ipynb").is_file()
    assert len(list(folder.glob("exercises/*/README.md"))) == len(chapter().exercises)
    starter.write_text("# my work\n")
    capsys.readouterr()
    assert main(["exercise", "start", str(folder)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert starter.read_text() == "# my work\n"


def test_exercise_start_refuses_a_missing_parent_and_writes_nothing(tmp_path, capsys):
    assert main(["exercise", "start", str(tmp_path / "no" / "such")]) == 2
    assert "parent folder does not exist" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_check_passes_a_right_answer_and_writes_the_images(tmp_path):
    result = run("check", BOOK, "--exercise", "4.3", "--out", tmp_path / "img")
    assert result.returncode == 0, result.stdout + result.stderr
    assert "\u2713 4.3 compute_lighting: no shadow acne" in result.stdout
    assert "score 17/17" in result.stdout
    assert (tmp_path / "img" / "4.3-compute_lighting-image.png").is_file()
    assert (tmp_path / "img" / "whole-pipeline.png").is_file()


def test_check_without_out_writes_the_images_in_the_user_cache_and_says_where(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    (work / "chapter4.py").write_text(BOOK.read_text())
    env = {**os.environ, "CGFS_CACHE_DIR": str(tmp_path / "cache")}
    result = subprocess.run([sys.executable, "-m", "cgfs", "check", "chapter4.py", "--exercise", "4.3"], cwd=work,
                            env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    (folder,) = (tmp_path / "cache" / "check").iterdir()
    assert folder.name.startswith("chapter4-") and (folder / "4.3-compute_lighting-image.png").is_file()
    assert f"images (yours | reference | difference) in {folder}/" in result.stdout
    assert sorted(p.name for p in work.iterdir()) == ["chapter4.py"]  # nothing in the current folder


def test_check_fails_a_mistake_with_its_hint_and_exit_1(tmp_path):
    wrong = tmp_path / "wrong.py"
    wrong.write_text(BOOK.read_text().replace("options.shadow_epsilon, t_max", "0, t_max"))
    result = run("check", wrong, "--exercise", "compute_lighting", "--out", tmp_path / "img")
    assert result.returncode == 1
    assert "\u2717 4.3 compute_lighting: no shadow acne" in result.stdout
    assert "shadow acne" in result.stdout and "mistakes: cl-shadow-t-min-zero" in result.stdout


def test_check_json(tmp_path):
    result = run(
        "check", CHAPTER4 / "partial_lighting_only.py", "--exercise", "4.1", "--json", "--out", tmp_path / "img"
    )
    assert result.returncode == 1
    data = json.loads(result.stdout)
    assert data["passed"] is False and data["submission"].endswith("partial_lighting_only.py")
    assert all(c["not_implemented"] and not c["passed"] for c in data["checks"])


@pytest.mark.parametrize(
    "args, words",
    [
        (["check", "missing.py"], "no such submission file"),
        (["check", str(BOOK), "--exercise", "9.9"], "no exercise '9.9'"),
        (["trace", "official-shadows-demo", "--pixel", "700,3"], "outside the 600x600 canvas"),
        (["trace", "official-shadows-demo", "--pixel", "3"], "must look like X,Y"),
        (["trace", "official-shadows-demo", "--pixel", "3,3", "--svg", "rays.png"], "must be a .svg file"),
        (["trace", "official-shadows-demo", "--pixel", "3,3", "--submission", "missing.py"], "no such submission"),
        (["trace", "nowhere.toml", "--pixel", "3,3"], "no such scene file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words):
    result = run(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_trace_prints_the_tree_json_and_svg(tmp_path):
    svg = tmp_path / "rays.svg"
    result = run(
        "trace", "official-reflections-demo", "--pixel", "300,420", "--size", "600x600", "--json", "--svg", svg
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(result.stdout)
    assert data["pixel"] == [300, 420] and len(data["rgb"]) == 3
    assert data["tree"]["function"] == "pixel" and data["tree"]["calls"][1]["function"] == "trace_ray"
    assert svg.read_text().startswith("<svg")
    text = run("trace", "official-reflections-demo", "--pixel", "300,420", "--submission", BOOK)
    assert text.returncode == 0
    assert "your functions follow the reference at this pixel" in text.stdout


def test_trace_without_a_submission_traces_the_model_cgfs_render_draws(tmp_path):
    """--lighting none on a chapter-4 scene is chapter 2's model: the tree is chapter 2's, its colour the PNG's."""
    from cgfs.canvas import read_png
    from cgfs.chapters import scenes_dir

    args = [scenes_dir() / "official-shadows-demo.toml", "--size", "64x64", "--lighting", "none"]
    traced = run("trace", *args, "--pixel", "32,40", "--json")
    assert traced.returncode == 0, traced.stderr
    tree = json.dumps(json.loads(traced.stdout)["tree"])
    assert '"intersect_ray_sphere"' in tree
    assert '"compute_lighting"' not in tree and '"closest_intersection"' not in tree
    png = tmp_path / "flat.png"
    assert run("render", *args, "-o", png).returncode == 0
    assert json.loads(traced.stdout)["rgb"] == [int(v) for v in read_png(png)[40, 32]]


def test_a_reader_that_stops_early_ends_the_trace_quietly():
    """``cgfs trace ... | head -1``: the closed pipe is no error."""
    process = subprocess.Popen(
        [sys.executable, "-m", "cgfs", "trace", "official-reflections-demo", "--pixel", "300,420"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    process.stdout.readline()
    process.stdout.close()  # the reader goes away after one line
    stderr = process.stderr.read().decode()
    assert process.wait(timeout=120) == 0 and stderr == ""
