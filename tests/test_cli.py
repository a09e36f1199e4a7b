"""The ``cgfs render`` command: good runs, and one-line errors for bad input."""

import os
import subprocess
import sys

import numpy as np
import pytest

import cgfs
from cgfs.cli import main

from .paths import GOLDEN_DIR, SCENES_DIR

DEMO = SCENES_DIR / "official-reflections-demo.toml"


def test_render_writes_png_and_says_where(tmp_path, cli):
    out_png = tmp_path / "demo.png"
    code, out, err = cli(["render", DEMO, "-o", out_png, "--size", "40x30"])
    assert code == 0 and err == ""
    assert f"wrote {out_png}" in out and "40x30" in out
    pixels = cgfs.read_png(out_png)
    scene = cgfs.load_scene(DEMO)
    assert np.array_equal(pixels, cgfs.render(scene, width=40, height=30).pixels)


def test_default_output_is_scene_name_in_current_folder(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, _ = cli(["render", DEMO, "--size", "8x8", "-q"])
    assert code == 0
    assert (tmp_path / "official-reflections-demo.png").is_file()


def test_flags_override_the_scene_file(tmp_path, cli):
    out_png = tmp_path / "o.png"
    argv = [
        "render",
        DEMO,
        "-o",
        out_png,
        "--size",
        "24x24",
        "--recursion-depth",
        "0",
        "--shadow-epsilon",
        "0",
        "--reflection-epsilon",
        "0.5",
        "--interval",
        "closed",
        "--backend",
        "listing",
        "-q",
    ]
    assert cli(argv)[0] == 0
    scene = cgfs.load_scene(DEMO)
    expected = cgfs.render(
        scene, width=24, height=24, recursion_depth=0, shadow_epsilon=0.0, reflection_epsilon=0.5, interval="closed"
    ).pixels
    assert np.array_equal(cgfs.read_png(out_png), expected)
    different = cgfs.render(scene, width=24, height=24).pixels
    assert not np.array_equal(expected, different)


@pytest.mark.parametrize(
    "flags, options, words",
    [
        (["--lighting", "none"], dict(lighting="none"), "flat colours (lighting none)"),
        (["--lighting", "diffuse", "--no-shadows"], dict(lighting="diffuse", shadows=False),
         "diffuse lighting, r=3, no shadows"),
        (["--no-shadows", "--recursion-depth", "1"], dict(shadows=False, recursion_depth=1), "r=1, no shadows"),
    ],
)
def test_the_chapters_models_are_flags_too(tmp_path, cli, flags, options, words):
    out_png = tmp_path / "o.png"
    code, out, _ = cli(["render", DEMO, "-o", out_png, "--size", "32x24", *flags])
    assert code == 0 and f"{words}, open interval" in out
    scene = cgfs.load_scene(DEMO)
    expected = cgfs.render(scene, width=32, height=24, **options).pixels
    assert np.array_equal(cgfs.read_png(out_png), expected)
    assert not np.array_equal(expected, cgfs.render(scene, width=32, height=24).pixels)


def test_the_camera_flags_turn_chapter_4_s_demo_into_chapter_5_s(tmp_path, cli):
    """The reflections demo's scene seen from the camera demo's camera is the camera demo's canvas."""
    out_png = tmp_path / "turned.png"
    rotation = "0.7071,0,-0.7071,0,1,0,0.7071,0,0.7071"
    code, out, _ = cli(["render", DEMO, "-o", out_png, "--camera-position", "3,0,1", "--camera-rotation", rotation])
    assert code == 0 and "turned camera" in out
    assert np.array_equal(cgfs.read_png(out_png), cgfs.read_png(GOLDEN_DIR / "demo-camera.png"))


@pytest.mark.parametrize(
    "argv, message",
    [
        (["render", DEMO, "--camera-position", "1,2"], "argument --camera-position: must be 3 finite numbers"),
        (["render", DEMO, "--camera-position", "1,2,nan"], "argument --camera-position: must be 3 finite numbers"),
        (["render", DEMO, "--camera-rotation", "1,0,0,0,1,0,0,0"], "argument --camera-rotation: must be 9 finite"),
        (
            ["render", DEMO, "--camera-rotation", "0.7,0,-0.7,0,1,0,0.7,0,0.7"],
            "argument --camera-rotation: must be a rotation matrix, rows of length 1 and at right angles",
        ),
        (["render", DEMO, "--camera-rotation", "1,0,0,0,1,0,0,0,-1"], "must be a rotation, not a mirror"),
        (["render", DEMO, "--lighting", "dim"], "argument --lighting: invalid choice: 'dim'"),
        (["render", DEMO, "--shadows=no"], "argument --shadows/--no-shadows: ignored explicit argument 'no'"),
        (["render", "missing.toml"], "missing.toml: no such scene file"),
        (["render", DEMO, "--size", "600"], "argument --size: size must look like WIDTHxHEIGHT"),
        (["render", DEMO, "--size", "0x10"], "argument --size: width must be a whole number from 1 to 16384, got 0"),
        (
            ["render", DEMO, "--recursion-depth", "-1"],
            "argument --recursion-depth: must be a whole number from 0 to 100, got -1",
        ),
        (
            ["render", DEMO, "--recursion-depth", "1000"],
            "argument --recursion-depth: must be a whole number from 0 to 100, got 1000",
        ),
        (
            ["render", DEMO, "--shadow-epsilon", "nan"],
            "argument --shadow-epsilon: must be a finite number >= 0, got nan",
        ),
        (["render", DEMO, "--interval", "half"], "argument --interval: invalid choice"),
        (["render", DEMO, "--backend", "gpu"], "argument --backend: invalid choice"),
        (["render", DEMO, "--bogus"], "unrecognized arguments: --bogus"),
        (["render", DEMO, "-o", "no/such/folder/x.png"], "output folder 'no/such/folder' does not exist"),
        (["render", DEMO, "-o", "x.jpg"], "x.jpg: output must be a .png file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(argv, message, cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(argv)
    assert code == 2
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [], "no output file on error"


def test_malformed_scene_from_the_console_script_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[sphere]]\ncenter = [0, 0, 3]\nradius = -2\ncolor = [1, 2, 3]\n")
    result = subprocess.run(
        [sys.executable, "-m", "cgfs", "render", str(bad), "-o", str(tmp_path / "bad.png")],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert result.returncode == 2
    assert result.stderr == f"cgfs: error: {bad}: [[sphere]] 1, key 'radius': must be > 0, got -2\n"
    assert not (tmp_path / "bad.png").exists()


#: A cgfs program whose shutdown gets a Ctrl-C: an exit handler, run after every other, that signals it.
_LATE_CTRL_C = """
import atexit, os, signal, sys, time
atexit.register(lambda: (os.kill(os.getpid(), signal.SIGINT), time.sleep(0.1), print("shut down", file=sys.stderr)))
sys.argv[0] = "cgfs"
from cgfs.cli import run
run()
"""


@pytest.mark.parametrize("argv, code", [(["exercise", "list"], 0), (["render", "--size", "0x0"], 2), (["--help"], 0)])
def test_a_ctrl_c_while_the_program_shuts_down_prints_no_traceback(argv, code):
    result = subprocess.run([sys.executable, "-c", _LATE_CTRL_C, *argv], capture_output=True, text=True, timeout=60)
    assert result.returncode == code, result.stderr
    assert "Traceback" not in result.stderr and "KeyboardInterrupt" not in result.stderr, result.stderr
    assert result.stderr.endswith("shut down\n")  # the handler ran, signal and all


def test_help_reads_well(capsys):
    with pytest.raises(SystemExit) as info:
        main(["render", "--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for flag in (
        "--size",
        "--recursion-depth",
        "--shadow-epsilon",
        "--reflection-epsilon",
        "--interval",
        "--backend",
        "examples:",
    ):
        assert flag in out
    assert main([]) == 2  # no command: the overview goes to stderr
    assert "render" in capsys.readouterr().err
