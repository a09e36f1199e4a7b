"""The default backend's two renderers: the compiled kernel and the numpy twin.

``fast`` runs the compiled kernel where it can and the numpy twin elsewhere;
tests/test_backends_agree.py and tests/test_golden.py hold ``fast`` to the
listing, and test_backends_agree.py the twin too on every shipped scene and
setting.  Here: that ``fast`` really runs the kernel where numba is
installed, that the twin it falls back to is held to the same bits on random
scenes and the demos' canvases, and how the kernel is built, cached and loaded.
"""

import functools
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

import cgfs
from cgfs import compiled

from .paths import ROOT
from .test_backends_agree import options as random_options
from .test_backends_agree import scenes as random_scenes
from .test_golden import CASES, assert_same_canvas, render_case

DEMO = ROOT / "chapters" / "04-shadows-and-reflections" / "scenes" / "official-reflections-demo.toml"


def test_fast_runs_the_compiled_kernel_where_numba_is_installed():
    pytest.importorskip("numba")
    image = cgfs.render(cgfs.load_scene(DEMO), width=30, height=20)
    assert (image.backend, image.renderer, image.backend_label) == ("fast", "compiled", "fast (compiled)")


@settings(max_examples=60, deadline=None)
@given(scene=random_scenes, options=random_options)
def test_numpy_twin_agrees_with_the_listing_on_random_scenes(scene, options):
    twin = cgfs.render_canvas(scene, options, backend="numpy")
    assert np.array_equal(twin, cgfs.render_canvas(scene, options, backend="listing"))


@pytest.mark.parametrize("scene_name, overrides, golden_name", CASES, ids=[c[2] for c in CASES])
def test_numpy_twin_matches_official_demo(scene_name, overrides, golden_name):
    assert_same_canvas(render_case(scene_name, overrides, "numpy"), golden_name)


def test_compiled_kernel_gives_the_same_canvas_on_any_number_of_threads():
    pytest.importorskip("numba")
    scene = cgfs.load_scene(DEMO)
    options = cgfs.resolve_options(scene, width=61, height=47)  # rows split unevenly between tasks
    one = compiled.render(scene, options, threads=1)
    assert np.array_equal(one, compiled.render(scene, options, threads=3))
    assert np.array_equal(one, cgfs.render_canvas(scene, options, backend="listing"))


# ---- building, caching and loading the kernel (each in a fresh process) ----
#
# A build costs seconds, so it happens once here (``first_build``) and again only where a test
# is about building: a damaged file, a cache folder that cannot be made.  The tests that share
# the build run on one xdist worker (``--dist loadgroup`` in scripts/test.sh).

_CHILD = """
import hashlib, json, sys
if sys.argv[1] == "without-numba":
    sys.modules["numba"] = sys.modules["llvmlite"] = None  # as if neither were installed
import cgfs
image = cgfs.render(cgfs.load_scene(sys.argv[2]), width=40, height=30)
print(json.dumps({"renderer": image.renderer, "numba_imported": sys.modules.get("numba") is not None,
                  "canvas": hashlib.sha256(image.canvas.tobytes()).hexdigest()}))
"""


@functools.cache
def _digest_of_listing() -> str:
    listing = cgfs.render(cgfs.load_scene(DEMO), width=40, height=30, backend="listing").canvas
    return hashlib.sha256(listing.tobytes()).hexdigest()


def _render_in_child(cache: Path, mode: str = "normal") -> dict:
    env = dict(os.environ, CGFS_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, "-c", _CHILD, mode, str(DEMO)], env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    return dict(json.loads(done.stdout), stderr=done.stderr)


@pytest.fixture(scope="module")
def first_build(tmp_path_factory):
    """A child that rendered with an empty cache folder: the folder, the one file it kept, what it said."""
    pytest.importorskip("numba")
    cache = tmp_path_factory.mktemp("kernel-cache")
    child = _render_in_child(cache)
    (kept,) = cache.glob("kernel-*.o")
    return cache, kept, child


@pytest.mark.xdist_group("kernel-build")
def test_kernel_is_built_once_then_loaded_without_numba(first_build):
    cache, kept, first = first_build
    built = kept.read_bytes()
    second = _render_in_child(cache)
    assert first["renderer"] == second["renderer"] == "compiled"
    assert first["numba_imported"] and not second["numba_imported"]  # built, then only loaded
    assert first["canvas"] == second["canvas"] == _digest_of_listing()
    assert list(cache.glob("kernel-*.o")) == [kept] and kept.read_bytes() == built


@pytest.mark.xdist_group("kernel-build")
def test_damaged_kernel_file_is_built_again(first_build, tmp_path):
    _, built, first = first_build
    kept = tmp_path / built.name
    data = bytearray(built.read_bytes())
    data[-20] ^= 0xFF  # one flipped byte in the machine code
    kept.write_bytes(bytes(data))
    again = _render_in_child(tmp_path)
    assert again["numba_imported"] and again["canvas"] == first["canvas"]
    assert kept.read_bytes() != bytes(data)  # replaced by a good build


def test_a_cache_folder_that_cannot_be_made_costs_a_build_and_one_line(tmp_path):
    pytest.importorskip("numba")
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    child = _render_in_child(blocker / "cache")
    assert child["renderer"] == "compiled" and child["canvas"] == _digest_of_listing()
    assert child["stderr"].count("\n") == 1 and "could not keep the compiled kernel" in child["stderr"]


def test_without_numba_fast_renders_with_numpy(tmp_path):
    child = _render_in_child(tmp_path, "without-numba")
    assert child["renderer"] == "numpy" and not list(tmp_path.iterdir())
    assert child["canvas"] == _digest_of_listing()


def test_without_numba_the_compiled_backend_is_a_one_line_error(tmp_path):
    code = ("import sys; sys.modules['numba'] = sys.modules['llvmlite'] = None\n"
            "import cgfs.cli; sys.exit(cgfs.cli.main())")
    out_png = tmp_path / "out.png"
    argv = [sys.executable, "-c", code, "render", DEMO, "--size", "8x8", "--backend", "compiled", "-o", out_png]
    env = dict(os.environ, CGFS_CACHE_DIR=str(tmp_path))
    done = subprocess.run([str(a) for a in argv], env=env, capture_output=True, text=True)
    assert done.returncode == 2 and not out_png.exists()
    assert done.stderr.count("\n") == 1 and "backend 'compiled'" in done.stderr and "Traceback" not in done.stderr
