"""The Python API: options, quantization, the Rendering object, progress."""

import io

import numpy as np
import pytest

import cgfs
from cgfs import OptionsError, RenderOptions
from cgfs.progress import ProgressBar

from .paths import SCENES_DIR


def test_quantize_clamps_and_rounds_half_to_even():
    values = np.array([[[-3.0, 0.5, 1.5], [2.5, 254.5, 300.0], [np.nan, 127.49, 127.51]]])
    assert cgfs.quantize(values).tolist() == [[[0, 0, 2], [2, 254, 255], [0, 127, 128]]]
    assert cgfs.quantize(values).dtype == np.uint8


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(width=0), "option width: must be a whole number from 1 to 16384"),
        (dict(height=2.5), "option height"),
        (dict(recursion_depth=-1), "option recursion_depth"),
        (dict(recursion_depth=True), "option recursion_depth"),
        (dict(shadow_epsilon=float("nan")), "option shadow_epsilon: must be a finite number >= 0"),
        (dict(reflection_epsilon=-1), "option reflection_epsilon"),
        (dict(interval="half"), "option interval: must be one of 'closed', 'open'"),
    ],
)
def test_render_options_are_validated(kwargs, message):
    with pytest.raises(OptionsError, match=message.replace("(", r"\(")):
        RenderOptions(**kwargs)


def test_unknown_override_and_unknown_backend_are_errors():
    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    with pytest.raises(OptionsError, match="unknown render option 'depth'"):
        cgfs.render(scene, depth=2)
    with pytest.raises(OptionsError, match="unknown backend 'gpu'"):
        cgfs.render(scene, backend="gpu", width=4, height=4)


def test_rendering_is_an_array_and_a_png():
    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    image = cgfs.render(scene, width=32, height=24, recursion_depth=1)
    pixels = np.asarray(image)
    assert pixels.shape == (24, 32, 3) and pixels.dtype == np.uint8
    assert image.canvas.dtype == np.float64
    assert np.array_equal(pixels, cgfs.quantize(image.canvas))
    png = image._repr_png_()
    assert png.startswith(b"\x89PNG")
    from PIL import Image

    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png))), pixels)
    assert image.options.recursion_depth == 1 and image.backend == "fast"


def test_core_runs_without_mitsuba():
    import subprocess
    import sys

    code = (
        "import sys, cgfs, cgfs.cli;"
        "s = cgfs.load_scene(sys.argv[1]); cgfs.render(s, width=8, height=8);"
        "cgfs.cli.build_parser();"
        "loaded = sorted(m for m in sys.modules if 'mitsuba' in m or 'drjit' in m);"
        "assert not loaded, loaded"
    )
    subprocess.run([sys.executable, "-c", code, str(SCENES_DIR / "book-online.toml")], check=True)


def test_save_writes_atomically_and_refuses_bad_targets(tmp_path):
    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    image = cgfs.render(scene, width=8, height=8)
    path = image.save(tmp_path / "x.png")
    assert np.array_equal(cgfs.read_png(path), image.pixels)
    with pytest.raises(cgfs.CgfsError, match="does not exist"):
        image.save(tmp_path / "missing" / "x.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.png"]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_draws_on_a_terminal_only(monkeypatch):
    monkeypatch.setattr("cgfs.progress.DELAY", 0.0)
    terminal = _Terminal()
    bar = ProgressBar("rendering", stream=terminal)
    for done in range(1, 5):
        bar(done, 4)
    bar.close()
    text = terminal.getvalue()
    assert "rendering [" in text and "100.0%" in text and text.endswith("\n")

    pipe = io.StringIO()
    bar = ProgressBar("rendering", stream=pipe)
    bar(4, 4)
    bar.close()
    assert pipe.getvalue() == ""


def test_listing_backend_reports_progress_per_column():
    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    seen = []
    cgfs.render(scene, width=5, height=3, backend="listing", progress=lambda d, t: seen.append((d, t)))
    assert seen == [(1, 5), (2, 5), (3, 5), (4, 5), (5, 5)]


def test_saved_png_has_an_ordinary_file_mode(tmp_path):
    import os
    import stat

    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    old = os.umask(0o022)
    try:
        path = cgfs.render(scene, width=4, height=4).save(tmp_path / "m.png")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_write_atomically_leaves_nothing_behind_on_failure(tmp_path):
    from cgfs.files import write_atomically

    target = tmp_path / "report.json"
    with pytest.raises(TypeError):
        write_atomically(target, object())  # cannot be written: the temporary file must go too
    assert list(tmp_path.iterdir()) == []
    write_atomically(target, b"{}\n")
    assert target.read_bytes() == b"{}\n"


@pytest.mark.xdist_group("wheel")
def test_the_wheel_ships_the_chapter_scenes(wheel):
    """``pip install .`` must carry chapters/ as ``cgfs.chapters``, so ``cgfs conform`` finds its scenes."""
    import zipfile

    from .paths import SHIPPED_SCENES

    names = set(zipfile.ZipFile(wheel).namelist())
    for scene in SHIPPED_SCENES:
        assert f"cgfs/chapters/04-shadows-and-reflections/scenes/{scene.name}" in names
    assert "cgfs/chapters/__init__.py" in names and "cgfs/reference/cli.py" in names and "cgfs/cliargs.py" in names
    assert "cgfs/__init__.pyi" in names  # the front door: lazy_loader reads cgfs's names from it
    assert not any(name.startswith("reference/") for name in names), "no bare top-level 'reference' package"


@pytest.mark.parametrize("entry", ["render", "render_canvas"])
def test_each_render_checks_its_scene_once(entry, monkeypatch):
    from cgfs import rendering

    scene = cgfs.load_scene(SCENES_DIR / "book-online.toml")
    checked = []

    def check_scene(s):
        checked.append(s)
        return real(s)

    real = rendering.check_scene
    monkeypatch.setattr(rendering, "check_scene", check_scene)
    if entry == "render":
        cgfs.render(scene, width=4, height=4)
    else:
        cgfs.render_canvas(scene, cgfs.resolve_options(scene, width=4, height=4))
    assert checked == [scene]
